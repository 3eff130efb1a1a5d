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
//!
//! Heard words pass through a noisy channel: eq. 2 prices each recognised word `u` as
//! `W_l(u)`, which is nothing to a name misheard by one syllable (an unknown word, priced
//! like any other). Here a heard word is a learned word `w` drawn from `W_l` and passed
//! through the syllable edit channel of [`EditChannel`]:
//! `p(u | W_l) = Σ_w W_l(w) P(u | w)`, over the model's known words. The channel's error
//! rate is the test utterance's own: the doubt its lattice casts on its best path
//! ([`Lattice::best_path_doubt`]), as the posterior mean under a uniform prior,
//! `ε = (doubt + 1) / (syllables + 2)`. A misheard name stays closest to its own
//! concept's name; carrier words every concept holds weigh about alike in all of them,
//! but a carrier no concept holds (the test phrase's) leans to the concepts holding the
//! words nearest it.

use super::{ConceptParams, ConceptState};
use crate::det::DetHashMap;
use crate::lexicon::{nbest_lattice, Decoded, EditChannel, Npylm, Scales, UNKNOWN};
use crate::math::{ln_sum_exp, log_sum_exp, Cholesky2};
use crate::speech::Lattice;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Candidates drawn from each position distribution.
pub const CANDIDATES_PER_POSITION: usize = 10;

/// Recognition hypotheses of a test utterance (the paper's 10-best).
pub const RECOGNITION_NBEST: usize = 10;

/// One recognition hypothesis: its words, and the log probability of the hypothesis
/// given the utterance, renormalised over its list.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis {
    /// The word ids (unknown words as [`UNKNOWN`]).
    pub words: Vec<u32>,
    /// The words' spellings.
    pub spellings: Vec<Vec<u32>>,
    /// `ln P(S | y)` over the list.
    pub log_prob: f64,
}

/// The learned words as heard through the [`EditChannel`]: `p(u | W_l)` of heard words.
#[derive(Debug, Clone)]
pub struct WordChannel<'m> {
    /// The known words: id and spelling.
    lexicon: Vec<(u32, &'m [u32])>,
    channel: EditChannel,
}

/// `ln P(u | w)` of one heard word `u` for every known word `w`, and `ln Σ_w P(u | w)`.
#[derive(Debug, Clone)]
struct HeardWord {
    by_word: DetHashMap<u32, f64>,
    total: f64,
}

impl<'m> WordChannel<'m> {
    /// The channel `channel` from the words of `lexicon` (id, spelling).
    pub fn new(lexicon: Vec<(u32, &'m [u32])>, channel: EditChannel) -> Self {
        Self { lexicon, channel }
    }

    /// `model`'s known words through the channel at the error rate of `query`
    /// ([`query_error_rate`]).
    pub fn for_query(model: &'m Npylm, query: &Lattice) -> Self {
        let channel = EditChannel::new(query_error_rate(query), model.chars());
        Self::new(model.known_words().collect(), channel)
    }

    /// The number of known words `V`.
    pub fn vocabulary(&self) -> usize {
        self.lexicon.len()
    }

    /// `ln Σ_w p(w) P(u | w)` of the heard spelling `heard` over the known words, with
    /// `ln p(w)` from `ln_weight`.
    pub fn ln_heard_from(&self, heard: &[u32], ln_weight: impl Fn(u32) -> f64) -> f64 {
        let terms: Vec<f64> = self
            .lexicon
            .iter()
            .map(|&(id, spelling)| ln_weight(id) + self.channel.ln_prob(heard, spelling))
            .collect();
        ln_sum_exp(&terms)
    }

    fn hear(&self, heard: &[u32]) -> HeardWord {
        let mut total = f64::NEG_INFINITY;
        let by_word = self
            .lexicon
            .iter()
            .map(|&(id, spelling)| {
                let lp = self.channel.ln_prob(heard, spelling);
                total = log_sum_exp(total, lp);
                (id, lp)
            })
            .collect();
        HeardWord { by_word, total }
    }
}

/// The syllable error rate a test utterance's lattice implies: its best path's doubt
/// ([`Lattice::best_path_doubt`]) over its syllables, as the posterior mean under a
/// uniform prior, `(doubt + 1) / (syllables + 2)`.
pub fn query_error_rate(query: &Lattice) -> f64 {
    let (doubt, syllables) = query.best_path_doubt();
    (doubt + 1.0) / (syllables as f64 + 2.0)
}

/// `ln Π_u p(u | W_l)` of the heard words `heard`, for a concept with word counts
/// `counts`: `W_l(w) = (n_lw + β) / (n_l + Vβ)` as in eq. 16, so
/// `p(u | W_l) = (β Σ_w P(u | w) + Σ_w n_lw P(u | w)) / (n_l + Vβ)`. A counted word the
/// model does not know (not in the channel's lexicon) adds nothing to the sums.
fn ln_heard_words(
    counts: &DetHashMap<u32, u32>,
    heard: &[&HeardWord],
    vocabulary: usize,
    beta: f64,
) -> f64 {
    let n: f64 = counts.values().map(|&c| f64::from(c)).sum();
    let norm = (n + vocabulary as f64 * beta).ln();
    heard
        .iter()
        .map(|u| {
            let counted = counts
                .iter()
                .filter_map(|(w, &c)| u.by_word.get(w).map(|lp| f64::from(c).ln() + lp));
            let mut terms: Vec<f64> = counted.collect();
            // The map's order is not reproducible across toolchains; the sum's must be.
            terms.sort_unstable_by(f64::total_cmp);
            terms.push(beta.ln() + u.total);
            ln_sum_exp(&terms) - norm
        })
        .sum()
}

/// A Gaussian in the plane, by its mean and the Cholesky factor of its covariance.
#[derive(Debug, Clone, Copy)]
struct Gaussian {
    mean: [f64; 2],
    chol: Cholesky2,
}

impl Gaussian {
    fn new(mean: [f64; 2], cov: [[f64; 2]; 2]) -> Option<Self> {
        Cholesky2::new(cov).map(|chol| Self { mean, chol })
    }

    fn ln_pdf(&self, x: [f64; 2]) -> f64 {
        let [z0, z1] = self.chol.whiten([x[0] - self.mean[0], x[1] - self.mean[1]]);
        -0.5 * (z0 * z0 + z1 * z1) - (2.0 * std::f64::consts::PI).ln() - self.chol.half_ln_det()
    }

    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        let z0: f64 = StandardNormal.sample(rng);
        let z1: f64 = StandardNormal.sample(rng);
        let [d0, d1] = self.chol.scale([z0, z1]);
        [self.mean[0] + d0, self.mean[1] + d1]
    }
}

/// The position `argmax_x p(x | S^(1:N), Θ)` over candidates drawn with `rng`, for the
/// recognition `hypotheses` heard through `words`; `None` without any position
/// distribution.
pub fn recognize_place<R: Rng + ?Sized>(
    state: &ConceptState,
    hypotheses: &[Hypothesis],
    words: &WordChannel<'_>,
    params: &ConceptParams,
    rng: &mut R,
) -> Option<[f64; 2]> {
    let gaussians: Vec<Option<Gaussian>> = state
        .positions
        .iter()
        .map(|s| {
            let p = params.niw.posterior(s);
            Gaussian::new(p.mean, p.covariance_mean()?)
        })
        .collect();
    // ln ψ_lk.
    let psis: Vec<Vec<(usize, f64)>> = state
        .concepts
        .iter()
        .map(|c| {
            let nl = f64::from(c.n);
            let psi = c.positions.iter();
            let mut psi: Vec<(usize, f64)> =
                psi.map(|(&k, &m)| (k, (f64::from(m) / nl).ln())).collect();
            // In distribution order, not the map's, so the sums below are reproducible.
            psi.sort_unstable_by_key(|&(k, _)| k);
            psi
        })
        .collect();
    let heads = concept_heads(state, hypotheses, words, params.beta);
    let score = |x: [f64; 2]| {
        // ln Σ_k ψ_lk N(x | μ_k, Σ_k) per concept, then the mixture over hypotheses.
        let place: Vec<f64> = psis
            .iter()
            .map(|psi| {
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

/// `ln P(S⁽ⁿ⁾ | y) + ln P(C = l | S⁽ⁿ⁾, Θ)` for every hypothesis `n` and concept `l`,
/// where `P(C = l | S, Θ) ∝ π_l p(S | W_l)` with the words heard through `words`; a
/// hypothesis no concept could have sounded like (no known words) leaves `π`.
fn concept_heads(
    state: &ConceptState,
    hypotheses: &[Hypothesis],
    words: &WordChannel<'_>,
    beta: f64,
) -> Vec<Vec<f64>> {
    let n = f64::from(state.assignments.len() as u32);
    let ln_pi: Vec<f64> = state
        .concepts
        .iter()
        .map(|c| (f64::from(c.n) / n).ln())
        .collect();
    // Every distinct heard word against every known word, once.
    let mut heard: DetHashMap<&[u32], HeardWord> = DetHashMap::default();
    for u in hypotheses.iter().flat_map(|h| &h.spellings) {
        heard.entry(u).or_insert_with(|| words.hear(u));
    }
    hypotheses
        .iter()
        .map(|h| {
            let us: Vec<&HeardWord> = h.spellings.iter().map(|u| &heard[u.as_slice()]).collect();
            let joint: Vec<f64> = state
                .concepts
                .iter()
                .zip(&ln_pi)
                .map(|(c, pi)| pi + ln_heard_words(&c.words, &us, words.vocabulary(), beta))
                .collect();
            let evidence = ln_sum_exp(&joint);
            if evidence == f64::NEG_INFINITY {
                ln_pi.iter().map(|pi| h.log_prob + pi).collect()
            } else {
                joint.iter().map(|j| h.log_prob + j - evidence).collect()
            }
        })
        .collect()
}

/// `ln P(C = l | S^(1:N), Θ) = ln Σ_n P(S⁽ⁿ⁾ | y) P(C = l | S⁽ⁿ⁾, Θ)` for every concept
/// `l`: which concept the recognised utterance names, whatever the position.
pub fn concept_posterior(
    state: &ConceptState,
    hypotheses: &[Hypothesis],
    words: &WordChannel<'_>,
    beta: f64,
) -> Vec<f64> {
    let heads = concept_heads(state, hypotheses, words, beta);
    (0..state.concepts.len())
        .map(|l| ln_sum_exp(&heads.iter().map(|h| h[l]).collect::<Vec<_>>()))
        .collect()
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
    let scores: Vec<f64> = list.iter().map(|d| d.log_score).collect();
    let total = ln_sum_exp(&scores);
    list.iter()
        .map(|d| Hypothesis {
            words: d
                .words
                .iter()
                .map(|w| model.known(w).unwrap_or(UNKNOWN))
                .collect(),
            spellings: d.words.clone(),
            log_prob: d.log_score - total,
        })
        .collect()
}

/// The position a test utterance `query` names, for a particle with language model
/// `model` and concepts `state`: its [`RECOGNITION_NBEST`] best recognitions with
/// `model`, then [`recognize_place`] with `model`'s words heard through the edit channel
/// at the query's own error rate ([`WordChannel::for_query`]).
pub fn locate<R: Rng + ?Sized>(
    model: &Npylm,
    state: &ConceptState,
    query: &Lattice,
    scales: Scales,
    params: &ConceptParams,
    rng: &mut R,
) -> Option<[f64; 2]> {
    let hypotheses = recognize_words(model, query, scales, RECOGNITION_NBEST);
    let words = WordChannel::for_query(model, query);
    recognize_place(state, &hypotheses, &words, params, rng)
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

    /// Word `w` of a ten-word lexicon is spelled `[3w, 3w + 1, 3w + 2]`, over 30 symbols.
    fn spelling(w: u32) -> Vec<u32> {
        vec![3 * w, 3 * w + 1, 3 * w + 2]
    }

    fn lexicon() -> Vec<(u32, Vec<u32>)> {
        (0..10).map(|w| (w, spelling(w))).collect()
    }

    fn channel(lexicon: &[(u32, Vec<u32>)], error_rate: f64) -> WordChannel<'_> {
        let words = lexicon.iter().map(|(w, s)| (*w, s.as_slice())).collect();
        WordChannel::new(words, EditChannel::new(error_rate, 30))
    }

    fn heard(spellings: Vec<Vec<u32>>, log_prob: f64) -> Hypothesis {
        Hypothesis {
            words: vec![UNKNOWN; spellings.len()],
            spellings,
            log_prob,
        }
    }

    /// Concept 0: word 7 near (0, 0); concept 1: word 9 near (10, 5); both also hear
    /// the carrier word 2 at every event.
    fn two_places() -> ConceptState {
        let mut s = ConceptState::default();
        let empty = Image::from([]);
        for j in 0..6 {
            let d = 0.1 * f64::from(j);
            let near = Event {
                position: [d, -d],
                words: &[7, 2],
                image: &empty,
            };
            let far = Event {
                position: [10.0 + d, 5.0 - d],
                words: &[9, 2],
                image: &empty,
            };
            s.record_at(&near, 0, 0, None);
            s.record_at(&far, 1, 1, None);
        }
        s
    }

    #[test]
    fn heard_words_are_the_channel_mixed_over_the_concepts_words() {
        let s = two_places();
        let lexicon = lexicon();
        let words = channel(&lexicon, 0.3);
        let edit = EditChannel::new(0.3, 30);
        let beta = 0.2;
        let u = vec![27, 28, 5];
        let got = concept_heads(&s, &[heard(vec![u.clone()], 0.0)], &words, beta);
        // p(u | W_l) = Σ_w W_l(w) P(u | w), W_l(w) = (n_lw + β) / (n_l + 10β), directly.
        let p = |l: usize| -> f64 {
            let c = &s.concepts[l];
            let n: f64 = c.words.values().map(|&m| f64::from(m)).sum();
            (0..10)
                .map(|w| {
                    let nw = f64::from(c.words.get(&w).copied().unwrap_or(0));
                    (nw + beta) / (n + 10.0 * beta) * edit.ln_prob(&u, &spelling(w)).exp()
                })
                .sum()
        };
        // Equal priors π: the posterior is p(u | W_l) normalised.
        let (p0, p1) = (p(0), p(1));
        assert!((got[0][0] - (p0 / (p0 + p1)).ln()).abs() < 1e-9);
        assert!((got[0][1] - (p1 / (p0 + p1)).ln()).abs() < 1e-9);
        // A word close to 9's spelling names 9's concept.
        assert!(p1 > 10.0 * p0);
    }

    #[test]
    fn a_misheard_name_still_names_its_place() {
        let s = two_places();
        let lexicon = lexicon();
        let words = channel(&lexicon, 0.25);
        let beta = ConceptParams::default().beta;
        // 9 is [27, 28, 29]: heard with its last syllable replaced and "2" after it.
        let misheard = heard(vec![vec![27, 28, 5], spelling(2)], 0.0);
        let posterior = concept_posterior(&s, std::slice::from_ref(&misheard), &words, beta);
        assert!(posterior[1].exp() > 0.9, "{posterior:?}");
        let total = posterior.iter().map(|p| p.exp()).sum::<f64>();
        assert!((total - 1.0).abs() < 1e-12);
        // The carrier word alone says nothing: both concepts hold it alike.
        let carrier = concept_posterior(&s, &[heard(vec![spelling(2)], 0.0)], &words, beta);
        assert!((carrier[0] - carrier[1]).abs() < 1e-12);
        // Without known words, the concepts keep their prior.
        let none = WordChannel::new(Vec::new(), EditChannel::new(0.25, 30));
        let prior = concept_posterior(&s, &[misheard], &none, beta);
        assert!((prior[0] - 0.5f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn the_error_rate_is_the_lattices_doubt_with_a_uniform_prior() {
        let ids = |r: &str| crate::speech::parse_romaji(r).unwrap();
        let clean = Lattice::from_sequence(&ids("kakito")).unwrap();
        assert!((query_error_rate(&clean) - 1.0 / 5.0).abs() < 1e-12);
        // ka (0.7) or ga (0.3), then to: the best path's doubt is 0.3 over 2 syllables.
        let syllable = |r: &str| ids(r)[0];
        let arc = |from, to, s: &str, p: f64| crate::speech::Arc {
            from,
            to,
            syllable: syllable(s),
            log_prob: p.ln(),
        };
        let noisy = Lattice::new(
            3,
            vec![
                arc(0, 1, "ka", 0.7),
                arc(0, 1, "ga", 0.3),
                arc(1, 2, "to", 1.0),
            ],
        )
        .unwrap();
        assert!((query_error_rate(&noisy) - 1.3 / 4.0).abs() < 1e-12);
    }

    #[test]
    fn the_named_place_is_found() {
        let s = two_places();
        let lexicon = lexicon();
        let words = channel(&lexicon, 0.25);
        let p = ConceptParams::default();
        let mut rng = stream(1, Channel::Evaluation, 0);
        let only = |w: u32| vec![heard(vec![spelling(w)], 0.0)];
        let x = recognize_place(&s, &only(9), &words, &p, &mut rng).unwrap();
        assert!(
            (x[0] - 10.0).abs() < 2.0 && (x[1] - 5.0).abs() < 2.0,
            "{x:?}"
        );
        let x = recognize_place(&s, &only(7), &words, &p, &mut rng).unwrap();
        assert!(x[0].abs() < 2.0 && x[1].abs() < 2.0, "{x:?}");
        // Two hypotheses: the far place wins when its hypothesis is the likelier one.
        let both = |far: f64| {
            vec![
                heard(vec![spelling(9)], far.ln()),
                heard(vec![spelling(7)], (1.0 - far).ln()),
            ]
        };
        let x = recognize_place(&s, &both(0.9), &words, &p, &mut rng).unwrap();
        assert!((x[0] - 10.0).abs() < 2.0, "{x:?}");
        let x = recognize_place(&s, &both(0.1), &words, &p, &mut rng).unwrap();
        assert!(x[0].abs() < 2.0, "{x:?}");
    }
}
