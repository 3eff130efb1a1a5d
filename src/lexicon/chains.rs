//! Several independent online segmenters of the same utterances — restarts of the
//! sampler, run side by side — whose estimate is the most probable one's
//! ([`OnlineSegmenter::log_joint`]): a search for the most probable segmentation.
//!
//! Why: on a 50-step session the sampler settles early in one of a few regimes — names
//! glued to their carrier phrases, or everything cut into morphemes — and stays there;
//! the regime of whole names and phrases is the most probable under the model (its log
//! joint is 50–70 nats above the others') but one chain in five reaches it. Among 16
//! chains one usually does, and the log joint picks it out (on the default session,
//! seeds 1–6, the most probable of 16 had 6–9 of the 9 names; with the session search's
//! pair merges, [`OnlineOptions::pair_merges`], 8–9).

use super::online::{OnlineOptions, OnlineSegmenter};
use crate::rng::{stream, Channel};
use crate::speech::Lattice;
use rayon::prelude::*;
use std::sync::Arc;

/// Chains that `spcoslam segment --session` runs by default.
pub const SEARCH_CHAINS: usize = 16;

/// Independent segmenters of one utterance stream.
#[derive(Debug, Clone)]
pub struct Chains {
    chains: Vec<OnlineSegmenter>,
    seed: u64,
    steps: u64,
}

impl Chains {
    /// `count` (at least one) empty segmenters; chain j draws at step t from the lexicon
    /// stream `t · count + j` of `seed`, so one chain reproduces a lone segmenter's
    /// draws (stream t).
    pub fn new(options: OnlineOptions, count: usize, seed: u64) -> Self {
        Self {
            chains: vec![OnlineSegmenter::new(options); count.max(1)],
            seed,
            steps: 0,
        }
    }

    /// The segmenters.
    pub fn chains(&self) -> &[OnlineSegmenter] {
        &self.chains
    }

    /// Adds one utterance to every chain (in parallel).
    pub fn observe(&mut self, lattice: Arc<Lattice>) {
        let (count, t, seed) = (self.chains.len() as u64, self.steps, self.seed);
        self.chains
            .par_iter_mut()
            .enumerate()
            .for_each(|(j, chain)| {
                let mut rng = stream(seed, Channel::Lexicon, t * count + j as u64);
                chain.observe(lattice.clone(), &mut rng);
            });
        self.steps += 1;
    }

    /// The index of the most probable chain (the first of equals) and its log joint.
    pub fn best(&self) -> (usize, f64) {
        let scores: Vec<f64> = self.chains.par_iter().map(|c| c.log_joint()).collect();
        let best = most_probable(&scores);
        (best, scores[best])
    }
}

/// The index of the largest of `scores` (log joints; the first of equals; 0 if empty).
pub(super) fn most_probable(scores: &[f64]) -> usize {
    let mut best = 0;
    for (j, &s) in scores.iter().enumerate() {
        if s > scores[best] {
            best = j;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::super::online::tests::{patterned, tiny};
    use super::*;

    #[test]
    fn one_chain_is_a_lone_segmenter() {
        let mut chains = Chains::new(tiny(), 1, 9);
        let mut lone = OnlineSegmenter::new(tiny());
        for (t, u) in patterned(12).into_iter().enumerate() {
            chains.observe(u.clone());
            lone.observe(u, &mut stream(9, Channel::Lexicon, t as u64));
        }
        assert_eq!(chains.chains()[0].segmentations(), lone.segmentations());
        assert_eq!(chains.best(), (0, lone.log_joint()));
    }

    #[test]
    fn the_best_chain_has_the_highest_log_joint_and_runs_repeat() {
        let run = || {
            let mut chains = Chains::new(tiny(), 4, 2);
            for u in patterned(12) {
                chains.observe(u);
            }
            chains
        };
        let (a, b) = (run(), run());
        let segmentations = |c: &Chains| -> Vec<Vec<Vec<u32>>> {
            c.chains()
                .iter()
                .map(|s| s.segmentations().to_vec())
                .collect()
        };
        assert_eq!(segmentations(&a), segmentations(&b));
        let scores: Vec<f64> = a.chains().iter().map(|s| s.log_joint()).collect();
        let (best, score) = a.best();
        assert_eq!(score, scores[best]);
        assert!(scores.iter().all(|&s| s <= score));
        // The chains go separate ways.
        let all = segmentations(&a);
        assert!(all.iter().any(|s| *s != all[0]));
    }
}
