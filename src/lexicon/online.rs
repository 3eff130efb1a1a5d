//! Online segmentation (Algorithm 1, line 20, for one particle): each new lattice is
//! decoded into words by sampling from the current model, then the last `lag`
//! utterances (the new one included) are resampled for a few sweeps — fixed-lag
//! rejuvenation, as in SpCoSLAM 2.0. Older utterances keep their words in the counts,
//! frozen, so a step costs O(lag), not O(t) ([`OnlineSegmenter::log_joint`], which
//! scores the whole segmentation, is O(t) and is only called by a search over chains).
//!
//! State and its cost: a particle holds its whole model (restaurants, lexicon, the
//! known-word prefix tree), every utterance's word ids and their end nodes (a few words
//! per step) and every lattice behind a shared pointer, so cloning one at resampling copies
//! the model — which grows with the distinct words and contexts seen, not with the number
//! of steps — and never a lattice. A shared frozen history with per-particle deltas
//! would make clones cheaper still but every probability lookup slower; the measured
//! clone cost (`cargo bench --bench segment`) is small next to one step, so the
//! particles own their models.
//!
//! A search step beside the sampler ([`OnlineOptions::pair_merges`], on in
//! [`OnlineOptions::session_search`]): after each step the most frequent adjacent word
//! pairs of the window are tried as one word in all their window tokens, and a merge is
//! kept if it raises the log joint. The blocked Gibbs sampler changes one utterance at a
//! time, so a name it has split the same way in every utterance (`daido|koro`) stays
//! split even where the model prefers it whole; this moves all of them at once. It is
//! greedy, not a Metropolis–Hastings move: with it the segmenter searches for the most
//! probable segmentation (what the chains report) rather than sampling the posterior.
//! Two more moves of the same kind: type splits (the mirror of a merge) and respellings
//! ([`OnlineSegmenter::respell`]: a name misheard differently in each utterance takes
//! the spelling their lattices share, in all of them at once).

use super::decode::{sample_lattice, Decoded};
use super::npylm::Npylm;
use super::segment::{add_utterance, add_utterance_scored, remove_utterance};
use super::spans::Scales;
use crate::config::{ParamCheck, ParamError};
use crate::rng::{stream, Channel};
use crate::speech::{syllable_ids, Lattice};
use rand::rngs::ChaCha8Rng;
use rand::Rng;
use std::collections::BTreeSet;
use std::sync::Arc;

/// Seed of the stream that seats the customers when [`OnlineSegmenter::log_joint`]
/// scores a segmentation: fixed, so that the score depends on the segmentation alone.
const JOINT_SEED: u64 = 0x6a6f696e74;

/// Spellings besides its own that a word's lattice span offers to
/// [`OnlineSegmenter::respell`]: its most probable other paths.
const RESPELLING_OFFERS: usize = 3;

/// Utterances between the saved states of a log joint's scoring: a rewrite tried in the
/// window is scored from the last state before the first utterance it changes.
const CHECKPOINT_STRIDE: usize = 4;

/// The state of [`OnlineSegmenter::log_joint`]'s scoring before one utterance: the
/// model holding the utterances before it, the seating stream, the score so far.
#[derive(Debug)]
struct JointPrefix {
    model: Npylm,
    rng: ChaCha8Rng,
    total: f64,
}

impl Clone for JointPrefix {
    /// The stream is not `Clone`: the copy is the same stream at the same position.
    fn clone(&self) -> Self {
        let mut rng = stream(JOINT_SEED, Channel::Lexicon, 0);
        rng.set_word_pos(self.rng.get_word_pos());
        Self {
            model: self.model.clone(),
            rng,
            total: self.total,
        }
    }
}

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
    /// Inverse temperature β of the sampler: segmentations are drawn from the posterior
    /// raised to β (both exponents of `scales` times β). Above 1 the sampler seeks the
    /// most probable segmentation rather than exploring the posterior.
    pub inverse_temperature: f64,
    /// Steps during which the hyperparameters (discounts, strengths, λ) stay at their
    /// initial values: resampled from one to four utterances, λ swings to 6 syllables
    /// and more, and the sampler settles in a regime of glued phrases it rarely leaves.
    pub burn_in: usize,
    /// Word pairs tried as one word after each step ([`OnlineSegmenter::merge_pairs`]):
    /// the most frequent adjacent pairs of the window that occur at least twice (those
    /// too long for `max_len` skipped); 0 for none. Each try scores the whole
    /// segmentation, O(t).
    pub pair_merges: usize,
    /// Word types tried as two words after each step ([`OnlineSegmenter::split_types`]):
    /// a window word that is another window word (seen at least twice) with a rest
    /// before or after it, split so in all its window tokens; 0 for none. Each try
    /// scores the whole segmentation, O(t).
    pub type_splits: usize,
    /// Spellings tried as every window word whose lattice span spells them, after each
    /// step ([`OnlineSegmenter::respell`]); 0 for none. Each try scores the whole
    /// segmentation, O(t).
    pub respellings: usize,
}

impl OnlineOptions {
    /// Checks every setting, naming the one refused and its value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = ParamCheck("lexicon");
        check.at_least_one("chars", self.chars as usize, "the alphabet needs a symbol")?;
        check.at_least_one("max_len", self.max_len, "must be at least 1")?;
        let order = self.char_order as f64;
        check.require(
            (2..=3).contains(&self.char_order),
            "char_order",
            order,
            "must be 2 or 3",
        )?;
        check.at_least_one("lag", self.lag, "must be at least 1")?;
        check.at_least_one("sweeps", self.sweeps, "must be at least 1")?;
        check.positive("scales.lm", self.scales.lm)?;
        check.positive("scales.acoustic", self.scales.acoustic)?;
        check.positive("inverse_temperature", self.inverse_temperature)
    }

    /// Defaults for syllable lattices: words of at most 10 syllables, trigram spelling
    /// model, LAG = 10, 2 sweeps, acoustic scale 1 (our lattices' probabilities are
    /// calibrated: they are the channel's own), β = 1, no burn-in.
    pub fn syllables() -> Self {
        Self {
            chars: crate::speech::COUNT as u32,
            max_len: 10,
            char_order: 3,
            lag: 10,
            sweeps: 2,
            scales: Scales::default(),
            inverse_temperature: 1.0,
            burn_in: 0,
            pair_merges: 0,
            type_splits: 0,
            respellings: 0,
        }
    }

    /// What `spcoslam segment --session` searches with (each of
    /// [`super::SEARCH_CHAINS`] chains): the syllable defaults with every utterance of a
    /// 50-step session in the window (LAG = 50), 4 sweeps per step, β = 2, a burn-in of
    /// 5 steps and the 20 most frequent word pairs tried as words after each step (type
    /// splits and respellings are off: the splits cut carriers into morphemes on the
    /// default session, and the respellings found fewer names over 10 trials of (A);
    /// see docs/experiments.md). On
    /// the default session one chain in five then ends with whole names and phrases;
    /// with β = 1, LAG = 10 or no burn-in, fewer do. With 2 sweeps one learner seed in
    /// six kept carriers split into morphemes (`koko|wa`: 28 % more words than the
    /// phrase segmentation); with 4, none of eight.
    pub fn session_search() -> Self {
        Self {
            lag: 50,
            sweeps: 4,
            inverse_temperature: 2.0,
            burn_in: 5,
            pair_merges: 20,
            ..Self::syllables()
        }
    }

    /// The exponents the sampler draws with: `scales` times β.
    fn sampling_scales(&self) -> Scales {
        Scales {
            lm: self.scales.lm * self.inverse_temperature,
            acoustic: self.scales.acoustic * self.inverse_temperature,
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
    /// The lattice node each word of every utterance ends at.
    ends: Vec<Vec<usize>>,
    /// Every utterance's lattice (shared): the last `lag` are the window; all of them
    /// score the segmentation ([`OnlineSegmenter::log_joint`]).
    lattices: Vec<Arc<Lattice>>,
    /// The log joint of the segmentation as the last search step left it
    /// ([`OnlineSegmenter::merge_pairs`], [`OnlineSegmenter::split_types`]), which scored
    /// it; `None` once the segmentation has changed since.
    searched_joint: Option<f64>,
}

impl OnlineSegmenter {
    /// An empty segmenter.
    pub fn new(options: OnlineOptions) -> Self {
        Self {
            model: Npylm::new(options.chars, options.max_len, options.char_order),
            options,
            segmentations: Vec::new(),
            ends: Vec::new(),
            lattices: Vec::new(),
            searched_joint: None,
        }
    }

    /// The model (LM_t of this particle).
    pub fn model(&self) -> &Npylm {
        &self.model
    }

    /// The first utterance of the window: only it and later ones may change their words.
    pub fn window_start(&self) -> usize {
        self.lattices.len().saturating_sub(self.options.lag.max(1))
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
        let decoded = sample_lattice(&self.model, &lattice, self.options.sampling_scales(), rng);
        self.lattices.push(lattice);
        self.segmentations.push(Vec::new());
        self.ends.push(Vec::new());
        self.store(self.lattices.len() - 1, decoded, rng);
        // The utterance that leaves the window keeps its words in the counts, frozen.
        self.rejuvenate(self.options.sweeps, rng);
        if self.options.pair_merges > 0 {
            self.merge_pairs(self.options.pair_merges, rng);
        }
        if self.options.type_splits > 0 {
            self.split_types(self.options.type_splits, rng);
        }
        if self.options.respellings > 0 {
            self.respell(self.options.respellings, rng);
        }
    }

    /// Takes the `tries` most frequent adjacent word pairs `a b` of the window (those
    /// seen at least twice; the more frequent, then the lower ids, first) and tries each
    /// that fits in [`OnlineOptions::max_len`] as one word `ab` in every window
    /// utterance holding it, keeping each merge that raises the log joint; returns how
    /// many were kept.
    pub fn merge_pairs<R: Rng + ?Sized>(&mut self, tries: usize, rng: &mut R) -> usize {
        let start = self.window_start();
        let mut pairs: std::collections::BTreeMap<(u32, u32), usize> = Default::default();
        for ids in &self.segmentations[start..] {
            for p in ids.windows(2) {
                *pairs.entry((p[0], p[1])).or_default() += 1;
            }
        }
        let mut pairs: Vec<((u32, u32), usize)> = pairs.into_iter().filter(|p| p.1 >= 2).collect();
        pairs.sort_by(|x, y| y.1.cmp(&x.1).then(x.0.cmp(&y.0)));
        let rewrites: Vec<Rewrite> = pairs
            .into_iter()
            .map(|((a, b), _)| {
                let (a, b) = (self.model.spelling(a), self.model.spelling(b));
                Rewrite::Merge(a.to_vec(), b.to_vec())
            })
            .take(tries)
            .filter(|r| r.fits(self.options.max_len))
            .collect();
        self.keep_improvements(rewrites, rng)
    }

    /// Takes the window's word types `w` that are another window word `v` (seen at
    /// least twice) with a non-empty rest after or before it (`kyuukeijodesu` = rest
    /// `kyuukeijo` + `desu`; the types with more window tokens, then the longer `v`,
    /// first) and tries the `tries` first as two words in every window token of `w`,
    /// keeping each split that raises the log joint; returns how many were kept. The
    /// mirror of [`OnlineSegmenter::merge_pairs`]: a name glued to a carrier in every
    /// utterance is a local optimum of the blocked sampler too.
    pub fn split_types<R: Rng + ?Sized>(&mut self, tries: usize, rng: &mut R) -> usize {
        let tokens = self.window_tokens();
        let mut candidates: Vec<(usize, usize, Rewrite)> = Vec::new();
        for (&w, &n) in &tokens {
            let whole = self.model.spelling(w);
            for (&v, &m) in &tokens {
                let part = self.model.spelling(v);
                if m < 2 || part.len() >= whole.len() {
                    continue;
                }
                let rest = whole.len() - part.len();
                if whole.ends_with(part) {
                    let (left, right) = whole.split_at(rest);
                    candidates.push((n, part.len(), Rewrite::split(left, right)));
                }
                if whole.starts_with(part) {
                    let (left, right) = whole.split_at(part.len());
                    candidates.push((n, part.len(), Rewrite::split(left, right)));
                }
            }
        }
        // Stable: equal ranks keep the order of the type ids.
        candidates.sort_by(|x, y| y.0.cmp(&x.0).then(y.1.cmp(&x.1)));
        let rewrites = candidates.into_iter().map(|c| c.2).take(tries).collect();
        self.keep_improvements(rewrites, rng)
    }

    /// Takes the spellings that the lattice spans of at least two window words offer, one
    /// in the newest utterance (a word offers its own spelling and the 3 most probable
    /// other spellings of the paths between its nodes; the more words, then the lower
    /// spelling, first; what the older utterances share was tried when they were new)
    /// and tries the `tries` first in every window word heard once (in the window) whose
    /// span spells them, keeping each respelling that raises the log joint; returns how
    /// many were kept. A name misheard differently in each utterance (`chimushitsu`,
    /// `jimushitsuu`) is a new word in each, so no single utterance gains by spelling it
    /// as the others could: the blocked sampler keeps each misspelling, while the
    /// spelling their lattices share (`jimushitsu`, on a path just below the heard one)
    /// makes them one word at once.
    pub fn respell<R: Rng + ?Sized>(&mut self, tries: usize, rng: &mut R) -> usize {
        let start = self.window_start();
        let tokens = self.window_tokens();
        // Per spelling: the words offering it, whether the newest utterance does, and
        // the words heard once that offer it.
        let mut offered: std::collections::BTreeMap<Vec<u32>, Offer> = Default::default();
        let newest = self.lattices.len().saturating_sub(1);
        for u in start..self.lattices.len() {
            let lattice = &self.lattices[u];
            let mut from = 0;
            for (&w, &to) in self.segmentations[u].iter().zip(&self.ends[u]) {
                let own = self.model.spelling(w);
                let others = lattice
                    .n_best_between(from, to, RESPELLING_OFFERS + 1)
                    .into_iter()
                    .map(|(s, _)| syllable_ids(&s))
                    .filter(|s| s != own && s.len() <= self.options.max_len)
                    .take(RESPELLING_OFFERS);
                for s in std::iter::once(own.to_vec()).chain(others) {
                    let offer = offered.entry(s.clone()).or_default();
                    offer.words += 1;
                    offer.newest |= u == newest;
                    if s != own && tokens[&w] == 1 {
                        offer.once.insert(own.to_vec());
                    }
                }
                from = to;
            }
        }
        let mut candidates: Vec<(Vec<u32>, Offer)> = offered
            .into_iter()
            .filter(|(_, o)| o.words >= 2 && o.newest && !o.once.is_empty())
            .collect();
        // Stable: equal counts keep the order of the spellings.
        candidates.sort_by_key(|c| std::cmp::Reverse(c.1.words));
        let rewrites = candidates
            .into_iter()
            .map(|(to, o)| Rewrite::Respell { to, from: o.once })
            .take(tries)
            .collect();
        self.keep_improvements(rewrites, rng)
    }

    /// Per word type, its tokens in the window.
    fn window_tokens(&self) -> std::collections::BTreeMap<u32, usize> {
        let mut tokens = std::collections::BTreeMap::new();
        for &w in self.segmentations[self.window_start()..].iter().flatten() {
            *tokens.entry(w).or_default() += 1;
        }
        tokens
    }

    /// Applies each of `rewrites` in turn to every window utterance it changes, keeping
    /// it where that raises the log joint; returns how many were kept.
    fn keep_improvements<R: Rng + ?Sized>(&mut self, rewrites: Vec<Rewrite>, rng: &mut R) -> usize {
        let start = self.window_start();
        let mut words: Vec<Vec<Vec<u32>>> =
            (0..self.lattices.len()).map(|u| self.words(u)).collect();
        // States of the current segmentation's scoring, every CHECKPOINT_STRIDE utterances.
        let mut saved = Vec::new();
        let mut best = self.joint_from(self.empty_prefix(), 0, &words, &self.ends, &mut saved);
        let mut kept = 0;
        for rewrite in rewrites {
            let mut proposed = (words.clone(), self.ends.clone());
            let changed: Vec<usize> = (start..words.len())
                .filter(|&u| {
                    rewrite.apply(&self.lattices[u], &mut proposed.0[u], &mut proposed.1[u])
                })
                .collect();
            // What an earlier rewrite took apart is gone: nothing to score.
            let Some(&first) = changed.first() else {
                continue;
            };
            // The utterances before the first one changed score as they did.
            let keep = saved.partition_point(|(u, _)| *u <= first);
            let (from, prefix) = saved[keep - 1].clone();
            let mut resaved = Vec::new();
            let score = self.joint_from(prefix, from, &proposed.0, &proposed.1, &mut resaved);
            if score <= best {
                continue;
            }
            saved.truncate(keep);
            saved.extend(resaved.into_iter().filter(|(u, _)| *u > from));
            for &u in &changed {
                remove_utterance(&mut self.model, &self.segmentations[u], rng);
                let ids: Vec<u32> = proposed.0[u].iter().map(|w| self.model.intern(w)).collect();
                add_utterance(&mut self.model, &ids, rng);
                self.segmentations[u] = ids;
            }
            (words, self.ends) = proposed;
            best = score;
            kept += 1;
        }
        self.searched_joint = Some(best);
        kept
    }

    /// Adds utterance `slot`'s decoded words to the model and records them.
    fn store<R: Rng + ?Sized>(&mut self, slot: usize, decoded: Decoded, rng: &mut R) {
        self.searched_joint = None;
        let ids: Vec<u32> = decoded.words.iter().map(|w| self.model.intern(w)).collect();
        add_utterance(&mut self.model, &ids, rng);
        self.segmentations[slot] = ids;
        self.ends[slot] = decoded.ends;
    }

    /// `sweeps` blocked Gibbs sweeps over the window, then the hyperparameters (once the
    /// burn-in is over).
    pub fn rejuvenate<R: Rng + ?Sized>(&mut self, sweeps: usize, rng: &mut R) {
        let scales = self.options.sampling_scales();
        for _ in 0..sweeps {
            for slot in self.window_start()..self.lattices.len() {
                remove_utterance(&mut self.model, &self.segmentations[slot], rng);
                let decoded = sample_lattice(&self.model, &self.lattices[slot], scales, rng);
                self.store(slot, decoded, rng);
            }
        }
        if self.lattices.len() > self.options.burn_in {
            self.model.resample_hyperparameters(rng);
        }
    }

    /// `ln p(y₁…y_t, S₁…S_t)`, the log joint probability of the utterances and their
    /// segmentations: each word's acoustic probability (summed over the lattice paths
    /// that spell it between its nodes, with the acoustic exponent) plus the language
    /// model's probability of the word sequences (with the LM exponent), by the chain
    /// rule: the utterances' words are added in order to an empty model with the
    /// initial hyperparameters, each scored by its predictive probability before it is
    /// added. The seating is drawn from a fixed stream, so the score is a function of
    /// the segmentation alone and comparable between segmenters of the same lattices.
    pub fn log_joint(&self) -> f64 {
        if let Some(joint) = self.searched_joint {
            return joint;
        }
        let words: Vec<Vec<Vec<u32>>> = (0..self.lattices.len()).map(|u| self.words(u)).collect();
        self.joint_of(&words, &self.ends)
    }

    /// The log joint of the segmentation `words` (spellings) with word ends `ends`.
    fn joint_of(&self, words: &[Vec<Vec<u32>>], ends: &[Vec<usize>]) -> f64 {
        self.joint_from(self.empty_prefix(), 0, words, ends, &mut Vec::new())
    }

    /// The scoring's state before the first utterance: an empty model with the initial
    /// hyperparameters, the fixed seating stream.
    fn empty_prefix(&self) -> JointPrefix {
        let o = &self.options;
        JointPrefix {
            model: Npylm::new(o.chars, o.max_len, o.char_order),
            rng: stream(JOINT_SEED, Channel::Lexicon, 0),
            total: 0.0,
        }
    }

    /// The log joint of `words` with `ends`, scored on from `prefix`, the state before
    /// utterance `start`; the states before every later utterance that is a multiple of
    /// [`CHECKPOINT_STRIDE`] (and before `start`) are pushed to `saved`.
    fn joint_from(
        &self,
        prefix: JointPrefix,
        start: usize,
        words: &[Vec<Vec<u32>>],
        ends: &[Vec<usize>],
        saved: &mut Vec<(usize, JointPrefix)>,
    ) -> f64 {
        let o = &self.options;
        let JointPrefix {
            mut model,
            mut rng,
            mut total,
        } = prefix;
        for (u, lattice) in self.lattices.iter().enumerate().skip(start) {
            if u == start || u % CHECKPOINT_STRIDE == 0 {
                let state = JointPrefix { model, rng, total };
                saved.push((u, state.clone()));
                JointPrefix { model, rng, total } = state;
            }
            let mut from = 0;
            let mut ids = Vec::with_capacity(words[u].len());
            for (w, &to) in words[u].iter().zip(&ends[u]) {
                total += o.scales.acoustic * lattice.spelling_log_prob(from, to, w);
                from = to;
                ids.push(model.intern(w));
            }
            total += o.scales.lm * add_utterance_scored(&mut model, &ids, &mut rng);
            model.refresh_stale_length_mass();
        }
        total
    }
}

/// A change of spellings tried in every window utterance at once.
#[derive(Debug, Clone, PartialEq)]
enum Rewrite {
    /// Every adjacent pair `a b` becomes the one word `ab`.
    Merge(Vec<u32>, Vec<u32>),
    /// Every word `ab` becomes the two words `a b`.
    Split(Vec<u32>, Vec<u32>),
    /// Every word spelled as one of `from` whose lattice span spells `to` becomes `to`.
    Respell {
        /// The new spelling.
        to: Vec<u32>,
        /// The spellings it replaces.
        from: BTreeSet<Vec<u32>>,
    },
}

/// The words of a window offering one spelling to [`OnlineSegmenter::respell`].
#[derive(Debug, Default)]
struct Offer {
    /// Words offering it (its own spelling or a path of its span).
    words: usize,
    /// Whether a word of the newest utterance is one.
    newest: bool,
    /// The spellings, heard once in the window, of the words whose span offers it.
    once: BTreeSet<Vec<u32>>,
}

impl Rewrite {
    fn split(left: &[u32], right: &[u32]) -> Self {
        Rewrite::Split(left.to_vec(), right.to_vec())
    }

    /// Whether the words it makes are at most `max_len` symbols long.
    fn fits(&self, max_len: usize) -> bool {
        match self {
            Rewrite::Merge(a, b) => a.len() + b.len() <= max_len,
            Rewrite::Split(..) | Rewrite::Respell { .. } => true,
        }
    }

    /// Rewrites one utterance's words and their ends in `lattice`; whether any changed.
    fn apply(&self, lattice: &Lattice, words: &mut Vec<Vec<u32>>, ends: &mut Vec<usize>) -> bool {
        match self {
            Rewrite::Merge(a, b) => merge_in(words, ends, a, b),
            Rewrite::Split(a, b) => split_in(lattice, words, ends, a, b),
            Rewrite::Respell { to, from } => respell_in(lattice, words, ends, from, to),
        }
    }
}

/// Replaces every word `ab` of one utterance by the two words `a b`, ending `a` at the
/// lattice node between the word's nodes where the paths spelling `a` then `b` are most
/// probable (a token no path spells so is left whole); whether any was.
fn split_in(
    lattice: &Lattice,
    words: &mut Vec<Vec<u32>>,
    ends: &mut Vec<usize>,
    a: &[u32],
    b: &[u32],
) -> bool {
    let mut split = false;
    let mut i = 0;
    while i < words.len() {
        let (from, to) = (if i == 0 { 0 } else { ends[i - 1] }, ends[i]);
        let whole =
            words[i].len() == a.len() + b.len() && words[i].starts_with(a) && words[i].ends_with(b);
        let middle = whole
            .then(|| {
                lattice
                    .spelling_ends(from, to, a)
                    .into_iter()
                    .map(|(m, s)| (m, s + lattice.spelling_log_prob(m, to, b)))
                    .filter(|&(_, s)| s > f64::NEG_INFINITY)
                    .max_by(|x, y| x.1.total_cmp(&y.1))
            })
            .flatten();
        if let Some((m, _)) = middle {
            words[i] = a.to_vec();
            words.insert(i + 1, b.to_vec());
            ends.insert(i, m);
            split = true;
            i += 1;
        }
        i += 1;
    }
    split
}

/// Replaces every word of one utterance that is spelled as one of `old` and whose
/// lattice span (between its nodes) spells `new` by `new`; whether any was.
fn respell_in(
    lattice: &Lattice,
    words: &mut [Vec<u32>],
    ends: &[usize],
    old: &BTreeSet<Vec<u32>>,
    new: &[u32],
) -> bool {
    let mut respelled = false;
    let mut from = 0;
    for (w, &to) in words.iter_mut().zip(ends) {
        if old.contains(w) && lattice.spelling_log_prob(from, to, new) > f64::NEG_INFINITY {
            *w = new.to_vec();
            respelled = true;
        }
        from = to;
    }
    respelled
}

/// Replaces every adjacent `a b` of one utterance's words (and their ends) by the one
/// word `ab`, left to right; whether any was.
fn merge_in(words: &mut Vec<Vec<u32>>, ends: &mut Vec<usize>, a: &[u32], b: &[u32]) -> bool {
    let mut merged = false;
    let mut i = 0;
    while i + 1 < words.len() {
        if words[i] == a && words[i + 1] == b {
            words[i].extend_from_slice(b);
            words.remove(i + 1);
            ends.remove(i);
            merged = true;
        }
        i += 1;
    }
    merged
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::lexicon::EOS_BASE;
    use crate::speech::{Arc as Edge, Syllable};

    /// Lattices of the syllable patterns `k % 3, 1, 2, (k + 1) % 3, 0, 1`, one path each.
    pub(in crate::lexicon) fn patterned(count: u8) -> Vec<Arc<Lattice>> {
        (0..count)
            .map(|k| {
                let s: Vec<Syllable> = [k % 3, 1, 2, (k + 1) % 3, 0, 1]
                    .iter()
                    .map(|&c| Syllable(c))
                    .collect();
                Arc::new(Lattice::from_sequence(&s).unwrap())
            })
            .collect()
    }

    /// Options for a three-symbol alphabet, words of at most 4 symbols, LAG 5.
    pub(in crate::lexicon) fn tiny() -> OnlineOptions {
        OnlineOptions {
            chars: 3,
            max_len: 4,
            lag: 5,
            ..OnlineOptions::syllables()
        }
    }

    #[test]
    fn the_log_joint_of_one_word_is_its_acoustic_base_and_end_probabilities() {
        // One syllable heard as 0 (probability 0.7) or 2 (0.3): one word either way.
        let edge = |s: u8, p: f64| Edge {
            from: 0,
            to: 1,
            syllable: Syllable(s),
            log_prob: p.ln(),
        };
        let lattice = Lattice::new(2, vec![edge(0, 0.7), edge(2, 0.3)]).unwrap();
        for seed in 0..6 {
            let mut s = OnlineSegmenter::new(tiny());
            s.observe(
                Arc::new(lattice.clone()),
                &mut stream(seed, Channel::Lexicon, 0),
            );
            let word = s.words(0).concat();
            let acoustic = if word == [0] { 0.7f64 } else { 0.3 };
            // An empty model: the word costs its base probability; then the end of the
            // utterance backs off to the unigram level, whose one customer sits at one
            // table: (θ + d)/(1 + θ) · EOS_BASE with d = 0.5, θ = 1.
            let fresh = Npylm::new(3, 4, 3);
            let expected = acoustic.ln() + fresh.base(&word).ln() + (0.75 * EOS_BASE).ln();
            assert!(
                (s.log_joint() - expected).abs() < 1e-12,
                "seed {seed}: {word:?}"
            );
        }
    }

    #[test]
    fn the_log_joint_adds_the_acoustic_scores_of_the_chosen_path() {
        // A sausage: at each of six positions the pattern's syllable (0.6) or another (0.4).
        let sequence = patterned(1)[0].best_path();
        let mut arcs = Vec::new();
        for (k, s) in sequence.iter().enumerate() {
            let other = Syllable((s.0 + 1) % 3);
            for (syllable, p) in [(*s, 0.6f64), (other, 0.4)] {
                arcs.push(Edge {
                    from: k,
                    to: k + 1,
                    syllable,
                    log_prob: p.ln(),
                });
            }
        }
        let lattice = Arc::new(Lattice::new(sequence.len() + 1, arcs).unwrap());
        let options = OnlineOptions {
            scales: Scales {
                lm: 0.0,
                acoustic: 1.0,
            },
            ..tiny()
        };
        for seed in 0..4 {
            let mut s = OnlineSegmenter::new(options);
            for t in 0..3 {
                s.observe(lattice.clone(), &mut stream(seed, Channel::Lexicon, t));
            }
            let expected: f64 = (0..3)
                .map(|u| {
                    let heard = s.words(u).concat();
                    heard
                        .iter()
                        .zip(&sequence)
                        .map(|(&h, t)| {
                            if h == u32::from(t.0) {
                                0.6f64.ln()
                            } else {
                                0.4f64.ln()
                            }
                        })
                        .sum::<f64>()
                })
                .sum();
            assert!((s.log_joint() - expected).abs() < 1e-9, "seed {seed}");
        }
    }

    #[test]
    fn a_pair_merges_into_one_word_with_the_later_end() {
        let w = |v: &[u32]| v.to_vec();
        let mut words = vec![w(&[1]), w(&[2]), w(&[3]), w(&[1]), w(&[2])];
        let mut ends = vec![1, 2, 3, 4, 5];
        assert!(merge_in(&mut words, &mut ends, &[1], &[2]));
        assert_eq!(words, [w(&[1, 2]), w(&[3]), w(&[1, 2])]);
        assert_eq!(ends, [2, 3, 5]);
        // Left to right, each word in one merge at most.
        let (mut words, mut ends) = (vec![w(&[0]), w(&[0]), w(&[0])], vec![1, 2, 3]);
        assert!(merge_in(&mut words, &mut ends, &[0], &[0]));
        assert_eq!((words, ends), (vec![w(&[0, 0]), w(&[0])], vec![2, 3]));
        let (mut words, mut ends) = (vec![w(&[2]), w(&[1])], vec![1, 2]);
        assert!(!merge_in(&mut words, &mut ends, &[1], &[2]));
    }

    /// Runs one search `step` (merges or splits) on `s` and checks what any must keep:
    /// the log joint never falls, and rises exactly when a rewrite is kept; the score the
    /// search kept (proposals scored on from saved states) is the joint scored from
    /// scratch, bit for bit; the same syllables with ends increasing to the last node;
    /// the model knowing exactly the segmentations' words. Returns whether one was kept.
    /// A segmenter with `options` that has observed `lattices`, drawing from the lexicon
    /// stream of `seed`, and that stream.
    fn observed(
        options: OnlineOptions,
        lattices: &[Arc<Lattice>],
        seed: u64,
    ) -> (OnlineSegmenter, ChaCha8Rng) {
        let mut s = OnlineSegmenter::new(options);
        let mut rng = stream(seed, Channel::Lexicon, 0);
        for l in lattices {
            s.observe(l.clone(), &mut rng);
        }
        (s, rng)
    }

    /// Runs a search step and checks that it only raised the log joint (kept anything
    /// iff it did), that every word is spelled by its lattice span, that the utterances
    /// are spelled as before unless the step `respells`, and that the model knows
    /// exactly the words in use; whether it kept any rewrite.
    fn search_step_keeps_the_segmenter_consistent(
        s: &mut OnlineSegmenter,
        lattices: &[Arc<Lattice>],
        respells: bool,
        step: impl FnOnce(&mut OnlineSegmenter) -> usize,
    ) -> bool {
        let n = lattices.len();
        let before = s.log_joint();
        let spelled: Vec<Vec<u32>> = (0..n).map(|u| s.words(u).concat()).collect();
        let kept = step(s);
        let after = s.log_joint();
        let words: Vec<Vec<Vec<u32>>> = (0..n).map(|u| s.words(u)).collect();
        assert_eq!(after.to_bits(), s.joint_of(&words, &s.ends).to_bits());
        assert!(after >= before, "{before} -> {after}");
        assert_eq!(kept > 0, after > before);
        for u in 0..n {
            if !respells {
                assert_eq!(s.words(u).concat(), spelled[u]);
            }
            assert!(s.ends[u].windows(2).all(|e| e[0] < e[1]));
            assert_eq!(s.ends[u].last(), Some(&lattices[u].final_node()));
            let starts = std::iter::once(0).chain(s.ends[u].iter().copied());
            for ((w, &to), from) in s.words(u).iter().zip(&s.ends[u]).zip(starts) {
                assert!(lattices[u].spelling_log_prob(from, to, w) > f64::NEG_INFINITY);
            }
        }
        let mut used: Vec<u32> = s.segmentations.concat();
        used.sort_unstable();
        used.dedup();
        let known: Vec<u32> = s.model.known_words().map(|(id, _)| id).collect();
        assert_eq!(known, used);
        kept > 0
    }

    #[test]
    fn pair_merges_only_raise_the_log_joint_and_keep_the_model_consistent() {
        let lattices = patterned(12);
        let mut merged_somewhere = false;
        for seed in 0..6 {
            let options = OnlineOptions { lag: 12, ..tiny() };
            let (mut s, mut rng) = observed(options, &lattices, seed);
            if seed % 2 == 1 {
                // Every syllable a word: the recurring pairs are then worth merging.
                for u in 0..12 {
                    remove_utterance(&mut s.model, &s.segmentations[u], &mut rng);
                    let ids: Vec<u32> = s
                        .words(u)
                        .concat()
                        .iter()
                        .map(|&c| s.model.intern(&[c]))
                        .collect();
                    add_utterance(&mut s.model, &ids, &mut rng);
                    s.ends[u] = (1..=ids.len()).collect();
                    s.segmentations[u] = ids;
                }
            }
            merged_somewhere |=
                search_step_keeps_the_segmenter_consistent(&mut s, &lattices, false, |s| {
                    s.merge_pairs(20, &mut rng)
                });
        }
        assert!(
            merged_somewhere,
            "no merge raised the log joint on any seed"
        );
    }

    #[test]
    fn a_word_splits_where_the_lattice_spells_both_parts_most_probably() {
        // Two paths: 0 1 2 (0.6) and 0 2 2 via another middle node (0.4).
        let edge = |from: usize, to: usize, s: u8, p: f64| Edge {
            from,
            to,
            syllable: Syllable(s),
            log_prob: p.ln(),
        };
        let arcs = vec![
            edge(0, 1, 0, 1.0),
            edge(1, 2, 1, 0.6),
            edge(1, 3, 2, 0.4),
            edge(2, 4, 2, 1.0),
            edge(3, 4, 2, 1.0),
        ];
        let lattice = Lattice::new(5, arcs).unwrap();
        let (mut words, mut ends) = (vec![vec![0, 1, 2]], vec![4]);
        assert!(split_in(&lattice, &mut words, &mut ends, &[0, 1], &[2]));
        assert_eq!((words, ends), (vec![vec![0, 1], vec![2]], vec![2, 4]));
        // Each token is split; another word is left alone.
        let (mut words, mut ends) = (vec![vec![0, 2], vec![2]], vec![3, 4]);
        assert!(!split_in(&lattice, &mut words, &mut ends, &[0, 1], &[2]));
        assert!(split_in(&lattice, &mut words, &mut ends, &[0], &[2]));
        assert_eq!(
            (words, ends),
            (vec![vec![0], vec![2], vec![2]], vec![1, 3, 4])
        );
    }

    #[test]
    fn type_splits_only_raise_the_log_joint_and_keep_the_model_consistent() {
        let lattices = patterned(12);
        let mut split_somewhere = false;
        for seed in 0..6 {
            let options = OnlineOptions {
                lag: 12,
                max_len: 6,
                ..tiny()
            };
            let (mut s, mut rng) = observed(options, &lattices, seed);
            // Half the utterances glued whole, half cut before their common end `0 1`:
            // the glued ones are then that word with a rest.
            for u in 0..12 {
                let spelled = s.words(u).concat();
                let (words, ends) = if u % 2 == 0 {
                    (vec![spelled.clone()], vec![6])
                } else {
                    (
                        vec![spelled[..4].to_vec(), spelled[4..].to_vec()],
                        vec![4, 6],
                    )
                };
                remove_utterance(&mut s.model, &s.segmentations[u], &mut rng);
                let ids: Vec<u32> = words.iter().map(|w| s.model.intern(w)).collect();
                add_utterance(&mut s.model, &ids, &mut rng);
                s.ends[u] = ends;
                s.segmentations[u] = ids;
            }
            split_somewhere |=
                search_step_keeps_the_segmenter_consistent(&mut s, &lattices, false, |s| {
                    s.split_types(20, &mut rng)
                });
        }
        assert!(split_somewhere, "no split raised the log joint on any seed");
    }

    #[test]
    fn a_spelling_every_lattice_offers_replaces_the_misheard_ones() {
        // "0 x 1", the middle heard as a different x = 3 … 7 in each utterance, with a
        // path through 2 far below it in every lattice (which the sampler, sharpened,
        // rarely tries).
        let edge = |from: usize, to: usize, s: u8, p: f64| Edge {
            from,
            to,
            syllable: Syllable(s),
            log_prob: f64::ln(p),
        };
        let lattices: Vec<Arc<Lattice>> = (0..5u8)
            .map(|u| {
                let arcs = vec![
                    edge(0, 1, 0, 1.0),
                    edge(1, 2, 3 + u, 0.95),
                    edge(1, 2, 2, 0.05),
                    edge(2, 3, 1, 1.0),
                ];
                Arc::new(Lattice::new(4, arcs).unwrap())
            })
            .collect();
        let shared = |s: &OnlineSegmenter| (0..5).all(|u| s.words(u).concat() == [0, 2, 1]);
        let mut unified = 0;
        for seed in 0..6 {
            let options = OnlineOptions {
                chars: 8,
                inverse_temperature: 2.0,
                ..tiny()
            };
            let (mut s, mut rng) = observed(options, &lattices, seed);
            let before = shared(&s);
            search_step_keeps_the_segmenter_consistent(&mut s, &lattices, true, |s| {
                s.respell(10, &mut rng)
            });
            unified += usize::from(!before && shared(&s));
        }
        // (A word heard whole where the others are `0 | 2 1` stays: its span offers
        // `021`, a new word, not the others' two.)
        assert!(
            unified >= 2,
            "the shared spelling won on {unified} of 6 seeds"
        );
    }

    #[test]
    fn a_word_is_respelled_where_its_span_spells_the_new_spelling() {
        // 0 -1-> 1 -2-> 2 with a second path 0 -3-> 1.
        let edge = |from: usize, to: usize, s: u8| Edge {
            from,
            to,
            syllable: Syllable(s),
            log_prob: f64::ln(0.5),
        };
        let lattice = Lattice::new(3, vec![edge(0, 1, 1), edge(0, 1, 3), edge(1, 2, 2)]).unwrap();
        let old = |spellings: &[&[u32]]| -> BTreeSet<Vec<u32>> {
            spellings.iter().map(|s| s.to_vec()).collect()
        };
        let mut words = vec![vec![1], vec![2]];
        // Only the spellings it replaces.
        assert!(!respell_in(
            &lattice,
            &mut words,
            &[1, 2],
            &old(&[&[2]]),
            &[3]
        ));
        assert!(respell_in(
            &lattice,
            &mut words,
            &[1, 2],
            &old(&[&[1], &[2]]),
            &[3]
        ));
        assert_eq!(words, [vec![3], vec![2]]);
        // Not over a span that does not spell it.
        assert!(!respell_in(
            &lattice,
            &mut words,
            &[1, 2],
            &old(&[&[2]]),
            &[3, 2]
        ));
        let mut whole = vec![vec![1, 2]];
        assert!(respell_in(
            &lattice,
            &mut whole,
            &[2],
            &old(&[&[1, 2]]),
            &[3, 2]
        ));
        assert_eq!(whole, [vec![3, 2]]);
    }

    #[test]
    fn hyperparameters_stay_put_during_the_burn_in() {
        let options = OnlineOptions {
            burn_in: 3,
            ..tiny()
        };
        let mut s = OnlineSegmenter::new(options);
        for (t, u) in patterned(4).into_iter().enumerate() {
            s.observe(u, &mut stream(3, Channel::Lexicon, t as u64));
            let wm = &s.model().word_model;
            let initial = (wm.discount(0), wm.strength(0), s.model().lambda()) == (0.5, 1.0, 3.0);
            assert_eq!(initial, t < 3, "step {}", t + 1);
        }
    }

    #[test]
    fn the_inverse_temperature_multiplies_both_exponents() {
        let run = |options: OnlineOptions| {
            let mut s = OnlineSegmenter::new(options);
            for (t, u) in patterned(12).into_iter().enumerate() {
                s.observe(u, &mut stream(4, Channel::Lexicon, t as u64));
            }
            s.segmentations().to_vec()
        };
        let sharpened = OnlineOptions {
            inverse_temperature: 2.0,
            ..tiny()
        };
        let scaled = OnlineOptions {
            scales: Scales {
                lm: 2.0,
                acoustic: 2.0,
            },
            ..tiny()
        };
        assert_eq!(run(sharpened), run(scaled));
        assert_ne!(run(sharpened), run(tiny()));
    }

    #[test]
    fn same_seed_same_segmentations_and_only_the_window_changes() {
        let utterances = patterned(30);
        let options = tiny();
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
