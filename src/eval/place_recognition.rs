//! The place recognition rate (PRR, SpCoSLAM §IV): each place's test utterance
//! ("{name} ni iqte") is recognised with the learned language model; candidate positions
//! are drawn from every position distribution (10 each); the estimate is the candidate
//! maximising `p(x | S, Θ) ∝ Σ_l π_l p(S | W_l) Σ_k ψ_lk N(x | μ_k, Σ_k)`; it is correct
//! if it lies in the rectangle around the true teaching positions of a place bearing
//! that name (places sharing a name are one concept: either answers "go to the dead
//! end"), grown by 0.5 m on every side.
//!
//! Θ is the posterior mean given the particle's counts: `π_l = n_l / n`,
//! `ψ_lk = n_lk / n_l`, `W_l` as in eq. 16, `μ_k` the NIW posterior mean `m_k` and
//! `Σ_k = V_k / (ν_k − 3)` (the inverse-Wishart mean in two dimensions).

use crate::concepts::{ln_words, ConceptParams, ConceptState};
use crate::lexicon::{best_lattice, Npylm, Scales, UNKNOWN};
use crate::session::Session;
use crate::speech::{log_sum_exp, Lattice};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Candidates drawn from each position distribution.
pub const CANDIDATES_PER_POSITION: usize = 10;
/// Margin of the correct rectangle around a place's teaching positions (m).
pub const MARGIN: f64 = 0.5;

/// A Gaussian in the plane, by its mean and the Cholesky factor of its covariance.
#[derive(Debug, Clone, Copy)]
struct Gaussian {
    mean: [f64; 2],
    /// Lower-triangular `[l00, l10, l11]`.
    chol: [f64; 3],
}

impl Gaussian {
    fn new(mean: [f64; 2], cov: [[f64; 2]; 2]) -> Option<Self> {
        let l00 = cov[0][0].sqrt();
        let l10 = cov[1][0] / l00;
        let l11 = (cov[1][1] - l10 * l10).sqrt();
        (l00 > 0.0 && l11 > 0.0 && l11.is_finite()).then_some(Self {
            mean,
            chol: [l00, l10, l11],
        })
    }

    fn ln_pdf(&self, x: [f64; 2]) -> f64 {
        let [l00, l10, l11] = self.chol;
        let z0 = (x[0] - self.mean[0]) / l00;
        let z1 = (x[1] - self.mean[1] - l10 * z0) / l11;
        -0.5 * (z0 * z0 + z1 * z1) - (2.0 * std::f64::consts::PI).ln() - (l00 * l11).ln()
    }

    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        let z0: f64 = StandardNormal.sample(rng);
        let z1: f64 = StandardNormal.sample(rng);
        let [l00, l10, l11] = self.chol;
        [self.mean[0] + l00 * z0, self.mean[1] + l10 * z0 + l11 * z1]
    }
}

/// The position `argmax_x p(x | S, Θ)` over candidates drawn with `rng`, for the word
/// ids `words`; `None` without any position distribution.
pub fn recognize_place<R: Rng + ?Sized>(
    state: &ConceptState,
    words: &[u32],
    vocabulary: usize,
    params: &ConceptParams,
    rng: &mut R,
) -> Option<[f64; 2]> {
    let gaussians: Vec<Option<Gaussian>> = state
        .positions
        .iter()
        .map(|s| {
            let p = params.niw.posterior(s);
            Gaussian::new(p.mean, p.covariance_mean())
        })
        .collect();
    let n = f64::from(state.assignments.len() as u32);
    // ln(π_l p(S | W_l)) and ln ψ_lk.
    let concept: Vec<(f64, Vec<(usize, f64)>)> = state
        .concepts
        .iter()
        .map(|c| {
            let nl = f64::from(c.n);
            let psi = c
                .positions
                .iter()
                .map(|(&k, &m)| (k, (f64::from(m) / nl).ln()))
                .collect();
            (
                (nl / n).ln() + ln_words(&c.words, words, vocabulary, params.beta),
                psi,
            )
        })
        .collect();
    let score = |x: [f64; 2]| {
        concept.iter().fold(f64::NEG_INFINITY, |acc, (head, psi)| {
            let inner = psi
                .iter()
                .fold(f64::NEG_INFINITY, |a, &(k, lp)| match gaussians[k] {
                    Some(g) => log_sum_exp(a, lp + g.ln_pdf(x)),
                    None => a,
                });
            log_sum_exp(acc, head + inner)
        })
    };
    let mut best: Option<([f64; 2], f64)> = None;
    for g in gaussians.iter().flatten() {
        for _ in 0..CANDIDATES_PER_POSITION {
            let x = g.sample(rng);
            let s = score(x);
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((x, s));
            }
        }
    }
    best.map(|(x, _)| x)
}

/// The word ids of `utterance` recognised with `model` (unknown words as [`UNKNOWN`]).
pub fn recognized_word_ids(model: &Npylm, utterance: &Lattice, scales: Scales) -> Vec<u32> {
    best_lattice(model, utterance, scales)
        .words
        .iter()
        .map(|w| model.known(w).unwrap_or(UNKNOWN))
        .collect()
}

/// The rectangle `[min x, min y, max x, max y]` of `place`'s true teaching positions,
/// grown by [`MARGIN`]; `None` if it was never taught.
pub fn place_rectangle(session: &Session, place: &str) -> Option<[f64; 4]> {
    let mut r: Option<[f64; 4]> = None;
    for e in session.truth.events.iter().filter(|e| e.place == place) {
        let (x, y) = (e.pose.x, e.pose.y);
        r = Some(match r {
            None => [x, y, x, y],
            Some([a, b, c, d]) => [a.min(x), b.min(y), c.max(x), d.max(y)],
        });
    }
    r.map(|[a, b, c, d]| [a - MARGIN, b - MARGIN, c + MARGIN, d + MARGIN])
}

/// PRR of one particle's model: the fraction of taught places whose test utterance is
/// recognised inside the place's rectangle.
pub fn place_recognition_rate<R: Rng + ?Sized>(
    session: &Session,
    model: &Npylm,
    state: &ConceptState,
    scales: Scales,
    params: &ConceptParams,
    rng: &mut R,
) -> f64 {
    let vocabulary = model.known_words().count();
    let (mut correct, mut asked) = (0usize, 0usize);
    for (query, truth) in session.queries.iter().zip(&session.truth.queries) {
        let mut named: Vec<&str> = session
            .truth
            .events
            .iter()
            .filter(|e| e.name == truth.name)
            .map(|e| e.place.as_str())
            .collect();
        named.sort_unstable();
        named.dedup();
        let rectangles: Vec<[f64; 4]> = named
            .iter()
            .filter_map(|p| place_rectangle(session, p))
            .collect();
        if rectangles.is_empty() {
            continue;
        }
        asked += 1;
        let words = recognized_word_ids(model, query, scales);
        if let Some([x, y]) = recognize_place(state, &words, vocabulary, params, rng) {
            let inside =
                |&[x0, y0, x1, y1]: &[f64; 4]| (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
            if rectangles.iter().any(inside) {
                correct += 1;
            }
        }
    }
    if asked == 0 {
        0.0
    } else {
        correct as f64 / asked as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::concepts::Event;
    use crate::rng::{stream, Channel};

    #[test]
    fn gaussian_density_matches_the_closed_form() {
        let cov = [[2.0, 0.6], [0.6, 1.0]];
        let g = Gaussian::new([1.0, -1.0], cov).unwrap();
        let x = [0.3, 0.4];
        let det: f64 = 2.0 * 1.0 - 0.36;
        let (dx, dy) = (x[0] - 1.0, x[1] + 1.0);
        let q = (1.0 * dx * dx - 2.0 * 0.6 * dx * dy + 2.0 * dy * dy) / det;
        let want = -0.5 * q - (2.0 * std::f64::consts::PI).ln() - 0.5 * det.ln();
        assert!((g.ln_pdf(x) - want).abs() < 1e-12);
    }

    #[test]
    fn the_named_place_is_found() {
        // Concept 0: word 7 near (0, 0); concept 1: word 9 near (10, 5).
        let mut s = ConceptState::default();
        for j in 0..6 {
            let d = 0.1 * f64::from(j);
            let near = Event {
                position: [d, -d],
                words: &[7],
                image: &[],
            };
            let far = Event {
                position: [10.0 + d, 5.0 - d],
                words: &[9],
                image: &[],
            };
            s.record_at(&near, 0, 0);
            s.record_at(&far, 1, 1);
        }
        let p = ConceptParams::default();
        let mut rng = stream(1, Channel::Evaluation, 0);
        let x = recognize_place(&s, &[9], 10, &p, &mut rng).unwrap();
        assert!(
            (x[0] - 10.0).abs() < 2.0 && (x[1] - 5.0).abs() < 2.0,
            "{x:?}"
        );
        let x = recognize_place(&s, &[7], 10, &p, &mut rng).unwrap();
        assert!(x[0].abs() < 2.0 && x[1].abs() < 2.0, "{x:?}");
    }
}
