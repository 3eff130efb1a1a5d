//! One particle's spatial concepts, and the joint sampling of `(i_t, C_t)` (SpCoSLAM
//! eq. 24) with the weight factors ω_f and ω_s of eq. 12.

use super::crp::{ln_prior, Choice, ConceptCounts};
use super::multinomial::{ln_plug_in, ln_uniform};
use super::niw::{NiwPrior, PositionStats};
use super::student_t::StudentTError;
use crate::det::DetHashMap;
use crate::math::log_sum_exp;
use crate::rng::draw_log;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// An image-feature histogram, shared by every particle that records it.
pub type Image = Arc<[u32]>;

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
    /// Forgetting: each concept's word and image-feature counts hold only its `memory`
    /// most recent events (`None`: every event, the paper's model).
    pub memory: Option<usize>,
}

impl Default for ConceptParams {
    fn default() -> Self {
        Self {
            alpha: 20.0,
            gamma: 10.0,
            beta: 0.2,
            chi: 0.2,
            niw: NiwPrior::default(),
            memory: None,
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
    /// Its events, in order (kept by states that learn online).
    pub members: Vec<usize>,
}

/// One teaching event as the concepts see it.
#[derive(Debug, Clone, PartialEq)]
pub struct Event<'a> {
    /// The robot's (estimated) position.
    pub position: [f64; 2],
    /// The words of the segmented utterance (word ids).
    pub words: &'a [u32],
    /// The image-feature histogram.
    pub image: &'a Image,
}

/// What a state keeps of each event, to take it out again or forget its data.
#[derive(Debug, Clone, PartialEq)]
struct Recorded {
    position: [f64; 2],
    words: Vec<u32>,
    image: Image,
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
    /// Each event's data, by event.
    recorded: Vec<Recorded>,
    /// Events in the counts (an event being resampled is out).
    events: u32,
}

impl ConceptCounts for ConceptState {
    fn total(&self) -> u32 {
        self.events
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
        self.record(event, choice, p.memory);
        Ok((choice, weights))
    }

    /// Per concept, its name spelled by `spell`: the word through which it carries most
    /// of the mutual information between words and concepts,
    /// `argmax_w p(w | l) ln(p(w | l) / p(w))` with the counted `p(w | l) = n_lw / N_l`
    /// and `p(w) = n_w / N` (the place-word selection of SpCoA++). A carrier fragment heard
    /// alike in every concept (`desu`) has `p(w | l) ≈ p(w)` and scores about 0 however
    /// often it is counted, where the most probable word, argmax W_l, would be it as often
    /// as the name. Of equals the first by spelling; `None` for a concept without words.
    pub fn names(&self, spell: &dyn Fn(u32) -> String) -> Vec<Option<String>> {
        let total: f64 = self.all_words.values().map(|&n| f64::from(n)).sum();
        self.concepts
            .iter()
            .map(|c| {
                let tokens: f64 = c.words.values().map(|&n| f64::from(n)).sum();
                c.words
                    .iter()
                    .filter(|(_, &n)| n > 0)
                    .map(|(&w, &n)| {
                        let in_concept = f64::from(n) / tokens;
                        let overall = f64::from(self.all_words[&w]) / total;
                        (in_concept * (in_concept / overall).ln(), spell(w))
                    })
                    .max_by(|a, b| a.0.total_cmp(&b.0).then_with(|| b.1.cmp(&a.1)))
                    .map(|(_, word)| word)
            })
            .collect()
    }

    /// A state holding these counts (read from a saved model: its events' data are not
    /// kept, so it can answer queries but not be taught further).
    pub fn from_counts(
        concepts: Vec<Concept>,
        positions: Vec<PositionStats>,
        assignments: Vec<(usize, usize)>,
    ) -> Self {
        let mut all_words: DetHashMap<u32, u32> = DetHashMap::default();
        for c in &concepts {
            for (&w, &n) in &c.words {
                *all_words.entry(w).or_default() += n;
            }
        }
        Self {
            events: concepts.iter().map(|c| c.n).sum(),
            concepts,
            positions,
            assignments,
            all_words,
            recorded: Vec::new(),
        }
    }

    /// Event `t`'s words are now `words` (the word segmenter revised its utterance).
    pub fn revise_words(&mut self, t: usize, words: &[u32], memory: Option<usize>) {
        if self.recorded[t].words == words {
            return;
        }
        let l = self.assignments[t].0;
        let counted = self.counted(l, t, memory);
        if counted {
            self.count_data(l, t, false);
        }
        self.recorded[t].words = words.to_vec();
        if counted {
            self.count_data(l, t, true);
        }
    }

    /// Whether event `t` of concept `l` is among the `memory` most recent of its members.
    fn counted(&self, l: usize, t: usize, memory: Option<usize>) -> bool {
        let Some(m) = memory else { return true };
        let members = &self.concepts[l].members;
        members.iter().rev().take(m).any(|&u| u == t)
    }

    /// Adds (or, with `add = false`, takes away) event `t`'s words and image features
    /// to concept `l`'s counts.
    fn count_data(&mut self, l: usize, t: usize, add: bool) {
        let Recorded { words, image, .. } = &self.recorded[t];
        let c = &mut self.concepts[l];
        let step = |counts: &mut DetHashMap<u32, u32>, w: u32| {
            let n = counts.entry(w).or_default();
            if add {
                *n += 1;
            } else {
                *n -= 1;
                if *n == 0 {
                    counts.remove(&w);
                }
            }
        };
        for &w in words {
            step(&mut c.words, w);
            step(&mut self.all_words, w);
        }
        if c.image.len() < image.len() {
            c.image.resize(image.len(), 0);
        }
        for (slot, &f) in c.image.iter_mut().zip(image.iter()) {
            *slot = if add { *slot + f } else { *slot - f };
        }
    }

    /// Adds (or takes away) the data of concept `l`'s member just behind its window of
    /// `memory` latest events, if it has one.
    fn count_member_behind(&mut self, l: usize, memory: Option<usize>, add: bool) {
        let members = &self.concepts[l].members;
        if let Some(m) = memory.filter(|&m| members.len() > m) {
            let behind = members[members.len() - 1 - m];
            self.count_data(l, behind, add);
        }
    }

    /// Takes event `t` out of the counts (its data, its concept and position
    /// distribution), keeping what it was recorded with; returns its `(l, k)`.
    fn take_out(&mut self, t: usize, memory: Option<usize>) -> (usize, usize) {
        let (l, k) = self.assignments[t];
        if self.counted(l, t, memory) {
            self.count_data(l, t, false);
            // The member behind the window comes into it.
            self.count_member_behind(l, memory, true);
        }
        let c = &mut self.concepts[l];
        c.members.retain(|&u| u != t);
        c.n -= 1;
        let nlk = c.positions.entry(k).or_default();
        *nlk -= 1;
        if *nlk == 0 {
            c.positions.remove(&k);
        }
        self.positions[k].remove(self.recorded[t].position);
        self.events -= 1;
        (l, k)
    }

    /// Puts event `t`, taken out before, back under concept `l` and position
    /// distribution `k` (either may be new).
    fn put_back(&mut self, t: usize, l: usize, k: usize, memory: Option<usize>) {
        self.open(l, k, self.recorded[t].image.len());
        let members = &mut self.concepts[l].members;
        let at = members.partition_point(|&u| u < t);
        members.insert(at, t);
        if self.counted(l, t, memory) {
            self.count_data(l, t, true);
            // The member pushed out of the window leaves it.
            self.count_member_behind(l, memory, false);
        }
        let c = &mut self.concepts[l];
        c.n += 1;
        *c.positions.entry(k).or_default() += 1;
        self.positions[k].add(self.recorded[t].position);
        self.assignments[t] = (l, k);
        self.events += 1;
    }

    /// Rejuvenation of event `t`: `(i_t, C_t)` drawn again from eq. 24 given every other
    /// event (a Gibbs step, which leaves the posterior, and so the particle's weight,
    /// unchanged).
    pub fn resample_event<R: Rng + ?Sized>(
        &mut self,
        t: usize,
        vocabulary: usize,
        p: &ConceptParams,
        rng: &mut R,
    ) -> Result<(), StudentTError> {
        self.take_out(t, p.memory);
        let Recorded {
            position,
            words,
            image,
        } = self.recorded[t].clone();
        let event = Event {
            position,
            words: &words,
            image: &image,
        };
        let options = self.options(&event, vocabulary, p)?;
        let scores: Vec<f64> = options.iter().map(|o| o.1).collect();
        let (l, k) = self.indices(options[draw_log(&scores, rng.random::<f64>())].0);
        self.put_back(t, l, k, p.memory);
        Ok(())
    }

    /// `(l, k)` of a choice; a new one gets the first index left empty (by
    /// rejuvenation moving events away), or the next one.
    fn indices(&self, choice: Choice) -> (usize, usize) {
        let free_k = || {
            let empty = self.positions.iter().position(|p| p.n == 0);
            empty.unwrap_or(self.positions.len())
        };
        match choice {
            Choice::Existing { l, k } => (l, k),
            Choice::NewPosition { l } => (l, free_k()),
            Choice::NewConcept => {
                let empty = self.concepts.iter().position(|c| c.n == 0);
                (empty.unwrap_or(self.concepts.len()), free_k())
            }
        }
    }

    /// Makes concept `l` and position distribution `k` exist.
    fn open(&mut self, l: usize, k: usize, dims: usize) {
        if l == self.concepts.len() {
            self.concepts.push(Concept {
                image: vec![0; dims],
                ..Concept::default()
            });
        }
        if k == self.positions.len() {
            self.positions.push(PositionStats::default());
        }
    }

    /// Every event's position is now `moved[t]` (the SLAM path was corrected at a
    /// loop's closure); the position distributions' statistics are summed again.
    pub fn move_positions(&mut self, moved: &[[f64; 2]]) {
        for (r, &p) in self.recorded.iter_mut().zip(moved) {
            r.position = p;
        }
        self.positions.fill(PositionStats::default());
        for (r, &(_, k)) in self.recorded.iter().zip(&self.assignments) {
            self.positions[k].add(r.position);
        }
    }

    /// Adds `event` to the counts under `choice`.
    pub fn record(&mut self, event: &Event, choice: Choice, memory: Option<usize>) {
        let (l, k) = self.indices(choice);
        self.record_at(event, l, k, memory);
    }

    /// Adds `event`, the next event, to concept `l` and position distribution `k`; `l`
    /// may be `concepts.len()` and `k` `positions.len()`, opening a new one.
    pub fn record_at(&mut self, event: &Event, l: usize, k: usize, memory: Option<usize>) {
        let t = self.assignments.len();
        self.assignments.push((l, k));
        self.recorded.push(Recorded {
            position: event.position,
            words: event.words.to_vec(),
            image: event.image.clone(),
        });
        self.put_back(t, l, k, memory);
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
            let image = Image::from(f.as_slice());
            let e = Event {
                position: *x,
                words: w,
                image: &image,
            };
            s.record(&e, c, None);
        }
        s
    }

    /// Events at two places with words and images, recorded under `labels`.
    fn recorded(labels: &[(usize, usize)], memory: Option<usize>) -> ConceptState {
        let mut s = ConceptState::default();
        for (t, &(l, k)) in labels.iter().enumerate() {
            let d = 0.1 * t as f64;
            let x = if k == 0 { [d, -d] } else { [4.0 + d, 3.0 - d] };
            let n = t as u32;
            let words = [n % 3, 3 + n % 2];
            let image = Image::from([n % 2, 1, (n + 1) % 3]);
            let e = Event {
                position: x,
                words: &words,
                image: &image,
            };
            s.record_at(&e, l, k, memory);
        }
        s
    }

    /// The counts a state should hold, computed from its events and assignments alone.
    fn expected(s: &ConceptState, memory: Option<usize>) -> ConceptState {
        let mut want = s.clone();
        let events = 0..s.recorded.len();
        for (l, c) in want.concepts.iter_mut().enumerate() {
            let members: Vec<usize> = events
                .clone()
                .filter(|&t| s.assignments[t].0 == l)
                .collect();
            let forgotten = members.len().saturating_sub(memory.unwrap_or(usize::MAX));
            c.n = members.len() as u32;
            c.words.clear();
            c.image.iter_mut().for_each(|v| *v = 0);
            c.positions.clear();
            for &t in &members {
                *c.positions.entry(s.assignments[t].1).or_default() += 1;
            }
            for &t in &members[forgotten..] {
                for &w in &s.recorded[t].words {
                    *c.words.entry(w).or_default() += 1;
                }
                for (v, f) in c.image.iter_mut().zip(s.recorded[t].image.iter()) {
                    *v += f;
                }
            }
            c.members = members;
        }
        want.all_words.clear();
        for c in &want.concepts {
            for (&w, &n) in &c.words {
                *want.all_words.entry(w).or_default() += n;
            }
        }
        for (k, stats) in want.positions.iter_mut().enumerate() {
            *stats = PositionStats::default();
            for t in events.clone().filter(|&t| s.assignments[t].1 == k) {
                stats.add(s.recorded[t].position);
            }
        }
        want
    }

    fn assert_counts_match(s: &ConceptState, memory: Option<usize>) {
        let want = expected(s, memory);
        assert_eq!(s.concepts, want.concepts);
        assert_eq!(s.all_words, want.all_words);
        assert_eq!(s.total(), s.assignments.len() as u32);
        for (a, b) in s.positions.iter().zip(&want.positions) {
            assert_eq!(a.n, b.n);
            for i in 0..2 {
                assert!((a.sum[i] - b.sum[i]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn sampling_follows_the_normalised_options() {
        let state = seeded();
        let p = ConceptParams::default();
        let image = Image::from([1, 1, 2]);
        let event = Event {
            position: [1.1, 1.0],
            words: &[1, 2],
            image: &image,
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
        let image = Image::from([1, 0, 0]);
        let event = Event {
            position: [0.0, 0.0],
            words: &[1],
            image: &image,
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
    fn a_concepts_name_is_its_most_informative_word_not_its_most_counted() {
        // Word 0 (`desu`) is heard at every event, 1 and 2 (the names) at one concept's.
        let mut s = ConceptState::default();
        let image = Image::from([1, 0]);
        let utterances: [&[u32]; 4] = [&[0, 0, 1], &[0, 1], &[0, 0, 2], &[0, 0, 2, 2]];
        let choices = [
            Choice::NewConcept,
            Choice::Existing { l: 0, k: 0 },
            Choice::NewConcept,
            Choice::Existing { l: 1, k: 1 },
        ];
        for (words, c) in utterances.into_iter().zip(choices) {
            let e = Event {
                position: [0.0, 0.0],
                words,
                image: &image,
            };
            s.record(&e, c, None);
        }
        let spell = |w: u32| ["desu", "toire", "robii"][w as usize].to_string();
        // Concept 0: desu 3/5 against 7/12 overall (0.6 ln(36/35)), toire 2/5 against
        // 2/12 (0.4 ln 2.4); concept 1: desu 4/7 against 7/12 (< 0), robii 3/7 against 3/12.
        assert_eq!(
            s.names(&spell),
            [Some("toire".into()), Some("robii".into())]
        );
        let most_counted = |l: usize| {
            s.concepts[l]
                .words
                .iter()
                .max_by_key(|(_, &n)| n)
                .map(|(&w, _)| w)
        };
        assert_eq!((most_counted(0), most_counted(1)), (Some(0), Some(0)));
    }

    #[test]
    fn moved_positions_give_the_state_recorded_at_them() {
        let labels = [(0, 0), (1, 1), (0, 0), (1, 1), (0, 2)];
        let mut s = recorded(&labels, None);
        let moved: Vec<[f64; 2]> = (0..labels.len())
            .map(|t| [1.5 - 0.3 * t as f64, 0.2 * t as f64])
            .collect();
        s.move_positions(&moved);
        let mut want = ConceptState::default();
        for (t, &(l, k)) in labels.iter().enumerate() {
            let r = &s.recorded[t];
            let e = Event {
                position: moved[t],
                words: &r.words,
                image: &r.image,
            };
            want.record_at(&e, l, k, None);
        }
        assert_eq!(s.positions, want.positions);
        assert_eq!(s.concepts, want.concepts);
        assert_counts_match(&s, None);
    }

    #[test]
    fn revising_words_follows_the_new_segmentation() {
        let mut s = seeded();
        let before = s.clone();
        s.revise_words(1, &[1], None);
        assert_eq!(s, before);
        for (t, w) in [vec![4], vec![4], vec![]].iter().enumerate() {
            s.revise_words(t, w, None);
        }
        assert_eq!(s.concepts[0].words.get(&4), Some(&2));
        assert!(s.concepts[1].words.is_empty());
        assert_eq!(s.all_words.values().sum::<u32>(), 2);
        assert_counts_match(&s, None);
    }

    #[test]
    fn forgetting_counts_only_each_concepts_latest_events() {
        let labels = [(0, 0), (1, 1), (0, 0), (0, 0), (1, 1), (0, 0), (1, 1)];
        for memory in [None, Some(1), Some(2), Some(3)] {
            let mut s = recorded(&labels, memory);
            assert_counts_match(&s, memory);
            s.revise_words(5, &[9, 9], memory);
            s.revise_words(0, &[8], memory);
            assert_counts_match(&s, memory);
        }
        // Concept 0 with memory 2 holds the words of events 3 and 5 only.
        let s = recorded(&labels, Some(2));
        assert_eq!(s.concepts[0].words.values().sum::<u32>(), 4);
        assert_eq!(s.concepts[0].words.get(&0), Some(&1)); // event 3: 3 % 3 = 0
        assert_eq!(s.concepts[0].words.get(&2), Some(&1)); // event 5: 5 % 3 = 2
    }

    #[test]
    fn rejuvenation_keeps_the_counts_consistent_and_draws_the_conditional() {
        let labels = [(0, 0), (1, 1), (0, 0), (0, 0), (1, 1), (0, 0)];
        let p = ConceptParams {
            memory: Some(2),
            ..ConceptParams::default()
        };
        // Many Gibbs steps over every event: the counts always follow the assignments.
        let mut s = recorded(&labels, p.memory);
        let mut rng = stream(4, Channel::Concepts, 0);
        for _ in 0..30 {
            for t in 0..labels.len() {
                s.resample_event(t, 6, &p, &mut rng).unwrap();
                assert_counts_match(&s, p.memory);
            }
        }
        // One step from a fixed state follows eq. 24 given the other events.
        let start = recorded(&labels, p.memory);
        let t = 2;
        let mut without = start.clone();
        without.take_out(t, p.memory);
        let r = without.recorded[t].clone();
        let event = Event {
            position: r.position,
            words: &r.words,
            image: &r.image,
        };
        let options = without.options(&event, 6, &p).unwrap();
        let scores: Vec<f64> = options.iter().map(|o| o.1).collect();
        let max = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = scores.iter().map(|v| (v - max).exp()).sum();
        let draws = 20_000;
        let mut counts = vec![0usize; options.len()];
        for _ in 0..draws {
            let mut s = start.clone();
            s.resample_event(t, 6, &p, &mut rng).unwrap();
            let got = s.assignments[t];
            let i = options
                .iter()
                .position(|o| without.indices(o.0) == got)
                .unwrap();
            counts[i] += 1;
        }
        for (i, v) in scores.iter().enumerate() {
            let want = (v - max).exp() / total;
            let got = counts[i] as f64 / draws as f64;
            let sd = (want * (1.0 - want) / draws as f64).sqrt();
            let choice = options[i].0;
            assert!(
                (got - want).abs() < 5.0 * sd + 1e-3,
                "{choice:?}: {got} vs {want}"
            );
        }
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
