//! Place recognition with a learned model (SpCoSLAM §IV): the words of a test
//! utterance, recognised with the language model, pick the position
//! `argmax_x p(x | S, Θ) ∝ Σ_l π_l p(S | W_l) Σ_k ψ_lk N(x | μ_k, Σ_k)` among candidates
//! drawn from every position distribution.
//!
//! Θ is the posterior mean given the particle's counts: `π_l = n_l / n`,
//! `ψ_lk = n_lk / n_l`, `W_l` as in eq. 16, `μ_k` the NIW posterior mean `m_k` and
//! `Σ_k = V_k / (ν_k − 3)` (the inverse-Wishart mean in two dimensions).

use super::{ln_words, ConceptParams, ConceptState};
use crate::lexicon::{best_lattice, Npylm, Scales, UNKNOWN};
use crate::speech::{log_sum_exp, Lattice};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Candidates drawn from each position distribution.
pub const CANDIDATES_PER_POSITION: usize = 10;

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

/// The position a test utterance `query` names, for a particle with language model
/// `model` and concepts `state`: its words recognised with `model`, then
/// [`recognize_place`].
pub fn locate<R: Rng + ?Sized>(
    model: &Npylm,
    state: &ConceptState,
    query: &Lattice,
    scales: Scales,
    params: &ConceptParams,
    rng: &mut R,
) -> Option<[f64; 2]> {
    let words = recognized_word_ids(model, query, scales);
    let vocabulary = model.known_words().count();
    recognize_place(state, &words, vocabulary, params, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::concepts::{Event, Image};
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
        let empty = Image::from([]);
        for j in 0..6 {
            let d = 0.1 * f64::from(j);
            let near = Event {
                position: [d, -d],
                words: &[7],
                image: &empty,
            };
            let far = Event {
                position: [10.0 + d, 5.0 - d],
                words: &[9],
                image: &empty,
            };
            s.record_at(&near, 0, 0, None);
            s.record_at(&far, 1, 1, None);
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
