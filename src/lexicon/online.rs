//! Online segmentation (Algorithm 1, line 20, for one particle): each new utterance is
//! segmented from the current model, then the last `lag` utterances (the new one
//! included) are resampled for a few sweeps — fixed-lag rejuvenation, as in SpCoSLAM
//! 2.0. Older utterances keep their segmentation in the counts, so a step costs O(lag),
//! not O(t).
//!
//! State and its cost: a particle holds its whole model (restaurants, lexicon) and the
//! word ids of the utterances still inside the lag window; cloning a particle at
//! resampling copies the model, which grows with the number of distinct words and
//! contexts seen, not with steps × particles of history (`spcoslam bench`-style figures
//! are in the closing notes of issue 5).

use super::npylm::Npylm;
use super::segment::{add_utterance, remove_utterance, sample_segmentation, words};
use crate::rng::{stream, Channel};
use std::collections::VecDeque;

/// Stream index base of online steps (below it: the batch sweeps).
const ONLINE_STREAM_BASE: u64 = 1 << 40;

/// One particle's online segmenter.
#[derive(Debug, Clone)]
pub struct OnlineSegmenter {
    model: Npylm,
    /// `(utterance, its word ids)` of the last `lag` utterances, oldest first.
    window: VecDeque<(Vec<u32>, Vec<u32>)>,
    lag: usize,
    sweeps: usize,
    seed: u64,
    steps: u64,
}

impl OnlineSegmenter {
    /// A segmenter over `chars` symbols with words of at most `max_len`, a character model
    /// of order `char_order`, rejuvenating the last `lag` utterances for `sweeps` sweeps.
    pub fn new(
        chars: u32,
        max_len: usize,
        char_order: usize,
        lag: usize,
        sweeps: usize,
        seed: u64,
    ) -> Self {
        Self {
            model: Npylm::new(chars, max_len, char_order),
            window: VecDeque::new(),
            lag: lag.max(1),
            sweeps,
            seed,
            steps: 0,
        }
    }

    /// The model.
    pub fn model(&self) -> &Npylm {
        &self.model
    }

    /// Adds one utterance and rejuvenates the window; returns the word lengths of every
    /// utterance in the window after it, oldest first.
    pub fn observe(&mut self, utterance: &[u32]) -> Vec<Vec<usize>> {
        self.steps += 1;
        let mut rng = stream(self.seed, Channel::Lexicon, ONLINE_STREAM_BASE + self.steps);
        let lengths = sample_segmentation(&self.model, utterance, 1.0, &mut rng);
        let ids = words(&mut self.model, utterance, &lengths);
        add_utterance(&mut self.model, &ids, &mut rng);
        self.window.push_back((utterance.to_vec(), ids));
        if self.window.len() > self.lag {
            // Leaves the window: its words stay in the counts, frozen.
            self.window.pop_front();
        }
        for _ in 0..self.sweeps {
            for slot in self.window.iter_mut() {
                remove_utterance(&mut self.model, &slot.1, &mut rng);
                let l = sample_segmentation(&self.model, &slot.0, 1.0, &mut rng);
                slot.1 = words(&mut self.model, &slot.0, &l);
                add_utterance(&mut self.model, &slot.1, &mut rng);
            }
        }
        self.model.resample_hyperparameters(&mut rng);
        self.window
            .iter()
            .map(|(_, ids)| ids.iter().map(|&w| self.model.spelling(w).len()).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_segmentations_and_the_window_is_bounded() {
        let utterances: Vec<Vec<u32>> = (0..30u32)
            .map(|k| vec![k % 3, 1, 2, (k + 1) % 3, 0, 1])
            .collect();
        let run = |seed| {
            let mut s = OnlineSegmenter::new(3, 4, 3, 5, 2, seed);
            utterances.iter().map(|u| s.observe(u)).collect::<Vec<_>>()
        };
        let (a, b) = (run(1), run(1));
        assert_eq!(a, b);
        assert!(a.iter().all(|w| w.len() <= 5));
        for (t, window) in a.iter().enumerate() {
            // The newest utterance is last, and every segmentation covers its utterance.
            let first = t + 1 - window.len();
            for (j, l) in window.iter().enumerate() {
                assert_eq!(l.iter().sum::<usize>(), utterances[first + j].len());
            }
        }
    }
}
