//! One particle's spatial concepts, and the joint sampling of `(i_t, C_t)` (SpCoSLAM
//! eq. 24) with the weight factors ω_f and ω_s of eq. 12.

use super::crp::{ln_prior, Choice, ConceptCounts};
use super::multinomial::{ln_plug_in, ln_uniform};
use super::niw::{NiwPrior, PositionStats};
use super::student_t::StudentTError;
use crate::det::DetHashMap;
use crate::rng::draw_log;
use crate::speech::log_sum_exp;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Hyperparameters; defaults are the paper's (α = 20, γ = 10, β = 0.2, χ = 0.2 and the
/// NIW prior m0 = 0, κ0 = 0.001, V0 = diag(2, 2), ν0 = 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConceptParams {
    /// CRP concentration of concepts.
    pub alpha: f64,
    /// CRP concentration of position distributions within a concept.
    pub gamma: f64,
    /// Dirichlet parameter of the word multinomials.
    pub beta: f64,
    /// Dirichlet parameter of the image-feature multinomials.
    pub chi: f64,
    /// Prior of the position distributions.
    pub niw: NiwPrior,
}

impl Default for ConceptParams {
    fn default() -> Self {
        Self {
            alpha: 20.0,
            gamma: 10.0,
            beta: 0.2,
            chi: 0.2,
            niw: NiwPrior::default(),
        }
    }
}

/// What one concept has gathered.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Concept {
    /// Teaching events assigned.
    pub n: u32,
    /// Word counts (by word id).
    pub words: DetHashMap<u32, u32>,
    /// Image-feature counts per dimension.
    pub image: Vec<u32>,
    /// Events per position distribution used by this concept (`n^(l,k)`).
    pub positions: DetHashMap<usize, u32>,
}

/// One teaching event as the concepts see it.
#[derive(Debug, Clone, PartialEq)]
pub struct Event<'a> {
    /// The robot's (estimated) position.
    pub position: [f64; 2],
    /// The words of the segmented utterance (word ids).
    pub words: &'a [u32],
    /// The image-feature histogram.
    pub image: &'a [u32],
}

/// Log weight factors of eq. 12 at one teaching step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepWeights {
    /// `ln p(f_t | C_{1:t−1}, f_{1:t−1})`.
    pub image: f64,
    /// `ln p(S_t | S_{1:t−1}, C_{1:t−1}) − ln p(S_t | S_{1:t−1}, β)`.
    pub words: f64,
}

/// A particle's concepts, position distributions and assignments.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConceptState {
    /// Concepts, by index `l`.
    pub concepts: Vec<Concept>,
    /// Position distributions' statistics, by index `k`.
    pub positions: Vec<PositionStats>,
    /// `(l, k)` of every teaching event so far.
    pub assignments: Vec<(usize, usize)>,
    /// Word counts over all concepts (for the denominator of ω_s).
    pub all_words: DetHashMap<u32, u32>,
}

impl ConceptCounts for ConceptState {
    fn total(&self) -> u32 {
        self.assignments.len() as u32
    }
    fn concept(&self, l: usize) -> u32 {
        self.concepts[l].n
    }
    fn concept_position(&self, l: usize, k: usize) -> u32 {
        self.concepts[l].positions.get(&k).copied().unwrap_or(0)
    }
}

/// Eq. 16 with `G` word types: `Σ_b ln((n_g + β) / (N + G β))`.
pub fn ln_words(counts: &DetHashMap<u32, u32>, words: &[u32], vocabulary: usize, beta: f64) -> f64 {
    let total: f64 = counts.values().map(|&n| f64::from(n)).sum::<f64>() + vocabulary as f64 * beta;
    words
        .iter()
        .map(|w| ((f64::from(counts.get(w).copied().unwrap_or(0)) + beta) / total).ln())
        .sum()
}

impl ConceptState {
    /// Every choice of eq. 24 with its unnormalised log probability, and the per-concept
    /// terms needed for ω (index `concepts.len()` is the new concept).
    pub fn options(
        &self,
        event: &Event,
        vocabulary: usize,
        p: &ConceptParams,
    ) -> Result<Vec<(Choice, f64)>, StudentTError> {
        let dims = event.image.len();
        let prior_position = p
            .niw
            .predictive(&PositionStats::default())?
            .ln_pdf(event.position);
        let mut out = Vec::new();
        for (l, c) in self.concepts.iter().enumerate() {
            let data = ln_words(&c.words, event.words, vocabulary, p.beta)
                + ln_plug_in(&c.image, event.image, p.chi);
            let mut ks: Vec<usize> = c.positions.keys().copied().collect();
            ks.sort_unstable();
            for k in ks {
                let position = p.niw.predictive(&self.positions[k])?.ln_pdf(event.position);
                let choice = Choice::Existing { l, k };
                out.push((
                    choice,
                    data + position + ln_prior(self, choice, p.alpha, p.gamma),
                ));
            }
            let choice = Choice::NewPosition { l };
            out.push((
                choice,
                data + prior_position + ln_prior(self, choice, p.alpha, p.gamma),
            ));
        }
        let data = -(event.words.len() as f64) * (vocabulary.max(1) as f64).ln()
            + ln_uniform(dims, event.image);
        out.push((
            Choice::NewConcept,
            data + prior_position + ln_prior(self, Choice::NewConcept, p.alpha, p.gamma),
        ));
        Ok(out)
    }

    /// ω_f and ω_s of eq. 12 for `event`, from the counts before it is added.
    pub fn weights(&self, event: &Event, vocabulary: usize, p: &ConceptParams) -> StepWeights {
        let n = f64::from(self.total());
        let crp = |l: Option<&Concept>| match l {
            Some(c) => (f64::from(c.n) / (n + p.alpha)).ln(),
            None => (p.alpha / (n + p.alpha)).ln(),
        };
        let dims = event.image.len();
        let mut image = crp(None) + ln_uniform(dims, event.image);
        let mut words = crp(None) - (event.words.len() as f64) * (vocabulary.max(1) as f64).ln();
        for c in &self.concepts {
            image = log_sum_exp(
                image,
                crp(Some(c)) + ln_plug_in(&c.image, event.image, p.chi),
            );
            words = log_sum_exp(
                words,
                crp(Some(c)) + ln_words(&c.words, event.words, vocabulary, p.beta),
            );
        }
        let pooled = ln_words(&self.all_words, event.words, vocabulary, p.beta);
        StepWeights {
            image,
            words: words - pooled,
        }
    }

    /// Samples `(i_t, C_t)` from eq. 24 and records the event; returns the choice and the
    /// weight factors computed before recording it.
    pub fn observe<R: Rng + ?Sized>(
        &mut self,
        event: &Event,
        vocabulary: usize,
        p: &ConceptParams,
        rng: &mut R,
    ) -> Result<(Choice, StepWeights), StudentTError> {
        let weights = self.weights(event, vocabulary, p);
        let options = self.options(event, vocabulary, p)?;
        let scores: Vec<f64> = options.iter().map(|o| o.1).collect();
        let choice = options[draw_log(&scores, rng.random::<f64>())].0;
        self.record(event, choice);
        Ok((choice, weights))
    }

    /// Recounts every concept's words from `words[t]`, the current segmentation of event
    /// `t` (the word segmenter may have revised earlier utterances since they were
    /// recorded); events beyond `words` keep no words.
    pub fn recount_words(&mut self, words: &[Vec<u32>]) {
        for c in &mut self.concepts {
            c.words.clear();
        }
        self.all_words.clear();
        for (&(l, _), ws) in self.assignments.iter().zip(words) {
            for &w in ws {
                *self.concepts[l].words.entry(w).or_default() += 1;
                *self.all_words.entry(w).or_default() += 1;
            }
        }
    }

    /// Adds `event` to the counts under `choice`.
    pub fn record(&mut self, event: &Event, choice: Choice) {
        let (l, k) = match choice {
            Choice::Existing { l, k } => (l, k),
            Choice::NewPosition { l } => (l, self.positions.len()),
            Choice::NewConcept => (self.concepts.len(), self.positions.len()),
        };
        self.record_at(event, l, k);
    }

    /// Adds `event` to concept `l` and position distribution `k`; `l` may be
    /// `concepts.len()` and `k` `positions.len()`, opening a new one.
    pub fn record_at(&mut self, event: &Event, l: usize, k: usize) {
        if l == self.concepts.len() {
            self.concepts.push(Concept {
                image: vec![0; event.image.len()],
                ..Concept::default()
            });
        }
        if k == self.positions.len() {
            self.positions.push(PositionStats::default());
        }
        let c = &mut self.concepts[l];
        c.n += 1;
        *c.positions.entry(k).or_default() += 1;
        for &w in event.words {
            *c.words.entry(w).or_default() += 1;
            *self.all_words.entry(w).or_default() += 1;
        }
        if c.image.len() < event.image.len() {
            c.image.resize(event.image.len(), 0);
        }
        for (slot, &f) in c.image.iter_mut().zip(event.image) {
            *slot += f;
        }
        self.positions[k].add(event.position);
        self.assignments.push((l, k));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};

    fn seeded() -> ConceptState {
        let mut s = ConceptState::default();
        let events = [
            ([1.0, 1.0], vec![0u32, 1], vec![3u32, 0, 1]),
            ([1.2, 0.9], vec![1], vec![2, 1, 1]),
            ([5.0, 4.0], vec![2, 3], vec![0, 4, 0]),
        ];
        let choices = [
            Choice::NewConcept,
            Choice::Existing { l: 0, k: 0 },
            Choice::NewConcept,
        ];
        for ((x, w, f), c) in events.iter().zip(choices) {
            s.record(
                &Event {
                    position: *x,
                    words: w,
                    image: f,
                },
                c,
            );
        }
        s
    }

    #[test]
    fn sampling_follows_the_normalised_options() {
        let state = seeded();
        let p = ConceptParams::default();
        let event = Event {
            position: [1.1, 1.0],
            words: &[1, 2],
            image: &[1, 1, 2],
        };
        let options = state.options(&event, 4, &p).unwrap();
        assert_eq!(options.len(), 5); // (0,0), new k of 0, (1,1), new k of 1, new concept
        let max = options
            .iter()
            .map(|o| o.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = options.iter().map(|o| (o.1 - max).exp()).sum();
        let mut rng = stream(8, Channel::Lexicon, 0);
        let draws = 20_000;
        let mut counts = vec![0usize; options.len()];
        for _ in 0..draws {
            let mut s = state.clone();
            let (c, _) = s.observe(&event, 4, &p, &mut rng).unwrap();
            counts[options.iter().position(|o| o.0 == c).unwrap()] += 1;
        }
        for (i, (c, lp)) in options.iter().enumerate() {
            let want = (lp - max).exp() / total;
            let got = counts[i] as f64 / draws as f64;
            assert!(
                (got - want).abs() < 5.0 * (want * (1.0 - want) / draws as f64).sqrt() + 1e-3,
                "{c:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn weights_match_a_hand_computation() {
        let state = seeded();
        let p = ConceptParams::default();
        let event = Event {
            position: [0.0, 0.0],
            words: &[1],
            image: &[1, 0, 0],
        };
        let w = state.weights(&event, 4, &p);
        // n = 3: concept 0 has 2 events, concept 1 has 1; α = 20.
        // Image: concept 0 counts [5,1,2] → (5.2/8.6); concept 1 [0,4,0] → 0.2/4.6; new → 1/3.
        let image: f64 = 2.0 / 23.0 * (5.2 / 8.6) + 1.0 / 23.0 * (0.2 / 4.6) + 20.0 / 23.0 / 3.0;
        assert!((w.image - image.ln()).abs() < 1e-12);
        // Words with G = 4: concept 0 {0:1, 1:2} → 2.2/3.8; concept 1 {2:1, 3:1} → 0.2/2.8;
        // new → 1/4; pooled {0:1, 1:2, 2:1, 3:1} → 2.2/5.8.
        let words: f64 =
            (2.0 / 23.0 * (2.2 / 3.8) + 1.0 / 23.0 * (0.2 / 2.8) + 20.0 / 23.0 / 4.0) / (2.2 / 5.8);
        assert!((w.words - words.ln()).abs() < 1e-12);
    }

    #[test]
    fn recounting_with_the_recorded_words_changes_nothing() {
        let mut s = seeded();
        let before = s.clone();
        s.recount_words(&[vec![0, 1], vec![1], vec![2, 3]]);
        assert_eq!(s, before);
        s.recount_words(&[vec![4], vec![4], vec![]]);
        assert_eq!(s.concepts[0].words.get(&4), Some(&2));
        assert!(s.concepts[1].words.is_empty());
        assert_eq!(s.all_words.values().sum::<u32>(), 2);
    }

    #[test]
    fn recording_keeps_the_counts_consistent() {
        let s = seeded();
        assert_eq!(s.total(), 3);
        assert_eq!(s.concepts.iter().map(|c| c.n).sum::<u32>(), 3);
        assert_eq!(s.positions.iter().map(|p| p.n).sum::<u32>(), 3);
        assert_eq!(s.concept_position(0, 0), 2);
        assert_eq!(s.concepts[0].image, vec![5, 1, 2]);
    }
}
