//! The words a lattice spells between two of its nodes, under one model.
//!
//! From each start node a walk over the lattice's arcs keeps one state per distinct
//! spelling prefix while the prefix is on the prefix tree of known words, and one per
//! (node, last two syllables) once it leaves it: the character trigram needs no more.
//! Every state's score accumulates acoustic and spelling log-probabilities over all the
//! lattice paths that reach it. A depth-`k` state at node `e` ends a word of `k`
//! syllables: a known word (its acoustic mass alone, since the word model prices it) or
//! an unknown one (acoustic × `G0'`, the base measure, summed over all unknown spellings
//! at once). Nothing is enumerated path by path, and known and unknown words are kept
//! apart exactly, with no subtraction.
//!
//! The same walk in the max semiring gives the best path of each word, for Viterbi
//! decoding.

use super::npylm::Npylm;
use crate::det::{DetHashMap, DetHashSet};
use crate::math::log_sum_exp;
use crate::speech::Lattice;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Context symbol for "no symbol" (the history before the begin-of-word marker).
const NO_SYMBOL: u32 = u32::MAX;

/// How alternatives combine: summed (forward filtering) or maximised (Viterbi).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Semiring {
    /// `ln(eᵃ + eᵇ)`.
    Log,
    /// `max(a, b)`.
    Max,
}

impl Semiring {
    /// `a ⊕ b`.
    pub fn plus(self, a: f64, b: f64) -> f64 {
        match self {
            Semiring::Log => log_sum_exp(a, b),
            Semiring::Max => a.max(b),
        }
    }
}

/// Exponents of the two scores: the language model's (an inverse temperature when
/// annealing) and the acoustic model's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Exponent of language-model probabilities (word and spelling model).
    pub lm: f64,
    /// Exponent of the lattice's acoustic probabilities.
    pub acoustic: f64,
}

impl Default for Scales {
    fn default() -> Self {
        Self {
            lm: 1.0,
            acoustic: 1.0,
        }
    }
}

/// A known word spelled from a start node to `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownSpan {
    /// End node.
    pub end: usize,
    /// The word.
    pub id: u32,
    /// Scaled log acoustic probability of the lattice paths spelling it (⊕ over paths).
    pub acoustic: f64,
}

/// A walk state.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Key {
    /// On the known-word prefix tree: the node and the spelling so far.
    Prefix(usize, Vec<u32>),
    /// Off it: the node and the last two symbols of the spelling.
    Free(usize, u32, u32),
}

impl Key {
    fn node(&self) -> usize {
        match self {
            Key::Prefix(n, _) | Key::Free(n, _, _) => *n,
        }
    }

    /// The character model's history `(h₂, h₁)` after this state.
    fn history(&self, bow: u32) -> (u32, u32) {
        match self {
            Key::Prefix(_, s) => match s.as_slice() {
                [] => (NO_SYMBOL, bow),
                [a] => (bow, *a),
                [.., a, b] => (*a, *b),
            },
            Key::Free(_, a, b) => (*a, *b),
        }
    }
}

/// A state's scores: ⊕ over paths of acoustic + spelling, and the spelling part alone
/// (one value per prefix; unused off the tree).
#[derive(Debug, Clone, Copy)]
struct Value {
    score: f64,
    spelling: f64,
}

/// The states of `layer` (held in key order) that `keep` keeps.
fn kept(layer: &[(Key, Value)], keep: impl Fn(&Key) -> bool) -> Vec<(Key, Value)> {
    layer
        .iter()
        .filter(|(key, _)| keep(key))
        .map(|(a, b)| (a.clone(), *b))
        .collect()
}

/// The next layer from the moves `(state, score, spelling)` in the order they were made:
/// one state per key, in key order, its score the ⊕ of its moves' scores in that order
/// and its spelling the first move's. Sums and draws over a layer follow its key order,
/// not a hash table's layout, which a new standard library may change.
fn merged(mut moves: Vec<(Key, Value)>, semiring: Semiring) -> Vec<(Key, Value)> {
    // Stable: moves into one state stay in the order they were made.
    moves.sort_by(|a, b| a.0.cmp(&b.0));
    let mut layer: Vec<(Key, Value)> = Vec::with_capacity(moves.len());
    for (key, value) in moves {
        match layer.last_mut() {
            Some((last, v)) if *last == key => v.score = semiring.plus(v.score, value.score),
            _ => layer.push((key, value)),
        }
    }
    layer
}

/// The spans of one lattice.
#[derive(Debug)]
pub struct Spans<'m> {
    model: &'m Npylm,
    semiring: Semiring,
    scales: Scales,
    /// Per start node, its walk: `layers[s][k]` are the states after `k` syllables, in
    /// key order.
    layers: Vec<Vec<Vec<(Key, Value)>>>,
    /// Per start node, the known words it begins.
    pub known: Vec<Vec<KnownSpan>>,
    /// Per start node, `(end, ⊕ over unknown spellings of scaled acoustic + lm·ln G0')`.
    pub unknown: Vec<Vec<(usize, f64)>>,
    into: Vec<Vec<usize>>,
    chars: CharCache,
    /// A spelling being looked up.
    scratch: Vec<u32>,
}

/// Memoised `ln P_char(c | h₂, h₁)` for one fixed model.
#[derive(Debug, Default)]
struct CharCache(DetHashMap<(u32, u32, u32), f64>);

impl CharCache {
    fn get(&mut self, model: &Npylm, (h2, h1): (u32, u32), c: u32) -> f64 {
        *self.0.entry((h2, h1, c)).or_insert_with(|| {
            if h2 == NO_SYMBOL {
                model.char_log_prob(&[h1], c)
            } else {
                model.char_log_prob(&[h2, h1], c)
            }
        })
    }
}

impl<'m> Spans<'m> {
    /// Walks `lattice` from every node, words of at most `model.max_len()` syllables.
    pub fn new(model: &'m Npylm, lattice: &Lattice, semiring: Semiring, scales: Scales) -> Self {
        let nodes = lattice.nodes();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); nodes];
        let mut into: Vec<Vec<usize>> = vec![Vec::new(); nodes];
        for (i, a) in lattice.arcs().iter().enumerate() {
            out[a.from].push(i);
            into[a.to].push(i);
        }
        let mut spans = Self {
            model,
            semiring,
            scales,
            layers: Vec::with_capacity(nodes),
            known: Vec::with_capacity(nodes),
            unknown: Vec::with_capacity(nodes),
            into,
            chars: CharCache::default(),
            scratch: Vec::new(),
        };
        for s in 0..nodes {
            spans.walk_from(s, lattice, &out);
        }
        spans
    }

    /// The state after `key` reads syllable `c` into `node` (the longer spelling is
    /// looked up in `scratch`, and allocated only if it is a known prefix).
    fn step(&mut self, key: &Key, c: u32, node: usize) -> Key {
        match key {
            Key::Prefix(_, s) => {
                let longer = &mut self.scratch;
                longer.clear();
                longer.extend_from_slice(s);
                longer.push(c);
                if self.model.is_known_prefix(longer) {
                    Key::Prefix(node, longer.clone())
                } else {
                    Key::Free(node, key.history(self.model.begin_of_word()).1, c)
                }
            }
            Key::Free(_, _, h1) => Key::Free(node, *h1, c),
        }
    }

    /// Scaled `ln P_char(c | history of key)`.
    fn char_score(&mut self, key: &Key, c: u32) -> f64 {
        let history = key.history(self.model.begin_of_word());
        self.scales.lm * self.chars.get(self.model, history, c)
    }

    /// The score of ending an unknown word of `k` syllables in state `key`.
    fn end_score(&mut self, key: &Key, value: Value, k: usize) -> f64 {
        let eow = self.model.chars();
        value.score + self.char_score(key, eow) + self.scales.lm * self.model.log_length_factor(k)
    }

    fn walk_from(&mut self, s: usize, lattice: &Lattice, out: &[Vec<usize>]) {
        let start = Value {
            score: 0.0,
            spelling: 0.0,
        };
        let mut layers = vec![vec![(Key::Prefix(s, Vec::new()), start)]];
        let mut known = Vec::new();
        let mut unknown: Vec<(usize, f64)> = Vec::new();
        for k in 1..=self.model.max_len() {
            let mut moves = Vec::new();
            for (key, value) in &layers[k - 1] {
                for &i in &out[key.node()] {
                    let arc = lattice.arcs()[i];
                    let c = u32::from(arc.syllable.0);
                    let lp = self.char_score(key, c);
                    let to = self.step(key, c, arc.to);
                    let score = value.score + self.scales.acoustic * arc.log_prob + lp;
                    let spelling = value.spelling + lp;
                    moves.push((to, Value { score, spelling }));
                }
            }
            if moves.is_empty() {
                break;
            }
            let next = merged(moves, self.semiring);
            for (key, value) in &next {
                let end = key.node();
                let word = match key {
                    Key::Prefix(_, spelling) => self.model.known(spelling),
                    Key::Free(..) => None,
                };
                match word {
                    Some(id) => known.push(KnownSpan {
                        end,
                        id,
                        acoustic: value.score - value.spelling,
                    }),
                    None => {
                        let score = self.end_score(key, *value, k);
                        match unknown.iter_mut().find(|(e, _)| *e == end) {
                            Some(slot) => slot.1 = self.semiring.plus(slot.1, score),
                            None => unknown.push((end, score)),
                        }
                    }
                }
            }
            layers.push(next);
        }
        self.layers.push(layers);
        self.known.push(known);
        self.unknown.push(unknown);
    }

    /// The walk states from `s` that end an unknown word at `e`.
    fn unknown_ends(&mut self, s: usize, e: usize) -> Vec<UnknownEnd> {
        let mut ends = Vec::new();
        for k in 1..self.layers[s].len() {
            let states = kept(&self.layers[s][k], |key| key.node() == e);
            for (key, value) in states {
                if let Key::Prefix(_, spelling) = &key {
                    if self.model.known(spelling).is_some() {
                        continue;
                    }
                }
                ends.push(UnknownEnd {
                    score: self.end_score(&key, value, k),
                    forward: value.score,
                    k,
                    key,
                });
            }
        }
        ends
    }

    /// The spelling of an unknown word from `s` to `e`: drawn in proportion to its
    /// score (Log) or the best one (Max); `choose` picks an index from scores.
    pub fn unknown_spelling(
        &mut self,
        lattice: &Lattice,
        s: usize,
        e: usize,
        choose: &mut dyn FnMut(&[f64]) -> usize,
    ) -> Vec<u32> {
        let mut ends = self.unknown_ends(s, e);
        let scores: Vec<f64> = ends.iter().map(|end| end.score).collect();
        let UnknownEnd { k, key, .. } = ends.swap_remove(choose(&scores));
        let (mut k, mut key) = (k, key);
        let mut tail = Vec::new();
        loop {
            let c = match &key {
                Key::Prefix(_, spelling) => {
                    let mut word = spelling.clone();
                    word.extend(tail.iter().rev());
                    return word;
                }
                Key::Free(_, _, c) => *c,
            };
            tail.push(c);
            let mut previous = self.predecessors(lattice, s, k, &key);
            let scores: Vec<f64> = previous
                .iter()
                .map(|p| p.forward + p.acoustic + p.spelling)
                .collect();
            key = previous.swap_remove(choose(&scores)).key;
            k -= 1;
        }
    }

    /// The states after `k − 1` syllables from `s` that read into the off-tree state
    /// `key` (after `k`), with their forward scores and the step's scores.
    fn predecessors(
        &mut self,
        lattice: &Lattice,
        s: usize,
        k: usize,
        key: &Key,
    ) -> Vec<Predecessor> {
        let Key::Free(node, _, c) = *key else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for i in self.into[node].clone() {
            let arc = lattice.arcs()[i];
            if u32::from(arc.syllable.0) != c {
                continue;
            }
            let states = kept(&self.layers[s][k - 1], |p| p.node() == arc.from);
            for (p, value) in states {
                if self.step(&p, c, node) != *key {
                    continue;
                }
                let spelling = self.char_score(&p, c);
                out.push(Predecessor {
                    key: p,
                    forward: value.score,
                    acoustic: self.scales.acoustic * arc.log_prob,
                    spelling,
                });
            }
        }
        out
    }

    /// A best-first enumeration of the unknown spellings from `s` to `e`, best first,
    /// each once (walks in the max semiring only): see [`Spans::next_spelling`].
    pub fn spelling_queue(&mut self, s: usize, e: usize) -> SpellingQueue {
        debug_assert_eq!(self.semiring, Semiring::Max);
        let heap = self
            .unknown_ends(s, e)
            .into_iter()
            .map(|end| {
                Best::new(
                    end.score,
                    Partial {
                        suffix: end.score - end.forward,
                        k: end.k,
                        key: end.key,
                        tail: Vec::new(),
                    },
                )
            })
            .collect();
        SpellingQueue {
            start: s,
            heap,
            emitted: DetHashSet::default(),
        }
    }

    /// The next best unknown spelling of `queue` and its score (scaled acoustic +
    /// lm · ln G0'), or `None` when all are out. A partial spelling is a walk state
    /// with the syllables after it; its bound, the state's forward Viterbi score plus
    /// the rest, is exact, so complete spellings come out in order (A*).
    pub fn next_spelling(
        &mut self,
        queue: &mut SpellingQueue,
        lattice: &Lattice,
    ) -> Option<(Vec<u32>, f64)> {
        let s = queue.start;
        while let Some(Best { bound, item: p }) = queue.heap.pop() {
            let c = match &p.key {
                Key::Prefix(_, spelling) => {
                    let mut word = spelling.clone();
                    word.extend(p.tail.iter().rev());
                    // Paths through different nodes can spell the same word: the first
                    // to come out is its best.
                    if queue.emitted.insert(word.clone()) {
                        return Some((word, bound));
                    }
                    continue;
                }
                Key::Free(_, _, c) => *c,
            };
            for q in self.predecessors(lattice, s, p.k, &p.key) {
                let suffix = p.suffix + q.acoustic + q.spelling;
                let mut tail = p.tail.clone();
                tail.push(c);
                queue.heap.push(Best::new(
                    q.forward + suffix,
                    Partial {
                        suffix,
                        k: p.k - 1,
                        key: q.key,
                        tail,
                    },
                ));
            }
        }
        None
    }
}

/// The unknown spellings of one span, enumerated best first ([`Spans::spelling_queue`]).
#[derive(Debug)]
pub struct SpellingQueue {
    start: usize,
    heap: BinaryHeap<Best<Partial>>,
    emitted: DetHashSet<Vec<u32>>,
}

/// A walk state that ends an unknown word: its end score, its forward score alone and
/// its depth.
struct UnknownEnd {
    score: f64,
    forward: f64,
    k: usize,
    key: Key,
}

/// A walk state one syllable before another: its forward score and the step's scaled
/// acoustic and spelling scores.
struct Predecessor {
    key: Key,
    forward: f64,
    acoustic: f64,
    spelling: f64,
}

/// A spelling known from walk state `key` (after `k` syllables) to the span's end:
/// `tail` holds the syllables after the state, last first, and `suffix` their score.
#[derive(Debug)]
struct Partial {
    suffix: f64,
    k: usize,
    key: Key,
    tail: Vec<u32>,
}

/// An item of a best-first search, ordered by its bound alone (a max-heap entry).
#[derive(Debug, Clone)]
pub struct Best<T> {
    /// The bound: the best score any completion of `item` can reach.
    pub bound: f64,
    /// The partial solution.
    pub item: T,
}

impl<T> Best<T> {
    /// `item` with bound `bound`.
    pub fn new(bound: f64, item: T) -> Self {
        Self { bound, item }
    }
}

impl<T> PartialEq for Best<T> {
    fn eq(&self, other: &Self) -> bool {
        self.bound.total_cmp(&other.bound) == Ordering::Equal
    }
}

impl<T> Eq for Best<T> {}

impl<T> PartialOrd for Best<T> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl<T> Ord for Best<T> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.bound.total_cmp(&other.bound)
    }
}
