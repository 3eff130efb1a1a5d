//! Place recognition with a learned model (SpCoSLAM §IV): a test utterance is recognised
//! with the language model into its 10 best word sequences `S⁽¹⁾ … S⁽¹⁰⁾` (the paper's
//! `S^(1:10-best)`), and the position is
//! `argmax_x p(x | S^(1:10-best), Θ)` among candidates drawn from every position
//! distribution, where `p(x | S, Θ) ∝ Σ_l π_l p(S | W_l) Σ_k ψ_lk N(x | μ_k, Σ_k)`.
//! The paper does not say how the ten combine; here
//! `p(x | S^(1:N), Θ) = Σ_n P(S⁽ⁿ⁾ | y) p(x | S⁽ⁿ⁾, Θ)`, the marginal over S truncated to
//! the list, with the recognizer's probabilities renormalised over it (each
//! `p(x | S⁽ⁿ⁾, Θ)` a density in x: `p(x, S⁽ⁿ⁾ | Θ) / Σ_l π_l p(S⁽ⁿ⁾ | W_l)`). With one
//! hypothesis this is the argmax of `p(x | S, Θ)`.
//!
//! Θ is the posterior mean given the particle's counts: `π_l = n_l / n`,
//! `ψ_lk = n_lk / n_l`, `W_l` as in eq. 16, `μ_k` the NIW posterior mean `m_k` and
//! `Σ_k = V_k / (ν_k − 3)` (the inverse-Wishart mean in two dimensions).

use super::{ln_words, ConceptParams, ConceptState};
use crate::lexicon::{nbest_lattice, Decoded, Npylm, Scales, UNKNOWN};
use crate::speech::{log_sum_exp, Lattice};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Candidates drawn from each position distribution.
pub const CANDIDATES_PER_POSITION: usize = 10;

/// Recognition hypotheses of a test utterance (the paper's 10-best).
pub const RECOGNITION_NBEST: usize = 10;

/// One recognition hypothesis: word ids (unknown words as [`UNKNOWN`]) and the log
/// probability of the hypothesis given the utterance, renormalised over its list.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis {
    /// The word ids.
    pub words: Vec<u32>,
    /// `ln P(S | y)` over the list.
    pub log_prob: f64,
}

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

/// The position `argmax_x p(x | S^(1:N), Θ)` over candidates drawn with `rng`, for the
/// recognition `hypotheses`; `None` without any position distribution.
pub fn recognize_place<R: Rng + ?Sized>(
    state: &ConceptState,
    hypotheses: &[Hypothesis],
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
    // ln π_l and ln ψ_lk.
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
            ((nl / n).ln(), psi)
        })
        .collect();
    // Per hypothesis and concept: ln P(S | y) + ln(π_l p(S | W_l)) − ln Σ_l' π_l' p(S | W_l').
    let heads: Vec<Vec<f64>> = hypotheses
        .iter()
        .map(|h| {
            let joint: Vec<f64> = state
                .concepts
                .iter()
                .zip(&concept)
                .map(|(c, (ln_pi, _))| {
                    ln_pi + ln_words(&c.words, &h.words, vocabulary, params.beta)
                })
                .collect();
            let evidence = joint
                .iter()
                .fold(f64::NEG_INFINITY, |a, &j| log_sum_exp(a, j));
            joint.iter().map(|j| h.log_prob + j - evidence).collect()
        })
        .collect();
    let score = |x: [f64; 2]| {
        // ln Σ_k ψ_lk N(x | μ_k, Σ_k) per concept, then the mixture over hypotheses.
        let place: Vec<f64> = concept
            .iter()
            .map(|(_, psi)| {
                psi.iter()
                    .fold(f64::NEG_INFINITY, |a, &(k, lp)| match gaussians[k] {
                        Some(g) => log_sum_exp(a, lp + g.ln_pdf(x)),
                        None => a,
                    })
            })
            .collect();
        heads
            .iter()
            .flatten()
            .zip(place.iter().cycle())
            .fold(f64::NEG_INFINITY, |acc, (head, inner)| {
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

/// The `n` best recognitions of `utterance` with `model`: [`hypotheses`] of its N-best
/// list.
pub fn recognize_words(
    model: &Npylm,
    utterance: &Lattice,
    scales: Scales,
    n: usize,
) -> Vec<Hypothesis> {
    hypotheses(model, &nbest_lattice(model, utterance, scales, n))
}

/// Recognitions as word ids (unknown words as [`UNKNOWN`]) with their probabilities
/// renormalised over `list`.
pub fn hypotheses(model: &Npylm, list: &[Decoded]) -> Vec<Hypothesis> {
    let total = list
        .iter()
        .fold(f64::NEG_INFINITY, |a, d| log_sum_exp(a, d.log_score));
    list.iter()
        .map(|d| Hypothesis {
            words: d
                .words
                .iter()
                .map(|w| model.known(w).unwrap_or(UNKNOWN))
                .collect(),
            log_prob: d.log_score - total,
        })
        .collect()
}

/// The position a test utterance `query` names, for a particle with language model
/// `model` and concepts `state`: its [`RECOGNITION_NBEST`] best recognitions with
/// `model`, then [`recognize_place`].
pub fn locate<R: Rng + ?Sized>(
    model: &Npylm,
    state: &ConceptState,
    query: &Lattice,
    scales: Scales,
    params: &ConceptParams,
    rng: &mut R,
) -> Option<[f64; 2]> {
    let hypotheses = recognize_words(model, query, scales, RECOGNITION_NBEST);
    let vocabulary = model.known_words().count();
    recognize_place(state, &hypotheses, vocabulary, params, rng)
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
        let only = |w: u32| {
            vec![Hypothesis {
                words: vec![w],
                log_prob: 0.0,
            }]
        };
        let x = recognize_place(&s, &only(9), 10, &p, &mut rng).unwrap();
        assert!(
            (x[0] - 10.0).abs() < 2.0 && (x[1] - 5.0).abs() < 2.0,
            "{x:?}"
        );
        let x = recognize_place(&s, &only(7), 10, &p, &mut rng).unwrap();
        assert!(x[0].abs() < 2.0 && x[1].abs() < 2.0, "{x:?}");
        // Two hypotheses: the far place wins when its hypothesis is the likelier one.
        let both = |far: f64| {
            vec![
                Hypothesis {
                    words: vec![9],
                    log_prob: far.ln(),
                },
                Hypothesis {
                    words: vec![7],
                    log_prob: (1.0 - far).ln(),
                },
            ]
        };
        let x = recognize_place(&s, &both(0.9), 10, &p, &mut rng).unwrap();
        assert!((x[0] - 10.0).abs() < 2.0, "{x:?}");
        let x = recognize_place(&s, &both(0.1), 10, &p, &mut rng).unwrap();
        assert!(x[0].abs() < 2.0, "{x:?}");
    }
}
