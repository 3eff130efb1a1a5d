//! Segmenting a text corpus: sweeps of the blocked Gibbs sampler with hyperparameter
//! resampling after each sweep, an optional annealing schedule and rejuvenation of
//! earlier utterances during the first sweep; several independent chains, of which the
//! most probable is reported.
//!
//! Why chains: most of a chain's final score is fixed in its first sweep, which settles
//! in one of a few regimes (on br-phono: contractions such as "what's" kept whole, or
//! split off as words `s`, `z`, `ts`; or short words everywhere) that later sweeps do not
//! leave. With rejuvenation the model's log joint ([`log_joint`]) ranks the regimes as
//! token F does, so keeping the most probable of a few chains avoids the poor ones.

use super::chains::most_probable;
use super::corpus::Corpus;
use super::npylm::Npylm;
use super::score::{score, SegmentationScores};
use super::segment::{
    add_utterance, add_utterance_scored, remove_utterance, sample_segmentation, words,
};
use crate::rng::{stream, Channel};
use rand::seq::SliceRandom;
use rand::{Rng, RngExt};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Options of [`segment_text`]. The defaults are those of `spcoslam segment --text`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentOptions {
    /// Sweeps over the corpus.
    pub iterations: usize,
    /// Longest word (characters).
    pub max_len: usize,
    /// Order of the character model (2 or 3; default 2: on br-phono the bigram spelling
    /// model gave mean token F 0.756 over seeds 1–8, the trigram 0.720 over seeds 1–4,
    /// both without rejuvenation).
    pub char_order: usize,
    /// Order of the word model (2 or 3).
    pub word_order: usize,
    /// Seed of the sampler's streams.
    pub seed: u64,
    /// Sweeps over which the inverse temperature goes linearly from `anneal_from` to 1.
    pub anneal: usize,
    /// Inverse temperature of the first sweep. Above 1 the first sweeps are sharpened
    /// towards the most probable segmentations: on br-phono a start at 4 gave the best
    /// token F, one at 0.5 (a hot start) the worst.
    pub anneal_from: f64,
    /// First sweep only: after each utterance is added, this many utterances drawn
    /// uniformly from those added so far (itself included) are segmented again. The
    /// first sweep is sequential: without it an utterance segmented while the model
    /// was nearly empty keeps that segmentation in the counts until the second sweep,
    /// and the words it made draw later utterances to them. On br-phono, 2 raised the
    /// mean token F of single chains over seeds 1–11 from 0.735 to 0.765.
    pub rejuvenation: usize,
    /// Independent chains (at least one, run in parallel); the one with the highest
    /// [`log_joint`] is reported.
    pub chains: usize,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            iterations: 150,
            max_len: 10,
            char_order: 2,
            word_order: 2,
            seed: 1,
            anneal: 15,
            anneal_from: 4.0,
            rejuvenation: 2,
            chains: 4,
        }
    }
}

impl SegmentOptions {
    /// An empty model of these orders and longest word over `corpus`'s alphabet.
    fn empty_model(&self, corpus: &Corpus) -> Npylm {
        Npylm::new(corpus.alphabet.len() as u32, self.max_len, self.char_order)
            .with_word_order(self.word_order)
    }

    /// The inverse temperature of sweep `iteration` (from 1).
    fn beta(&self, iteration: usize) -> f64 {
        if iteration > self.anneal || self.anneal == 0 {
            1.0
        } else {
            self.anneal_from
                + (1.0 - self.anneal_from) * (iteration - 1) as f64 / self.anneal as f64
        }
    }
}

/// What one sweep achieved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepReport {
    /// Sweep number, from 1.
    pub iteration: usize,
    /// Wall time of the sweep (s).
    pub seconds: f64,
    /// Inverse temperature used.
    pub beta: f64,
    /// Scores of the segmentation after the sweep.
    pub scores: SegmentationScores,
    /// The word-length Poisson's λ after the sweep.
    pub lambda: f64,
    /// Word model discounts and strengths (unigram, bigram level).
    pub word_hyperparameters: [(f64, f64); 2],
}

/// The model and every utterance's current segmentation.
struct Sampler<'c> {
    corpus: &'c Corpus,
    model: Npylm,
    /// Word ids of each utterance in the model (`None` before its first draw).
    current: Vec<Option<Vec<u32>>>,
}

impl<'c> Sampler<'c> {
    /// The empty model of `options`, no utterance drawn yet.
    fn new(corpus: &'c Corpus, options: &SegmentOptions) -> Self {
        Self {
            corpus,
            model: options.empty_model(corpus),
            current: vec![None; corpus.utterances.len()],
        }
    }

    /// Every utterance's word lengths (empty before its first draw).
    fn lengths(&self) -> Vec<Vec<usize>> {
        let length = |&w: &u32| self.model.spelling(w).len();
        let of = |ids: &Option<Vec<u32>>| ids.iter().flatten().map(length).collect();
        self.current.iter().map(of).collect()
    }

    /// One blocked Gibbs step on utterance `u`: its words leave the model, a
    /// segmentation is drawn given all the others (forward filtering, backward sampling
    /// at inverse temperature `beta`) and its words are added.
    fn resample<R: Rng + ?Sized>(&mut self, u: usize, beta: f64, rng: &mut R) {
        if let Some(ids) = self.current[u].take() {
            remove_utterance(&mut self.model, &ids, rng);
        }
        let chars = &self.corpus.utterances[u];
        self.model.refresh_stale_length_mass();
        let l = sample_segmentation(&self.model, chars, beta, rng);
        let ids = words(&mut self.model, chars, &l);
        add_utterance(&mut self.model, &ids, rng);
        self.current[u] = Some(ids);
    }
}

/// One chain: segments `corpus` with the streams of chain `chain` (chain 0 draws
/// sweep `i` from lexicon stream `i` of the seed, chain `j` from `j · 2³² + i`), calling
/// `report` after each sweep; returns every utterance's final word lengths.
pub fn segment_chain(
    corpus: &Corpus,
    options: &SegmentOptions,
    chain: usize,
    report: &mut dyn FnMut(&SweepReport),
) -> Vec<Vec<usize>> {
    let mut sampler = Sampler::new(corpus, options);
    let n = corpus.utterances.len();
    let mut order: Vec<usize> = (0..n).collect();
    for iteration in 1..=options.iterations {
        let started = Instant::now();
        let index = ((chain as u64) << 32) + iteration as u64;
        let mut rng = stream(options.seed, Channel::Lexicon, index);
        let beta = options.beta(iteration);
        order.shuffle(&mut rng);
        for (added, &u) in order.iter().enumerate() {
            sampler.resample(u, beta, &mut rng);
            if iteration == 1 {
                for _ in 0..options.rejuvenation {
                    let earlier = order[rng.random_range(0..=added)];
                    sampler.resample(earlier, beta, &mut rng);
                }
            }
        }
        sampler.model.resample_hyperparameters(&mut rng);
        let model = &sampler.model;
        let wm = &model.word_model;
        report(&SweepReport {
            iteration,
            seconds: started.elapsed().as_secs_f64(),
            beta,
            scores: scores_of(corpus, &sampler.lengths()),
            lambda: model.lambda(),
            word_hyperparameters: [
                (wm.discount(0), wm.strength(0)),
                (wm.discount(1), wm.strength(1)),
            ],
        });
    }
    sampler.lengths()
}

/// The scores of the segmentation `lengths` of `corpus` against its truth.
fn scores_of(corpus: &Corpus, lengths: &[Vec<usize>]) -> SegmentationScores {
    let triples: Vec<(Vec<u32>, Vec<usize>, Vec<usize>)> = corpus
        .utterances
        .iter()
        .zip(lengths)
        .zip(&corpus.truth)
        .map(|((c, p), t)| (c.clone(), p.clone(), t.clone()))
        .collect();
    score(&triples)
}

/// `ln p(S)`, the log probability of the segmentation `lengths` of `corpus` under the
/// model of `options` by the chain rule: the utterances' words are added in corpus
/// order to an empty model with the initial hyperparameters, each scored by its
/// predictive probability before it is added (the seating drawn from a stream fixed by
/// `options.seed`, so among the chains of one run the figure is a function of the
/// segmentation alone). `−∞` if a word is longer than `options.max_len`.
pub fn log_joint(corpus: &Corpus, lengths: &[Vec<usize>], options: &SegmentOptions) -> f64 {
    let mut model = options.empty_model(corpus);
    let mut rng = stream(options.seed, Channel::Lexicon, u64::MAX >> 1);
    let mut total = 0.0;
    for (chars, l) in corpus.utterances.iter().zip(lengths) {
        let ids = words(&mut model, chars, l);
        total += add_utterance_scored(&mut model, &ids, &mut rng);
        model.refresh_stale_length_mass();
    }
    total
}

/// What one chain ended with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainResult {
    /// Every utterance's word lengths.
    pub lengths: Vec<Vec<usize>>,
    /// Its [`log_joint`].
    pub log_joint: f64,
    /// Its scores against the truth.
    pub scores: SegmentationScores,
}

/// The chains of [`segment_text`] and the one reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextSegmentation {
    /// Every chain, by index.
    pub chains: Vec<ChainResult>,
    /// The index of the most probable chain (highest log joint; the first of equals).
    pub best: usize,
}

impl TextSegmentation {
    /// The reported chain.
    pub fn best(&self) -> &ChainResult {
        &self.chains[self.best]
    }

    /// Per chain, a line of its log joint and scores; the reported one marked.
    pub fn summary(&self) -> String {
        let lines: Vec<String> = self
            .chains
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let s = &c.scores;
                let mark = if j == self.best { "  <- reported (most probable)" } else { "" };
                format!(
                    "chain {j}: log joint {:.1}  token P/R/F {:.3}/{:.3}/{:.3}  boundary F {:.3}  lexicon F {:.3}{mark}",
                    c.log_joint, s.token.precision, s.token.recall, s.token.f, s.boundary.f, s.lexicon.f
                )
            })
            .collect();
        lines.join("\n")
    }
}

/// `sweep 10 (0.52 s, beta 1.00): token P/R/F …`: the sweep's scores and hyperparameters.
impl std::fmt::Display for SweepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.scores;
        let [(d1, t1), (d2, t2)] = self.word_hyperparameters;
        write!(
            f,
            "sweep {:>4} ({:.2} s, beta {:.2}): token P/R/F {:.3}/{:.3}/{:.3}  boundary F {:.3}  lexicon F {:.3}  (λ {:.2}, word d/θ {d1:.2}/{t1:.1} {d2:.2}/{t2:.1})",
            self.iteration, self.seconds, self.beta, s.token.precision, s.token.recall, s.token.f, s.boundary.f, s.lexicon.f, self.lambda
        )
    }
}

/// Segments `corpus` with `options.chains` independent chains in parallel (each as
/// [`segment_chain`], so a chain's result does not depend on the others or on the
/// threads), calling `report(chain, sweep)` after each sweep of each.
pub fn segment_text(
    corpus: &Corpus,
    options: &SegmentOptions,
    report: &(dyn Fn(usize, &SweepReport) + Sync),
) -> TextSegmentation {
    let chains: Vec<ChainResult> = (0..options.chains.max(1))
        .into_par_iter()
        .map(|chain| {
            let lengths = segment_chain(corpus, options, chain, &mut |r| report(chain, r));
            ChainResult {
                log_joint: log_joint(corpus, &lengths, options),
                scores: scores_of(corpus, &lengths),
                lengths,
            }
        })
        .collect();
    let scores: Vec<f64> = chains.iter().map(|c| c.log_joint).collect();
    let best = most_probable(&scores);
    TextSegmentation { chains, best }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// However often the first sweep redoes utterances, each is in the model once: the
    /// bigram restaurants hold one customer per word and end of every utterance, and
    /// each utterance's stored words spell it.
    #[test]
    fn rejuvenation_keeps_every_utterance_in_the_model_once() {
        let text = "yuwanttusiD6bUk\nlUkD*z6b7\n&nd6dOgi\nyuwantIt\nlUk&tDIs\n".repeat(20);
        let corpus = Corpus::parse(Path::new("c.txt"), &text).unwrap();
        let options = SegmentOptions {
            rejuvenation: 3,
            ..SegmentOptions::default()
        };
        let n = corpus.utterances.len();
        let mut sampler = Sampler::new(&corpus, &options);
        let mut rng = stream(1, Channel::Lexicon, 1);
        for u in 0..n {
            sampler.resample(u, 4.0, &mut rng);
            for _ in 0..options.rejuvenation {
                let earlier = rng.random_range(0..=u);
                sampler.resample(earlier, 4.0, &mut rng);
            }
        }
        let customers: u32 = sampler
            .model
            .word_model
            .restaurants_at(1)
            .map(|(_, r)| r.customers())
            .sum();
        let tokens: usize = sampler
            .current
            .iter()
            .flatten()
            .map(|ids| ids.len() + 1)
            .sum();
        assert_eq!(customers as usize, tokens);
        for u in 0..n {
            let ids = sampler.current[u].as_ref().unwrap();
            let spelled: Vec<u32> = ids
                .iter()
                .flat_map(|&w| sampler.model.spelling(w).to_vec())
                .collect();
            assert_eq!(spelled, corpus.utterances[u]);
        }
    }
}
