//! Word segmentation of a lattice under the NPYLM: forward filtering over states
//! (lattice node, previous word), where every unknown previous word is one state since
//! the bigram treats all unseen contexts alike, then backward sampling of a word sequence
//! (the blocked Gibbs step of Algorithm 1, line 20) — or, in the max semiring, the best
//! word sequence (recognition with LM_{t−1}, line 3).
//!
//! The scored joint is `P(path)^a · Π P(wᵢ | wᵢ₋₁)^b · P(EOS | w_n)^b` with the
//! acoustic and language-model exponents of [`Scales`]; it is summed over every lattice
//! path and segmentation of it, exactly (tested against enumeration). A one-path lattice
//! is plain text.

use super::npylm::{Npylm, BOS, EOS, EOS_BASE, UNKNOWN};
use super::spans::{Best, Scales, Semiring, Spans, SpellingQueue};
use crate::det::{DetHashMap, DetHashSet};
use crate::rng::draw_log;
use crate::speech::Lattice;
use rand::{Rng, RngExt};
use std::collections::BinaryHeap;

/// A decoded lattice.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// The words' spellings, in order.
    pub words: Vec<Vec<u32>>,
    /// The lattice node each word ends at (the first word starts at node 0, each later
    /// one where the one before it ends).
    pub ends: Vec<usize>,
    /// `ln` of the summed joint over all paths and segmentations (sampling), or of the
    /// best one's (Viterbi).
    pub log_score: f64,
}

/// Draws a word sequence from the posterior over (path, segmentation) of `lattice`.
pub fn sample_lattice<R: Rng + ?Sized>(
    model: &Npylm,
    lattice: &Lattice,
    scales: Scales,
    rng: &mut R,
) -> Decoded {
    let mut choose = |scores: &[f64]| draw_log(scores, rng.random::<f64>());
    decode(model, lattice, scales, Semiring::Log, &mut choose)
}

/// The most probable (path, segmentation) of `lattice`.
pub fn best_lattice(model: &Npylm, lattice: &Lattice, scales: Scales) -> Decoded {
    decode(model, lattice, scales, Semiring::Max, &mut argmax)
}

/// The index of the largest score (the first of equals).
fn argmax(scores: &[f64]) -> usize {
    let mut best = 0;
    for (i, &s) in scores.iter().enumerate() {
        if s > scores[best] {
            best = i;
        }
    }
    best
}

/// One word ending at a node: from `start`, either a known span (its index in
/// `spans.known[start]`) or the unknown mass (index in `spans.unknown[start]`).
#[derive(Debug, Clone, Copy)]
enum Ending {
    Known(usize, usize),
    Unknown(usize, usize),
}

/// The language-model side of the transitions.
struct Transitions<'m> {
    model: &'m Npylm,
    lm: f64,
    unigram: DetHashMap<u32, f64>,
    /// `ln` of the unigram level's back-off factor `(θ₀ + d₀t₀)/(θ₀ + c₀)`.
    unigram_backoff: f64,
}

impl<'m> Transitions<'m> {
    fn new(model: &'m Npylm, lm: f64) -> Self {
        let wm = &model.word_model;
        let r = wm.restaurant(&[]);
        Self {
            model,
            lm,
            unigram: DetHashMap::default(),
            unigram_backoff: wm.predictive_at(r, 0, UNKNOWN, 1.0).ln(),
        }
    }

    fn unigram(&mut self, w: u32) -> f64 {
        let model = self.model;
        *self.unigram.entry(w).or_insert_with(|| {
            let base = if w == EOS {
                EOS_BASE
            } else {
                model.base(model.spelling(w))
            };
            let wm = &model.word_model;
            wm.predictive_at(wm.restaurant(&[]), 0, w, base)
        })
    }

    /// Scaled `ln P(w | previous)` of a known word (or EOS).
    fn known(&mut self, previous: u32, w: u32) -> f64 {
        let unigram = self.unigram(w);
        let wm = &self.model.word_model;
        let r = context(self.model, previous);
        self.lm * wm.predictive_at(r, 1, w, unigram).ln()
    }

    /// Scaled `ln` of what multiplies `G0'(u)` in `P(u | previous)` for an unknown `u`.
    fn unknown(&self, previous: u32) -> f64 {
        let wm = &self.model.word_model;
        let r = context(self.model, previous);
        self.lm * (wm.predictive_at(r, 1, UNKNOWN, 1.0).ln() + self.unigram_backoff)
    }
}

fn context(model: &Npylm, previous: u32) -> Option<&super::Restaurant> {
    if previous == UNKNOWN {
        None
    } else {
        model.word_model.restaurant(&[previous])
    }
}

/// The forward pass over (node, previous word) states.
struct Forward<'m> {
    spans: Spans<'m>,
    lm: Transitions<'m>,
    /// `alpha[e]`: per previous word (UNKNOWN for any unknown one), by word id, the ⊕ of
    /// joint scores of everything before node e. In word order, not a hash map's, so
    /// that draws over it do not follow the table's layout.
    alpha: Vec<Vec<(u32, f64)>>,
    /// The words ending at each node.
    ending: Vec<Vec<Ending>>,
}

fn forward<'m>(
    model: &'m Npylm,
    lattice: &Lattice,
    scales: Scales,
    semiring: Semiring,
) -> Forward<'m> {
    debug_assert_eq!(model.word_order(), 2, "lattices are decoded with a bigram");
    let spans = Spans::new(model, lattice, semiring, scales);
    let mut lm = Transitions::new(model, scales.lm);
    let nodes = lattice.nodes();
    let mut sums: Vec<DetHashMap<u32, f64>> = vec![DetHashMap::default(); nodes];
    sums[0].insert(BOS, 0.0);
    let mut alpha: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nodes];
    let mut ending: Vec<Vec<Ending>> = vec![Vec::new(); nodes];
    let add = |slot: &mut DetHashMap<u32, f64>, w: u32, score: f64| {
        slot.entry(w)
            .and_modify(|v| *v = semiring.plus(*v, score))
            .or_insert(score);
    };
    for s in 0..nodes - 1 {
        // Every span into s starts before it: its sums are complete.
        alpha[s] = in_word_order(std::mem::take(&mut sums[s]));
        let states = &alpha[s];
        for (i, span) in spans.known[s].iter().enumerate() {
            ending[span.end].push(Ending::Known(s, i));
            for &(previous, a) in states {
                let score = a + lm.known(previous, span.id) + span.acoustic;
                add(&mut sums[span.end], span.id, score);
            }
        }
        for (i, &(end, mass)) in spans.unknown[s].iter().enumerate() {
            ending[end].push(Ending::Unknown(s, i));
            for &(previous, a) in states {
                add(&mut sums[end], UNKNOWN, a + lm.unknown(previous) + mass);
            }
        }
    }
    alpha[nodes - 1] = in_word_order(std::mem::take(&mut sums[nodes - 1]));
    Forward {
        spans,
        lm,
        alpha,
        ending,
    }
}

/// The entries of `sums`, by word id.
fn in_word_order(sums: DetHashMap<u32, f64>) -> Vec<(u32, f64)> {
    let mut entries: Vec<(u32, f64)> = sums.into_iter().collect();
    entries.sort_unstable_by_key(|&(w, _)| w);
    entries
}

fn decode(
    model: &Npylm,
    lattice: &Lattice,
    scales: Scales,
    semiring: Semiring,
    choose: &mut dyn FnMut(&[f64]) -> usize,
) -> Decoded {
    let Forward {
        mut spans,
        mut lm,
        alpha,
        ending,
    } = forward(model, lattice, scales, semiring);
    let last = lattice.nodes() - 1;
    let finals: Vec<(u32, f64)> = alpha[last]
        .iter()
        .map(|&(w, a)| (w, a + lm.known(w, EOS)))
        .collect();
    let log_score = finals
        .iter()
        .fold(f64::NEG_INFINITY, |acc, &(_, s)| semiring.plus(acc, s));
    let scores: Vec<f64> = finals.iter().map(|f| f.1).collect();
    let (mut e, mut w) = (last, finals[choose(&scores)].0);
    let (mut words, mut ends) = (Vec::new(), Vec::new());
    while e > 0 {
        let mut candidates: Vec<(Ending, u32)> = Vec::new();
        let mut scores = Vec::new();
        for &end in &ending[e] {
            let (s, transition) = match end {
                Ending::Known(s, i) if spans.known[s][i].id == w => (s, spans.known[s][i].acoustic),
                Ending::Unknown(s, i) if w == UNKNOWN => (s, spans.unknown[s][i].1),
                _ => continue,
            };
            for &(previous, a) in &alpha[s] {
                let lm_score = if w == UNKNOWN {
                    lm.unknown(previous)
                } else {
                    lm.known(previous, w)
                };
                scores.push(a + lm_score + transition);
                candidates.push((end, previous));
            }
        }
        let (end, previous) = candidates[choose(&scores)];
        ends.push(e);
        let s = match end {
            Ending::Known(s, _) => {
                words.push(model.spelling(w).to_vec());
                s
            }
            Ending::Unknown(s, _) => {
                words.push(spans.unknown_spelling(lattice, s, e, choose));
                s
            }
        };
        e = s;
        w = previous;
    }
    words.reverse();
    ends.reverse();
    Decoded {
        words,
        ends,
        log_score,
    }
}

/// The `n` most probable distinct word sequences of `lattice`, best first, each with
/// the score of the best (path, segmentation) that spells it: the N-best list of
/// recognition with LM_{t−1}.
///
/// Exact, by A* backwards from the final node over (node, previous word) states: a
/// partial hypothesis (the words after a state) is bounded by the state's forward
/// Viterbi score, which is exact, so complete hypotheses come out in order. An unknown
/// word's spellings are enumerated lazily, best first, inside its span
/// (`Spans::next_spelling`); a hypothesis using the r-th best spelling of a span puts
/// its sibling with the (r+1)-th on the queue when it is taken.
pub fn nbest_lattice(model: &Npylm, lattice: &Lattice, scales: Scales, n: usize) -> Vec<Decoded> {
    let Forward {
        mut spans,
        mut lm,
        alpha,
        ending,
    } = forward(model, lattice, scales, Semiring::Max);
    let last = lattice.nodes() - 1;
    let mut spellings: DetHashMap<(usize, usize), Spellings> = DetHashMap::default();
    let mut heap = BinaryHeap::new();
    for &(w, a) in &alpha[last] {
        let suffix = lm.known(w, EOS);
        heap.push(Best::new(
            a + suffix,
            Hypothesis {
                suffix,
                node: last,
                state: w,
                words: Vec::new(),
                ends: Vec::new(),
                sibling: None,
            },
        ));
    }
    let mut out: Vec<Decoded> = Vec::new();
    let mut seen: DetHashSet<Vec<Vec<u32>>> = DetHashSet::default();
    while out.len() < n {
        let Some(Best { bound, item: h }) = heap.pop() else {
            break;
        };
        if let Some(sib) = h.sibling {
            let key = (h.node, sib.end);
            let list = spellings.get_mut(&key).expect("the span's spellings");
            if let Some((word, score)) = list.get(sib.rank + 1, &mut spans, lattice) {
                let mut words = h.words.clone();
                *words.last_mut().expect("the unknown word") = word;
                let suffix = sib.before + score;
                heap.push(Best::new(
                    sib.alpha + suffix,
                    Hypothesis {
                        suffix,
                        words,
                        sibling: Some(Sibling {
                            rank: sib.rank + 1,
                            ..sib
                        }),
                        ..h.clone()
                    },
                ));
            }
        }
        if h.node == 0 {
            let (mut words, mut ends) = (h.words, h.ends);
            words.reverse();
            ends.reverse();
            if seen.insert(words.clone()) {
                out.push(Decoded {
                    words,
                    ends,
                    log_score: bound,
                });
            }
            continue;
        }
        let e = h.node;
        for &end in &ending[e] {
            match end {
                Ending::Known(s, i) if spans.known[s][i].id == h.state => {
                    let span = spans.known[s][i];
                    for &(previous, a) in &alpha[s] {
                        let suffix = h.suffix + lm.known(previous, span.id) + span.acoustic;
                        let mut words = h.words.clone();
                        words.push(model.spelling(span.id).to_vec());
                        let mut ends = h.ends.clone();
                        ends.push(e);
                        heap.push(Best::new(
                            a + suffix,
                            Hypothesis {
                                suffix,
                                node: s,
                                state: previous,
                                words,
                                ends,
                                sibling: None,
                            },
                        ));
                    }
                }
                Ending::Unknown(s, _) if h.state == UNKNOWN => {
                    let list = spellings
                        .entry((s, e))
                        .or_insert_with(|| Spellings::new(spans.spelling_queue(s, e)));
                    let Some((word, score)) = list.get(0, &mut spans, lattice) else {
                        continue;
                    };
                    for &(previous, a) in &alpha[s] {
                        let before = h.suffix + lm.unknown(previous);
                        let mut words = h.words.clone();
                        words.push(word.clone());
                        let mut ends = h.ends.clone();
                        ends.push(e);
                        heap.push(Best::new(
                            a + before + score,
                            Hypothesis {
                                suffix: before + score,
                                node: s,
                                state: previous,
                                words,
                                ends,
                                sibling: Some(Sibling {
                                    end: e,
                                    rank: 0,
                                    before,
                                    alpha: a,
                                }),
                            },
                        ));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// The spellings of one unknown span found so far, best first, and the queue that
/// finds more.
struct Spellings {
    queue: SpellingQueue,
    found: Vec<(Vec<u32>, f64)>,
}

impl Spellings {
    fn new(queue: SpellingQueue) -> Self {
        Self {
            queue,
            found: Vec::new(),
        }
    }

    /// The `rank`-th best spelling (0 = the best), if there are that many.
    fn get(
        &mut self,
        rank: usize,
        spans: &mut Spans,
        lattice: &Lattice,
    ) -> Option<(Vec<u32>, f64)> {
        while self.found.len() <= rank {
            let next = spans.next_spelling(&mut self.queue, lattice)?;
            self.found.push(next);
        }
        Some(self.found[rank].clone())
    }
}

/// A partial N-best hypothesis: the words after `node` (last first), entered from
/// state `state` (the word ending at `node`), and their score `suffix`; its bound adds
/// the state's forward Viterbi score.
#[derive(Debug, Clone)]
struct Hypothesis {
    suffix: f64,
    node: usize,
    state: u32,
    words: Vec<Vec<u32>>,
    /// The node each of `words` ends at.
    ends: Vec<usize>,
    /// Set when the last word taken is an unknown spelling of span (node, end).
    sibling: Option<Sibling>,
}

/// Where the next spelling of an unknown span goes: the span's end, the spelling's
/// rank, the suffix score before it and the start state's forward score.
#[derive(Debug, Clone, Copy)]
struct Sibling {
    end: usize,
    rank: usize,
    before: f64,
    alpha: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::{add_utterance, words};
    use crate::math::log_sum_exp;
    use crate::rng::{stream, Channel};
    use crate::speech::{Arc, Syllable};

    fn arc(from: usize, to: usize, s: u8, log_prob: f64) -> Arc {
        Arc {
            from,
            to,
            syllable: Syllable(s),
            log_prob,
        }
    }

    fn lattice() -> Lattice {
        lattice_with(&[])
    }

    /// The test lattice with `extra` arcs.
    fn lattice_with(extra: &[Arc]) -> Lattice {
        let mut arcs = vec![
            arc(0, 1, 0, -0.2),
            arc(0, 1, 1, -1.7),
            arc(1, 2, 0, -0.4),
            arc(1, 2, 2, -1.1),
            arc(2, 3, 1, -0.3),
            arc(2, 3, 2, -2.0),
            arc(0, 2, 3, -2.5),
            arc(1, 3, 1, -0.9),
        ];
        arcs.extend_from_slice(extra);
        Lattice::new(4, arcs).unwrap().normalized()
    }

    fn trained() -> Npylm {
        let mut model = Npylm::new(4, 3, 3);
        let mut rng = stream(11, Channel::Lexicon, 0);
        for (u, l) in [
            (&[0u32, 1, 0, 1, 2][..], &[2usize, 2, 1][..]),
            (&[0, 1, 3], &[2, 1]),
            (&[2, 0, 1], &[1, 2]),
            (&[0, 0, 1], &[3]),
        ] {
            let ids = words(&mut model, u, l);
            add_utterance(&mut model, &ids, &mut rng);
        }
        model.resample_hyperparameters(&mut rng);
        model
    }

    /// Every (path, segmentation): its word sequence and scaled joint log-probability.
    fn enumerate(model: &Npylm, lattice: &Lattice, scales: Scales) -> Vec<(Vec<Vec<u32>>, f64)> {
        let mut paths: Vec<(Vec<u32>, f64)> = Vec::new();
        let mut stack = vec![(0usize, Vec::new(), 0.0)];
        while let Some((node, spelled, score)) = stack.pop() {
            if node == lattice.final_node() {
                paths.push((spelled, score));
                continue;
            }
            for a in lattice.arcs().iter().filter(|a| a.from == node) {
                let mut s = spelled.clone();
                s.push(u32::from(a.syllable.0));
                stack.push((a.to, s, score + a.log_prob));
            }
        }
        let mut out = Vec::new();
        for (syllables, acoustic) in paths {
            for lengths in compositions(syllables.len(), model.max_len()) {
                let mut previous = BOS;
                let mut lm = 0.0;
                let mut seq = Vec::new();
                let mut at = 0;
                for k in lengths {
                    let spelling = &syllables[at..at + k];
                    let id = model.known(spelling).unwrap_or(UNKNOWN);
                    lm += model.prob(&[previous], id, model.base(spelling)).ln();
                    previous = id;
                    seq.push(spelling.to_vec());
                    at += k;
                }
                lm += model.prob(&[previous], EOS, EOS_BASE).ln();
                out.push((seq, scales.acoustic * acoustic + scales.lm * lm));
            }
        }
        out
    }

    fn compositions(n: usize, max: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![Vec::new()];
        }
        (1..=max.min(n))
            .flat_map(|k| {
                compositions(n - k, max).into_iter().map(move |mut rest| {
                    rest.insert(0, k);
                    rest
                })
            })
            .collect()
    }

    /// Whether each word of `d` is spelled by the lattice between the node where the
    /// one before it ends and its own end, the last one ending at the final node.
    fn words_lie_between_their_ends(lattice: &Lattice, d: &Decoded) -> bool {
        let mut from = 0;
        d.words.len() == d.ends.len()
            && d.ends.last() == Some(&lattice.final_node())
            && d.words.iter().zip(&d.ends).all(|(w, &to)| {
                let spelled = to > from && lattice.spelling_log_prob(from, to, w).is_finite();
                from = to;
                spelled
            })
    }

    #[test]
    fn sampled_word_sequences_follow_the_enumerated_posterior() {
        let model = trained();
        let lattice = lattice();
        let scales = Scales {
            lm: 0.8,
            acoustic: 1.3,
        };
        let all = enumerate(&model, &lattice, scales);
        let mut posterior: DetHashMap<Vec<Vec<u32>>, f64> = DetHashMap::default();
        let mut total = f64::NEG_INFINITY;
        for (seq, score) in &all {
            let slot = posterior.entry(seq.clone()).or_insert(f64::NEG_INFINITY);
            *slot = log_sum_exp(*slot, *score);
            total = log_sum_exp(total, *score);
        }
        let mut rng = stream(12, Channel::Lexicon, 1);
        let draws = 60_000;
        let mut counts: DetHashMap<Vec<Vec<u32>>, usize> = DetHashMap::default();
        for _ in 0..draws {
            let d = sample_lattice(&model, &lattice, scales, &mut rng);
            assert!(words_lie_between_their_ends(&lattice, &d), "{d:?}");
            assert!(
                (d.log_score - total).abs() < 1e-9,
                "{} vs {total}",
                d.log_score
            );
            *counts.entry(d.words).or_insert(0) += 1;
        }
        assert!(counts.keys().all(|k| posterior.contains_key(k)));
        for (seq, score) in &posterior {
            let p = (score - total).exp();
            let f = *counts.get(seq).unwrap_or(&0) as f64 / draws as f64;
            let sd = (p * (1.0 - p) / draws as f64).sqrt();
            assert!(
                (f - p).abs() < 5.0 * sd + 2e-4,
                "{seq:?}: sampled {f}, posterior {p}"
            );
        }
    }

    #[test]
    fn viterbi_finds_the_best_enumerated_path_and_segmentation() {
        let model = trained();
        let lattice = lattice();
        for scales in [
            Scales::default(),
            Scales {
                lm: 2.0,
                acoustic: 0.5,
            },
        ] {
            let all = enumerate(&model, &lattice, scales);
            let best = all.iter().map(|a| a.1).fold(f64::NEG_INFINITY, f64::max);
            let d = best_lattice(&model, &lattice, scales);
            assert!(words_lie_between_their_ends(&lattice, &d), "{d:?}");
            assert!((d.log_score - best).abs() < 1e-9);
            let achieved = all
                .iter()
                .filter(|a| a.0 == d.words)
                .map(|a| a.1)
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((achieved - best).abs() < 1e-9, "{:?}", d.words);
        }
    }

    #[test]
    fn nbest_lists_every_word_sequence_in_the_enumerated_order() {
        let model = trained();
        // The second lattice spells `0 1` along two paths (0-1-3 and 0-2-3).
        for (lattice, scales) in [
            (lattice(), Scales::default()),
            (
                lattice(),
                Scales {
                    lm: 2.0,
                    acoustic: 0.5,
                },
            ),
            (lattice_with(&[arc(0, 2, 0, -1.0)]), Scales::default()),
        ] {
            // Each distinct word sequence with its best (path, segmentation) score.
            let mut best: DetHashMap<Vec<Vec<u32>>, f64> = DetHashMap::default();
            let all = enumerate(&model, &lattice, scales);
            for (seq, score) in &all {
                let slot = best.entry(seq.clone()).or_insert(f64::NEG_INFINITY);
                *slot = slot.max(*score);
            }
            let two_paths = vec![vec![0, 1]];
            let spelled_twice = all.iter().filter(|(seq, _)| *seq == two_paths).count();
            assert_eq!(spelled_twice, 1 + usize::from(lattice.arcs().len() > 8));
            let mut expected: Vec<f64> = best.values().copied().collect();
            expected.sort_by(|a, b| b.total_cmp(a));
            let list = nbest_lattice(&model, &lattice, scales, best.len() + 5);
            assert_eq!(list.len(), best.len(), "every sequence, once");
            for (rank, d) in list.iter().enumerate() {
                assert!(words_lie_between_their_ends(&lattice, d), "{d:?}");
                assert!(
                    (d.log_score - expected[rank]).abs() < 1e-9,
                    "rank {rank}: {} vs {}",
                    d.log_score,
                    expected[rank]
                );
                assert!((best[&d.words] - d.log_score).abs() < 1e-9, "{:?}", d.words);
            }
            let top = best_lattice(&model, &lattice, scales);
            assert!((list[0].log_score - top.log_score).abs() < 1e-9);
            assert_eq!(nbest_lattice(&model, &lattice, scales, 3).len(), 3);
        }
    }

    #[test]
    fn a_one_path_lattice_is_text() {
        let model = trained();
        let syllables: Vec<Syllable> = [0u8, 1, 2, 0, 1].iter().map(|&s| Syllable(s)).collect();
        let lattice = Lattice::from_sequence(&syllables).unwrap();
        let all = enumerate(&model, &lattice, Scales::default());
        let total = all
            .iter()
            .fold(f64::NEG_INFINITY, |a, b| log_sum_exp(a, b.1));
        let d = sample_lattice(
            &model,
            &lattice,
            Scales::default(),
            &mut stream(1, Channel::Lexicon, 2),
        );
        assert!((d.log_score - total).abs() < 1e-9);
        assert_eq!(d.words.concat(), vec![0, 1, 2, 0, 1]);
    }
}
