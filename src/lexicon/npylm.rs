//! The nested Pitman-Yor language model (Mochihashi, Yamada & Ueda 2009): a word bigram
//! HPYLM whose base measure is a character trigram HPYLM over the word's spelling
//! (between begin- and end-of-word markers), corrected to a Poisson word-length
//! distribution: `G0(w) = P_char(w) · Po(|w| − 1; λ) / P_char(|w|)`, where `P_char(k)`,
//! the probability that the character model spells a word of k characters, is computed
//! exactly by dynamic programming over its contexts. The end-of-utterance word has base
//! probability [`EOS_BASE`]; other words share the rest.

use super::hpylm::Hpylm;
use super::restaurant::Restaurant;
use super::saved::{SavedModelError, SavedNpylm};
use crate::det::DetHashMap;
use rand::Rng;
use rand_distr::{Distribution, Gamma};

/// Word id of the utterance start (a context only).
pub const BOS: u32 = 0;
/// Word id of the utterance end.
pub const EOS: u32 = 1;
/// Word id for a spelling not in the lexicon (no restaurant ever holds it).
pub const UNKNOWN: u32 = u32::MAX;
/// Base-measure mass of the end-of-utterance word.
pub const EOS_BASE: f64 = 0.5;

/// [`Npylm::refresh_stale_length_mass`] recomputes `P_char(k)` once the spellings drawn
/// from the base (which train the character model) have changed by this fraction of
/// their number since the last computation.
const STALE_FRACTION: f64 = 0.01;

/// Most character symbols a saved model may have (the syllable models have 115; the
/// length distribution's refresh costs their square).
const MAX_SAVED_CHARS: u32 = 1024;

/// The model.
#[derive(Debug, Clone)]
pub struct Npylm {
    chars: u32,
    max_len: usize,
    /// Character trigram model over `0..chars`, end-of-word `chars + 1`; context symbol
    /// begin-of-word `chars`.
    pub char_model: Hpylm,
    /// Word bigram model.
    pub word_model: Hpylm,
    ids: DetHashMap<Vec<u32>, u32>,
    spellings: Vec<Vec<u32>>,
    lambda: f64,
    /// `P_char(k)` for `k = 0 ..= max_len` (index 0 unused).
    length_mass: Vec<f64>,
    /// Words drawn from the base, and their summed lengths minus one (for λ).
    base_draws: (u64, u64),
    /// Base draws added or removed since `length_mass` was computed.
    stale_draws: u64,
    /// Every prefix of a known word (one with customers), with how many known words
    /// have it: lattice decoding walks the lattice only along these.
    prefixes: DetHashMap<Vec<u32>, u32>,
}

impl Npylm {
    /// A model over `chars` character symbols, words of at most `max_len` characters, a
    /// character model of order `char_order` (2 or 3: the exact length distribution is
    /// computed over two-symbol contexts).
    pub fn new(chars: u32, max_len: usize, char_order: usize) -> Self {
        let mut m = Self {
            chars,
            max_len,
            char_model: Hpylm::new(char_order.clamp(2, 3)),
            word_model: Hpylm::new(2),
            ids: DetHashMap::default(),
            spellings: vec![Vec::new(), Vec::new()],
            lambda: 3.0,
            length_mass: Vec::new(),
            base_draws: (0, 0),
            stale_draws: 0,
            prefixes: DetHashMap::default(),
        };
        m.refresh_length_mass();
        m
    }

    /// The same empty model with a word model of order `order` (2: bigram, 3: trigram).
    /// Lattice decoding ([`crate::lexicon::sample_lattice`]) needs the bigram; text
    /// segmentation takes either.
    pub fn with_word_order(mut self, order: usize) -> Self {
        self.word_model = Hpylm::new(order.clamp(2, 3));
        self
    }

    /// Order of the word model.
    pub fn word_order(&self) -> usize {
        self.word_model.order()
    }

    /// Maximum word length.
    pub fn max_len(&self) -> usize {
        self.max_len
    }

    fn bow(&self) -> u32 {
        self.chars
    }

    fn eow(&self) -> u32 {
        self.chars + 1
    }

    fn char_base(&self) -> f64 {
        1.0 / f64::from(self.chars + 1)
    }

    /// The id of a spelling, if it was ever interned.
    pub fn id(&self, spelling: &[u32]) -> Option<u32> {
        self.ids.get(spelling).copied()
    }

    /// Number of character symbols.
    pub fn chars(&self) -> u32 {
        self.chars
    }

    /// The id of a spelling if it is a known word: one the word model holds customers of.
    /// Any other spelling has the same probability as a never-seen one.
    pub fn known(&self, spelling: &[u32]) -> Option<u32> {
        self.prefixes.get(spelling)?;
        self.id(spelling).filter(|&id| self.unigram_tables(id) > 0)
    }

    /// Whether some known word begins with `prefix`.
    pub fn is_known_prefix(&self, prefix: &[u32]) -> bool {
        prefix.is_empty() || self.prefixes.contains_key(prefix)
    }

    /// Known words, with their spellings (in id order).
    pub fn known_words(&self) -> impl Iterator<Item = (u32, &[u32])> + '_ {
        (2..self.spellings.len() as u32)
            .filter(|&id| self.unigram_tables(id) > 0)
            .map(|id| (id, self.spelling(id)))
    }

    fn unigram_tables(&self, id: u32) -> u32 {
        self.word_model.restaurant(&[]).map_or(0, |r| r.dish(id).1)
    }

    /// `ln P_char(c | history)`, `history` starting with the begin-of-word symbol
    /// ([`Npylm::begin_of_word`]); `c = chars` is the end of the word.
    pub fn char_log_prob(&self, history: &[u32], c: u32) -> f64 {
        let c = if c == self.chars { self.eow() } else { c };
        self.char_model.prob(history, c, self.char_base()).ln()
    }

    /// The begin-of-word context symbol.
    pub fn begin_of_word(&self) -> u32 {
        self.bow()
    }

    /// `ln((1 − EOS_BASE) · Po(k − 1; λ) / P_char(k))`: what turns `ln P_char(w)` of a
    /// k-character spelling into `ln G0'(w)`.
    pub fn log_length_factor(&self, k: usize) -> f64 {
        ((1.0 - EOS_BASE) * self.length_correction(k)).ln()
    }

    /// The id of a spelling, interning it.
    pub fn intern(&mut self, spelling: &[u32]) -> u32 {
        if let Some(&id) = self.ids.get(spelling) {
            return id;
        }
        let id = self.spellings.len() as u32;
        self.ids.insert(spelling.to_vec(), id);
        self.spellings.push(spelling.to_vec());
        id
    }

    /// The spelling of word `id`.
    pub fn spelling(&self, id: u32) -> &[u32] {
        &self.spellings[id as usize]
    }

    /// `P_char(spelling)`: the character model's probability of exactly this spelling.
    pub fn spelling_prob(&self, spelling: &[u32]) -> f64 {
        let mut history = vec![self.bow()];
        let mut p = 1.0;
        for &c in spelling {
            p *= self.char_model.prob(&history, c, self.char_base());
            history.push(c);
        }
        p * self.char_model.prob(&history, self.eow(), self.char_base())
    }

    /// The Poisson length correction `Po(k − 1; λ) / P_char(k)`.
    pub fn length_correction(&self, k: usize) -> f64 {
        let mass = self.length_mass.get(k).copied().unwrap_or(0.0);
        if k == 0 || mass <= 0.0 {
            return 0.0;
        }
        let j = (k - 1) as f64;
        let log_po = j * self.lambda.ln() - self.lambda - ln_factorial(k - 1);
        log_po.exp() / mass
    }

    /// `G0'(w)`: the word model's base probability of a spelling (EOS excluded).
    pub fn base(&self, spelling: &[u32]) -> f64 {
        (1.0 - EOS_BASE) * self.spelling_prob(spelling) * self.length_correction(spelling.len())
    }

    /// Base probability of word `id` (EOS included).
    pub fn base_of(&self, id: u32) -> f64 {
        if id == EOS {
            EOS_BASE
        } else {
            self.base(&self.spellings[id as usize].clone())
        }
    }

    /// `P(w | history)`: the history's last `order − 1` words are the context.
    pub fn prob(&self, history: &[u32], w: u32, base: f64) -> f64 {
        self.word_model.prob(history, w, base)
    }

    /// Adds word `w` after `history` (the previous words, [`BOS`] first); a new base draw
    /// adds its spelling to the character model.
    pub fn add<R: Rng + ?Sized>(&mut self, history: &[u32], w: u32, rng: &mut R) {
        let base = self.base_of(w);
        if self.word_model.add(history, w, base, rng) && w != EOS {
            let spelling = self.spellings[w as usize].clone();
            self.base_draws.0 += 1;
            self.base_draws.1 += spelling.len() as u64 - 1;
            self.stale_draws += 1;
            let mut history = vec![self.bow()];
            for &c in &spelling {
                self.char_model.add(&history, c, self.char_base(), rng);
                history.push(c);
            }
            let eow = self.eow();
            self.char_model.add(&history, eow, self.char_base(), rng);
            if self.unigram_tables(w) == 1 {
                self.change_prefixes(&spelling, true);
            }
        }
    }

    /// Counts the prefixes of a word that became known (`gained`) or unknown.
    fn change_prefixes(&mut self, spelling: &[u32], gained: bool) {
        for k in 1..=spelling.len() {
            if gained {
                *self.prefixes.entry(spelling[..k].to_vec()).or_insert(0) += 1;
            } else if let Some(n) = self.prefixes.get_mut(&spelling[..k]) {
                *n -= 1;
                if *n == 0 {
                    self.prefixes.remove(&spelling[..k]);
                }
            }
        }
    }

    /// Removes word `w` after `history`, and its spelling if its base draw goes.
    pub fn remove<R: Rng + ?Sized>(&mut self, history: &[u32], w: u32, rng: &mut R) {
        if self.word_model.remove(history, w, rng) == Some(true) && w != EOS {
            let spelling = self.spellings[w as usize].clone();
            self.base_draws.0 -= 1;
            self.base_draws.1 -= spelling.len() as u64 - 1;
            self.stale_draws += 1;
            let mut history = vec![self.bow()];
            for &c in &spelling {
                self.char_model.remove(&history, c, rng);
                history.push(c);
            }
            let eow = self.eow();
            self.char_model.remove(&history, eow, rng);
            if self.unigram_tables(w) == 0 {
                self.change_prefixes(&spelling, false);
            }
        }
    }

    /// Resamples the HPYLM hyperparameters and λ (Gamma(1, 1) prior, conjugate to the
    /// Poisson lengths of the base draws), then recomputes `P_char(k)`.
    pub fn resample_hyperparameters<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.word_model.resample_hyperparameters(rng);
        self.char_model.resample_hyperparameters(rng);
        let (n, sum) = self.base_draws;
        if let Ok(g) = Gamma::new(1.0 + sum as f64, 1.0 / (1.0 + n as f64)) {
            self.lambda = g.sample(rng).max(1e-3);
        }
        self.refresh_length_mass();
    }

    /// Recomputes `P_char(k)` if the character model has changed by more than
    /// 1 % (`STALE_FRACTION`) of its base draws since it was last computed, so that `G0`
    /// stays a distribution (summing to `1 − EOS_BASE`) while a corpus is being learned:
    /// with `P_char(k)` of an earlier character model it is not, and in a first sweep
    /// over br-phono, with `P_char(k)` of the empty model, it inflated short new words
    /// many times over.
    pub fn refresh_stale_length_mass(&mut self) {
        if self.stale_draws as f64 > STALE_FRACTION * self.base_draws.0 as f64 {
            self.refresh_length_mass();
        }
    }

    /// Recomputes `P_char(k)`, `k ≤ max_len`, by forward dynamic programming over the
    /// character model's two-symbol contexts. A context without a trigram restaurant
    /// predicts as its one-symbol suffix does, so all such states with the same last
    /// symbol are summed into one: the cost is (trigram contexts + symbols) × symbols per
    /// length, not symbols³.
    pub fn refresh_length_mass(&mut self) {
        self.stale_draws = 0;
        let c = self.chars as usize;
        let (bow, eow, base) = (self.bow(), self.eow(), self.char_base());
        let cm = &self.char_model;
        // Outcome i: symbol i for i < c, the end of the word for i = c.
        let index = |w: u32| match w as usize {
            i if i < c => Some(i),
            _ if w == eow => Some(c),
            _ => None,
        };
        let row0 = cm.predictive_row_at(cm.restaurant(&[]), 0, &vec![base; c + 1], index);
        // Rows of one-symbol contexts b ∈ symbols ∪ {BOW} (index c).
        let row1: Vec<Vec<f64>> = (0..=c)
            .map(|b| {
                let r = cm.restaurant(&[if b == c { bow } else { b as u32 }]);
                cm.predictive_row_at(r, 1, &row0, index)
            })
            .collect();
        // Trigram contexts (a, b), a ∈ symbols ∪ {BOW}, b a symbol, and their rows.
        let mut contexts: Vec<(usize, usize)> = Vec::new();
        let mut row2: Vec<Vec<f64>> = Vec::new();
        if cm.order() >= 3 {
            // In context order, not the hash map's: the sums below follow this order.
            let mut trigram: Vec<(&[u32], &Restaurant)> = cm.restaurants_at(2).collect();
            trigram.sort_unstable_by_key(|&(ctx, _)| ctx);
            for (ctx, r) in trigram {
                let a = if ctx[0] == bow { c } else { ctx[0] as usize };
                let b = ctx[1] as usize;
                if a > c || b >= c {
                    continue;
                }
                contexts.push((a, b));
                row2.push(cm.predictive_row_at(Some(r), 2, &row1[b], index));
            }
        }
        // State: the mass of explicit trigram contexts, and per last symbol the rest.
        // After symbol b, symbol x leads to the explicit context (b, x) if there is one,
        // else to the rest of x: `implicit[b][x]` is 1 or 0 and `explicit_after[b]` lists
        // the (x, context) pairs, so each step is a dense pass over the symbols (without
        // a branch per symbol) and a sparse one. Every accumulator receives the same
        // additions in the same order as a branch per symbol would make them.
        let mut implicit = vec![vec![1.0; c]; c + 1];
        let mut explicit_after: Vec<Vec<(usize, usize)>> = vec![Vec::new(); c + 1];
        for (j, &(a, b)) in contexts.iter().enumerate() {
            implicit[a][b] = 0.0;
            explicit_after[a].push((b, j));
        }
        let spread = |explicit: &mut [f64], rest: &mut [f64], b: usize, v: f64, row: &[f64]| {
            for ((r, &p), &m) in rest.iter_mut().zip(&row[..c]).zip(&implicit[b]) {
                *r += v * p * m;
            }
            for &(x, j) in &explicit_after[b] {
                explicit[j] += v * row[x];
            }
        };
        let mut explicit = vec![0.0; contexts.len()];
        let mut rest = vec![0.0; c];
        spread(&mut explicit, &mut rest, c, 1.0, &row1[c]);
        let mut mass = vec![0.0; self.max_len + 1];
        for slot in mass.iter_mut().skip(1) {
            let mut next_explicit = vec![0.0; contexts.len()];
            let mut next_rest = vec![0.0; c];
            let mut end = 0.0;
            for (b, &v) in rest.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                end += v * row1[b][c];
                spread(&mut next_explicit, &mut next_rest, b, v, &row1[b]);
            }
            for (j, &v) in explicit.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                let b = contexts[j].1;
                end += v * row2[j][c];
                spread(&mut next_explicit, &mut next_rest, b, v, &row2[j]);
            }
            *slot = end;
            explicit = next_explicit;
            rest = next_rest;
        }
        self.length_mass = mass;
    }

    /// The model as plain data ([`SavedNpylm`]).
    pub fn saved(&self) -> SavedNpylm {
        SavedNpylm {
            chars: self.chars,
            max_len: self.max_len,
            spellings: self.spellings[2..].to_vec(),
            lambda: self.lambda,
            length_mass: self.length_mass.clone(),
            base_draws: self.base_draws,
            stale_draws: self.stale_draws,
            char_model: self.char_model.saved(),
            word_model: self.word_model.saved(),
        }
    }

    /// The model `saved` describes, checked: spellings of known symbols, each once and
    /// at most `max_len` long; λ and `P_char(k)` finite; both HPYLMs as
    /// [`Hpylm::restored`] checks them (the character model over the symbols, the
    /// end-of-word symbol and the begin-of-word context; the word model over the
    /// spellings' ids); the base draws those of the word model's empty context.
    pub fn restored(saved: &SavedNpylm) -> Result<Self, SavedModelError> {
        let invalid = |field: &str, message: String| SavedModelError::new(field, message);
        let (chars, max_len) = (saved.chars, saved.max_len);
        if !(1..=MAX_SAVED_CHARS).contains(&chars) {
            return Err(invalid(
                "chars",
                format!("{chars}: must be 1 to {MAX_SAVED_CHARS}"),
            ));
        }
        if max_len == 0 {
            return Err(invalid("max_len", "0: must be at least 1".into()));
        }
        let mut ids: DetHashMap<Vec<u32>, u32> = DetHashMap::default();
        let mut spellings = vec![Vec::new(), Vec::new()];
        for (i, spelling) in saved.spellings.iter().enumerate() {
            let field = format!("spellings[{i}]");
            if spelling.is_empty()
                || spelling.len() > max_len
                || spelling.iter().any(|&c| c >= chars)
            {
                let message = format!(
                    "{spelling:?}: a spelling has 1 to {max_len} symbols, each below {chars}"
                );
                return Err(invalid(&field, message));
            }
            if ids
                .insert(spelling.clone(), spellings.len() as u32)
                .is_some()
            {
                return Err(invalid(&field, format!("{spelling:?} is spelled twice")));
            }
            spellings.push(spelling.clone());
        }
        if !(saved.lambda.is_finite() && saved.lambda > 0.0) {
            return Err(invalid(
                "lambda",
                format!("{}: must be positive", saved.lambda),
            ));
        }
        let mass = &saved.length_mass;
        if mass.len() != max_len + 1 || mass.iter().any(|p| !(p.is_finite() && *p >= 0.0)) {
            let message = format!(
                "{} values: must be max_len + 1 = {} probabilities",
                mass.len(),
                max_len + 1
            );
            return Err(invalid("length_mass", message));
        }
        let char_model = Hpylm::restored(&saved.char_model, chars + 2, 2..=3)
            .map_err(|e| e.within("char_model"))?;
        let words = spellings.len() as u32;
        let word_model =
            Hpylm::restored(&saved.word_model, words, 2..=3).map_err(|e| e.within("word_model"))?;
        // (Not `new`: its P_char(k) costs chars² to compute, and is read from the file.)
        let mut m = Self {
            chars,
            max_len,
            char_model,
            word_model,
            ids,
            spellings,
            lambda: saved.lambda,
            length_mass: saved.length_mass.clone(),
            base_draws: saved.base_draws,
            stale_draws: saved.stale_draws,
            prefixes: DetHashMap::default(),
        };
        let mut draws = (0u64, 0u64);
        for (id, spelling) in m.spellings.iter().enumerate().skip(2) {
            let tables = u64::from(m.unigram_tables(id as u32));
            draws.0 += tables;
            draws.1 += tables * (spelling.len() as u64 - 1);
        }
        if draws != saved.base_draws {
            let message = format!("{:?}, but the word model's empty context has {draws:?} (tables of words, and of their lengths minus one)", saved.base_draws);
            return Err(invalid("base_draws", message));
        }
        let known: Vec<Vec<u32>> = m.known_words().map(|(_, s)| s.to_vec()).collect();
        for spelling in &known {
            m.change_prefixes(spelling, true);
        }
        Ok(m)
    }

    /// The current λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
}

fn ln_factorial(n: usize) -> f64 {
    (1..=n).map(|k| (k as f64).ln()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::add_utterance;
    use crate::rng::{stream, Channel};

    #[test]
    fn length_mass_matches_enumeration_on_a_tiny_alphabet() {
        let mut m = Npylm::new(2, 3, 3);
        let mut rng = stream(5, Channel::Lexicon, 0);
        for w in [[0u32, 1].as_slice(), &[1], &[0, 0, 1], &[1, 1]] {
            let id = m.intern(w);
            m.add(&[BOS], id, &mut rng);
        }
        m.refresh_length_mass();
        for k in 1..=3usize {
            let mut total = 0.0;
            for code in 0..(1u32 << k) {
                let spelling: Vec<u32> = (0..k).map(|i| (code >> i) & 1).collect();
                total += m.spelling_prob(&spelling);
            }
            assert!((total - m.length_mass[k]).abs() < 1e-12, "k = {k}");
        }
    }

    /// Whether, for every length k ≤ 6, the base mass of all spellings of k of the 3
    /// symbols is `(1 − EOS_BASE) · Po(k − 1; λ)`.
    fn lengths_follow_the_poisson(m: &Npylm) -> bool {
        (1..=6usize).all(|k| {
            let count = 3u32.pow(k as u32);
            let total: f64 = (0..count)
                .map(|code| {
                    let spelling: Vec<u32> =
                        (0..k).map(|i| code / 3u32.pow(i as u32) % 3).collect();
                    m.base(&spelling)
                })
                .sum();
            let j = (k - 1) as f64;
            let po = (j * m.lambda.ln() - m.lambda - ln_factorial(k - 1)).exp();
            (total - (1.0 - EOS_BASE) * po).abs() < 1e-12
        })
    }

    #[test]
    fn the_base_measure_over_lengths_is_the_poisson() {
        assert!(lengths_follow_the_poisson(&Npylm::new(3, 6, 3)));
    }

    #[test]
    fn a_trained_model_base_is_a_distribution_again_once_its_stale_length_mass_is_refreshed() {
        let mut m = Npylm::new(3, 6, 3);
        let mut rng = stream(4, Channel::Lexicon, 0);
        for w in [
            &[0u32, 1, 2][..],
            &[2, 2],
            &[0, 1, 2],
            &[1],
            &[2, 0, 0, 1],
            &[1, 1],
        ] {
            let id = m.intern(w);
            m.add(&[BOS], id, &mut rng);
        }
        // The character model has learned; P_char(k) is still the empty model's.
        assert!(!lengths_follow_the_poisson(&m));
        m.refresh_stale_length_mass();
        assert!(lengths_follow_the_poisson(&m));
    }

    /// A small trained model: three words in a few utterances, hyperparameters drawn.
    fn trained() -> Npylm {
        let mut m = Npylm::new(5, 6, 3);
        let mut rng = stream(9, Channel::Lexicon, 0);
        let words: Vec<u32> = [&[0u32, 1, 2][..], &[3, 3], &[4, 0, 1, 1]]
            .iter()
            .map(|s| m.intern(s))
            .collect();
        for u in [[0, 1], [2, 1], [0, 2], [0, 0]] {
            let ids: Vec<u32> = u.iter().map(|&k| words[k]).collect();
            add_utterance(&mut m, &ids, &mut rng);
        }
        m.resample_hyperparameters(&mut rng);
        m.intern(&[2, 2, 2]);
        m
    }

    #[test]
    fn a_restored_model_predicts_and_learns_on_exactly_as_the_original() {
        let mut m = trained();
        let saved = m.saved();
        let json = serde_json::to_string(&saved).unwrap();
        let back: SavedNpylm = serde_json::from_str(&json).unwrap();
        assert_eq!(back, saved);
        let mut r = Npylm::restored(&back).unwrap();
        assert_eq!(r.saved(), saved);
        for spelling in [&[0u32, 1, 2][..], &[3, 3], &[2, 2, 2], &[1]] {
            assert_eq!(r.known(spelling), m.known(spelling));
            assert_eq!(r.id(spelling), m.id(spelling));
            assert_eq!(r.base(spelling).to_bits(), m.base(spelling).to_bits());
            for prefix in 0..=spelling.len() {
                let p = &spelling[..prefix];
                assert_eq!(r.is_known_prefix(p), m.is_known_prefix(p));
            }
        }
        for w in 1..6u32 {
            for h in [BOS, 2, 3, 4] {
                let (a, b) = (m.prob(&[h], w, 0.1), r.prob(&[h], w, 0.1));
                assert_eq!(a.to_bits(), b.to_bits(), "P({w} | {h})");
            }
        }
        // Learning goes on with the same draws.
        let (mut g1, mut g2) = (
            stream(3, Channel::Lexicon, 1),
            stream(3, Channel::Lexicon, 1),
        );
        let id = m.id(&[3, 3]).unwrap();
        for (model, rng) in [(&mut m, &mut g1), (&mut r, &mut g2)] {
            add_utterance(model, &[id, id], rng);
            model.resample_hyperparameters(rng);
        }
        assert_eq!(r.saved(), m.saved());
    }

    fn refused(edit: impl Fn(&mut SavedNpylm)) -> String {
        let mut saved = trained().saved();
        edit(&mut saved);
        Npylm::restored(&saved).expect_err("refused").to_string()
    }

    #[test]
    fn a_model_no_learner_could_have_left_is_refused_naming_the_field() {
        let e = refused(|s| s.word_model.restaurants[0].dishes[0].1.push(0));
        assert!(
            e.starts_with("word_model.restaurants[0].dishes[0]: "),
            "{e}"
        );
        let e = refused(|s| s.word_model.restaurants[0].dishes[0].0 = 99);
        assert!(
            e.contains("word_model.restaurants[0].dishes[0]") && e.contains("99"),
            "{e}"
        );
        let e = refused(|s| s.char_model.discount[1] = 1.5);
        assert!(e.starts_with("char_model.discount[1]: "), "{e}");
        let e = refused(|s| s.word_model.strength.pop().map(drop).unwrap_or(()));
        assert!(e.starts_with("word_model.strength: "), "{e}");
        let e = refused(|s| s.lambda = f64::NAN);
        assert!(e.starts_with("lambda: "), "{e}");
        let e = refused(|s| s.spellings[1] = s.spellings[0].clone());
        assert!(e.starts_with("spellings[1]: "), "{e}");
        let e = refused(|s| s.spellings[0] = vec![7]);
        assert!(e.starts_with("spellings[0]: "), "{e}");
        let e = refused(|s| s.length_mass.pop().map(drop).unwrap_or(()));
        assert!(e.starts_with("length_mass: "), "{e}");
        let e = refused(|s| s.base_draws.0 += 1);
        assert!(e.starts_with("base_draws: "), "{e}");
        // A child's tables are customers of its parent: more tables than that is refused.
        let e = refused(|s| {
            let r = s
                .word_model
                .restaurants
                .iter_mut()
                .find(|r| !r.context.is_empty());
            r.unwrap().dishes[0].1.push(1);
        });
        assert!(
            e.contains("word_model.restaurants[") && e.contains("parent"),
            "{e}"
        );
        let e = refused(|s| {
            let r = s.word_model.restaurants[1].clone();
            s.word_model.restaurants.push(r);
        });
        assert!(e.contains("context"), "{e}");
    }
}
