//! Online segmentation (Algorithm 1, line 20, for one particle): each new lattice is
//! decoded into words by sampling from the current model, then the last `lag`
//! utterances (the new one included) are resampled for a few sweeps — fixed-lag
//! rejuvenation, as in SpCoSLAM 2.0. Older utterances keep their words in the counts,
//! frozen, so a step costs O(lag), not O(t).
//!
//! State and its cost: a particle holds its whole model (restaurants, lexicon, the
//! known-word prefix tree), every utterance's word ids (a few u32 per step) and the
//! lattices of the window behind shared pointers, so cloning one at resampling copies
//! the model — which grows with the distinct words and contexts seen, not with the number
//! of steps — and never a lattice. A shared frozen history with per-particle deltas
//! would make clones cheaper still but every probability lookup slower; the measured
//! clone cost (`cargo bench --bench segment`) is small next to one step, so the
//! particles own their models.

use super::decode::sample_lattice;
use super::npylm::Npylm;
use super::segment::{add_utterance, remove_utterance};
use super::spans::Scales;
use crate::speech::Lattice;
use rand::Rng;
use std::sync::Arc;

/// Settings of an online segmenter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineOptions {
    /// Symbols of the alphabet (syllables: 115).
    pub chars: u32,
    /// Longest word, in symbols.
    pub max_len: usize,
    /// Order of the spelling model (2 or 3).
    pub char_order: usize,
    /// Utterances rejuvenated at each step, the new one included.
    pub lag: usize,
    /// Sweeps over the window per step.
    pub sweeps: usize,
    /// Exponents of the language and acoustic models.
    pub scales: Scales,
}

impl OnlineOptions {
    /// Defaults for syllable lattices: words of at most 10 syllables, trigram spelling
    /// model, LAG = 10, 2 sweeps, acoustic scale 1 (our lattices' probabilities are
    /// calibrated: they are the channel's own).
    pub fn syllables() -> Self {
        Self {
            chars: crate::speech::COUNT as u32,
            max_len: 10,
            char_order: 3,
            lag: 10,
            sweeps: 2,
            scales: Scales::default(),
        }
    }
}

/// One particle's online segmenter.
#[derive(Debug, Clone)]
pub struct OnlineSegmenter {
    model: Npylm,
    options: OnlineOptions,
    /// Word ids of every utterance so far.
    segmentations: Vec<Vec<u32>>,
    /// Lattices of the last `lag` utterances, oldest first.
    window: Vec<Arc<Lattice>>,
}

impl OnlineSegmenter {
    /// An empty segmenter.
    pub fn new(options: OnlineOptions) -> Self {
        Self {
            model: Npylm::new(options.chars, options.max_len, options.char_order),
            options,
            segmentations: Vec::new(),
            window: Vec::new(),
        }
    }

    /// The model (LM_t of this particle).
    pub fn model(&self) -> &Npylm {
        &self.model
    }

    /// The first utterance of the window: only it and later ones may change their words.
    pub fn window_start(&self) -> usize {
        self.segmentations.len() - self.window.len()
    }

    /// Word ids of every utterance so far, in order.
    pub fn segmentations(&self) -> &[Vec<u32>] {
        &self.segmentations
    }

    /// The spellings of utterance `t`'s words (0-based).
    pub fn words(&self, t: usize) -> Vec<Vec<u32>> {
        self.segmentations[t]
            .iter()
            .map(|&w| self.model.spelling(w).to_vec())
            .collect()
    }

    /// Adds one utterance's lattice and rejuvenates the window, drawing from `rng` (the
    /// caller's: a particle's stream for this step, so that copies made by resampling
    /// go separate ways).
    pub fn observe<R: Rng + ?Sized>(&mut self, lattice: Arc<Lattice>, rng: &mut R) {
        let scales = self.options.scales;
        let decoded = sample_lattice(&self.model, &lattice, scales, rng);
        let ids = self.intern(&decoded.words);
        add_utterance(&mut self.model, &ids, rng);
        self.segmentations.push(ids);
        self.window.push(lattice);
        if self.window.len() > self.options.lag.max(1) {
            // Leaves the window: its words stay in the counts, frozen.
            self.window.remove(0);
        }
        self.rejuvenate(self.options.sweeps, rng);
    }

    /// `sweeps` blocked Gibbs sweeps over the window, then the hyperparameters.
    pub fn rejuvenate<R: Rng + ?Sized>(&mut self, sweeps: usize, rng: &mut R) {
        let scales = self.options.scales;
        let first = self.segmentations.len() - self.window.len();
        for _ in 0..sweeps {
            for (j, lattice) in self.window.iter().enumerate() {
                let slot = first + j;
                remove_utterance(&mut self.model, &self.segmentations[slot], rng);
                let decoded = sample_lattice(&self.model, lattice, scales, rng);
                let ids = decoded
                    .words
                    .iter()
                    .map(|w| self.model.intern(w))
                    .collect::<Vec<_>>();
                add_utterance(&mut self.model, &ids, rng);
                self.segmentations[slot] = ids;
            }
        }
        self.model.resample_hyperparameters(rng);
    }

    fn intern(&mut self, words: &[Vec<u32>]) -> Vec<u32> {
        words.iter().map(|w| self.model.intern(w)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};
    use crate::speech::Syllable;

    #[test]
    fn same_seed_same_segmentations_and_only_the_window_changes() {
        let utterances: Vec<Arc<Lattice>> = (0..30u8)
            .map(|k| {
                let s: Vec<Syllable> = [k % 3, 1, 2, (k + 1) % 3, 0, 1]
                    .iter()
                    .map(|&c| Syllable(c))
                    .collect();
                Arc::new(Lattice::from_sequence(&s).unwrap())
            })
            .collect();
        let options = OnlineOptions {
            chars: 3,
            max_len: 4,
            lag: 5,
            ..OnlineOptions::syllables()
        };
        let run = |seed| {
            let mut s = OnlineSegmenter::new(options);
            let mut history = Vec::new();
            for (t, u) in utterances.iter().enumerate() {
                s.observe(u.clone(), &mut stream(seed, Channel::Lexicon, t as u64));
                history.push(s.segmentations().to_vec());
            }
            (s, history)
        };
        let ((a, ha), (_, hb)) = (run(1), run(1));
        assert_eq!(ha, hb);
        for t in 1..ha.len() {
            // Utterances that have left the window keep their words.
            let frozen = (t + 1).saturating_sub(options.lag);
            assert_eq!(ha[t][..frozen], ha[t - 1][..frozen], "step {t}");
        }
        for (t, u) in utterances.iter().enumerate() {
            let spelled: Vec<u32> = a.words(t).concat();
            let truth: Vec<u32> = u.best_path().iter().map(|s| u32::from(s.0)).collect();
            assert_eq!(spelled, truth);
        }
    }
}
