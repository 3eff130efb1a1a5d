//! Segmenting a text corpus: sweeps of the blocked Gibbs sampler with hyperparameter
//! resampling after each sweep and an optional annealing schedule.

use super::corpus::Corpus;
use super::npylm::Npylm;
use super::score::{score, SegmentationScores};
use super::segment::{add_utterance, remove_utterance, sample_segmentation, words};
use crate::rng::{stream, Channel};
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Options of [`segment_text`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentOptions {
    /// Sweeps over the corpus.
    pub iterations: usize,
    /// Longest word (characters).
    pub max_len: usize,
    /// Order of the character model (2 or 3; default 2: on br-phono the bigram spelling
    /// model gave mean token F 0.756 over seeds 1–8, the trigram 0.720 over seeds 1–4).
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
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            iterations: 100,
            max_len: 10,
            char_order: 2,
            word_order: 2,
            seed: 1,
            anneal: 0,
            anneal_from: 0.5,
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

/// Segments `corpus`, calling `report` after each sweep; returns the final word lengths
/// of every utterance.
pub fn segment_text(
    corpus: &Corpus,
    options: &SegmentOptions,
    report: &mut dyn FnMut(&SweepReport),
) -> Vec<Vec<usize>> {
    let mut model = Npylm::new(
        corpus.alphabet.len() as u32,
        options.max_len,
        options.char_order,
    )
    .with_word_order(options.word_order);
    let mut current: Vec<Option<Vec<u32>>> = vec![None; corpus.utterances.len()];
    let mut lengths: Vec<Vec<usize>> = vec![Vec::new(); corpus.utterances.len()];
    let mut order: Vec<usize> = (0..corpus.utterances.len()).collect();
    for iteration in 1..=options.iterations {
        let started = Instant::now();
        let mut rng = stream(options.seed, Channel::Lexicon, iteration as u64);
        let beta = if iteration > options.anneal || options.anneal == 0 {
            1.0
        } else {
            options.anneal_from
                + (1.0 - options.anneal_from) * (iteration - 1) as f64 / options.anneal as f64
        };
        order.shuffle(&mut rng);
        for &u in &order {
            if let Some(ids) = current[u].take() {
                remove_utterance(&mut model, &ids, &mut rng);
            }
            let chars = &corpus.utterances[u];
            model.refresh_stale_length_mass();
            let l = sample_segmentation(&model, chars, beta, &mut rng);
            let ids = words(&mut model, chars, &l);
            add_utterance(&mut model, &ids, &mut rng);
            current[u] = Some(ids);
            lengths[u] = l;
        }
        model.resample_hyperparameters(&mut rng);
        let triples: Vec<(Vec<u32>, Vec<usize>, Vec<usize>)> = corpus
            .utterances
            .iter()
            .zip(&lengths)
            .zip(&corpus.truth)
            .map(|((c, p), t)| (c.clone(), p.clone(), t.clone()))
            .collect();
        let wm = &model.word_model;
        report(&SweepReport {
            iteration,
            seconds: started.elapsed().as_secs_f64(),
            beta,
            scores: score(&triples),
            lambda: model.lambda(),
            word_hyperparameters: [
                (wm.discount(0), wm.strength(0)),
                (wm.discount(1), wm.strength(1)),
            ],
        });
    }
    lengths
}
