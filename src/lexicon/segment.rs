//! Blocked Gibbs sampling of word segmentations under the NPYLM: each utterance's words
//! are removed from the model, a new segmentation is drawn by exact forward filtering
//! and backward sampling over (end position, word length, previous word length) in log
//! space, and its words are added back (Mochihashi et al. 2009, §4).

use super::npylm::{Npylm, BOS, EOS, UNKNOWN};
use crate::rng::draw_log;
use crate::speech::log_sum_exp;
use rand::{Rng, RngExt};

/// What the forward pass needs of one substring.
#[derive(Debug, Clone, Copy)]
struct Sub {
    id: u32,
    /// `P(w | ∅)`: the unigram level's predictive.
    unigram: f64,
}

/// Draws a segmentation (word lengths, in order) of `chars` from the model's posterior,
/// with all log-probabilities scaled by `beta` (1 = the posterior; below 1, annealed).
pub fn sample_segmentation<R: Rng + ?Sized>(
    model: &Npylm,
    chars: &[u32],
    beta: f64,
    rng: &mut R,
) -> Vec<usize> {
    let n = chars.len();
    if n == 0 {
        return Vec::new();
    }
    let max = model.max_len().min(n);
    let wm = &model.word_model;
    let unigram_r = wm.restaurant(&[]);
    // subs[e][k − 1]: the substring of length k ending at e.
    let mut subs: Vec<Vec<Sub>> = vec![Vec::new(); n + 1];
    for e in 1..=n {
        for k in 1..=max.min(e) {
            let spelling = &chars[e - k..e];
            let id = model.id(spelling).unwrap_or(UNKNOWN);
            let base = model.base(spelling);
            subs[e].push(Sub {
                id,
                unigram: wm.predictive_at(unigram_r, 0, id, base),
            });
        }
    }
    let eos_unigram = wm.predictive_at(unigram_r, 0, EOS, model.base_of(EOS));
    let bigram = |previous: u32, w: u32, unigram: f64| -> f64 {
        let r = if previous == UNKNOWN {
            None
        } else {
            wm.restaurant(&[previous])
        };
        wm.predictive_at(r, 1, w, unigram).ln() * beta
    };
    // alpha[e][k − 1]: log of the summed probability of segmentations of chars[..e]
    // whose last word has length k.
    let mut alpha: Vec<Vec<f64>> = vec![Vec::new(); n + 1];
    for e in 1..=n {
        for k in 1..=max.min(e) {
            let w = subs[e][k - 1];
            let s = e - k;
            let a = if s == 0 {
                bigram(BOS, w.id, w.unigram)
            } else {
                let mut acc = f64::NEG_INFINITY;
                for j in 1..=max.min(s) {
                    acc = log_sum_exp(
                        acc,
                        alpha[s][j - 1] + bigram(subs[s][j - 1].id, w.id, w.unigram),
                    );
                }
                acc
            };
            alpha[e].push(a);
        }
    }
    let pick = |scores: &[f64], rng: &mut R| draw_log(scores, rng.random::<f64>());
    let last: Vec<f64> = (1..=max.min(n))
        .map(|k| alpha[n][k - 1] + bigram(subs[n][k - 1].id, EOS, eos_unigram))
        .collect();
    let mut lengths = vec![pick(&last, rng) + 1];
    let mut e = n - lengths[0];
    let mut next = subs[n][lengths[0] - 1];
    while e > 0 {
        let scores: Vec<f64> = (1..=max.min(e))
            .map(|j| alpha[e][j - 1] + bigram(subs[e][j - 1].id, next.id, next.unigram))
            .collect();
        let j = pick(&scores, rng) + 1;
        lengths.push(j);
        next = subs[e][j - 1];
        e -= j;
    }
    lengths.reverse();
    lengths
}

/// Word ids of a segmentation, interning new words.
pub fn words(model: &mut Npylm, chars: &[u32], lengths: &[usize]) -> Vec<u32> {
    let mut out = Vec::with_capacity(lengths.len());
    let mut s = 0;
    for &k in lengths {
        out.push(model.intern(&chars[s..s + k]));
        s += k;
    }
    out
}

/// Adds an utterance's words (with its end) to the model.
pub fn add_utterance<R: Rng + ?Sized>(model: &mut Npylm, ids: &[u32], rng: &mut R) {
    let mut previous = BOS;
    for &w in ids.iter().chain([&EOS]) {
        model.add(previous, w, rng);
        previous = w;
    }
}

/// Removes an utterance's words (with its end) from the model.
pub fn remove_utterance<R: Rng + ?Sized>(model: &mut Npylm, ids: &[u32], rng: &mut R) {
    let mut previous = BOS;
    for &w in ids.iter().chain([&EOS]) {
        model.remove(previous, w, rng);
        previous = w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};

    /// The probability of a segmentation under the model, by the chain rule.
    fn joint(model: &Npylm, chars: &[u32], lengths: &[usize]) -> f64 {
        let mut p = 1.0;
        let mut previous = BOS;
        let mut s = 0;
        for &k in lengths {
            let spelling = &chars[s..s + k];
            let id = model.id(spelling).unwrap_or(UNKNOWN);
            p *= model.prob(previous, id, model.base(spelling));
            previous = id;
            s += k;
        }
        p * model.prob(previous, EOS, model.base_of(EOS))
    }

    fn compositions(n: usize, max: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for k in 1..=max.min(n) {
            for mut rest in compositions(n - k, max) {
                rest.insert(0, k);
                out.push(rest);
            }
        }
        out
    }

    #[test]
    fn ffbs_draws_match_enumerated_posterior() {
        let mut model = Npylm::new(3, 3, 3);
        let mut rng = stream(6, Channel::Lexicon, 0);
        for utterance in [
            [0u32, 1, 2, 0, 1].as_slice(),
            &[2, 2, 0, 1],
            &[0, 1, 0, 1],
            &[1, 2],
        ] {
            let lengths: Vec<usize> = utterance.chunks(2).map(|c| c.len()).collect();
            let ids = words(&mut model, utterance, &lengths);
            add_utterance(&mut model, &ids, &mut rng);
        }
        model.resample_hyperparameters(&mut rng);
        let chars = [0u32, 1, 2, 2, 0];
        let all = compositions(chars.len(), 3);
        let probs: Vec<f64> = all.iter().map(|l| joint(&model, &chars, l)).collect();
        let total: f64 = probs.iter().sum();
        let draws = 40_000;
        let mut counts = vec![0usize; all.len()];
        for _ in 0..draws {
            let l = sample_segmentation(&model, &chars, 1.0, &mut rng);
            counts[all.iter().position(|c| *c == l).unwrap()] += 1;
        }
        for (i, l) in all.iter().enumerate() {
            let p = probs[i] / total;
            let f = counts[i] as f64 / draws as f64;
            let sd = (p * (1.0 - p) / draws as f64).sqrt();
            assert!(
                (f - p).abs() < 5.0 * sd + 1e-4,
                "{l:?}: sampled {f}, posterior {p}"
            );
        }
    }
}
