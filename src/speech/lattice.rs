//! Syllable lattices (the conventions are on [`Lattice`]).

use super::Syllable;
use crate::math::log_sum_exp;
use serde::{Deserialize, Serialize};

/// Most syllables of a test utterance (`ask`'s, a session's): a spoken request of a few
/// seconds has 10 to 30, and the 10-best search of recognition grows faster than the
/// utterance (2000 syllables took it to 24 GB).
pub const MAX_UTTERANCE_SYLLABLES: usize = 256;

/// One arc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Arc {
    /// Source node.
    pub from: usize,
    /// Destination node (greater than `from`).
    pub to: usize,
    /// The syllable heard.
    pub syllable: Syllable,
    /// Natural-log acoustic probability.
    pub log_prob: f64,
}

/// Why a graph is not a usable lattice.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LatticeError {
    /// An arc does not go forward in the node order (the graph may be cyclic).
    #[error("arc {index} goes from node {from} to node {to}: arcs must go forward (is the lattice cyclic?)")]
    NotForward {
        /// Index of the arc.
        index: usize,
        /// Its source.
        from: usize,
        /// Its destination.
        to: usize,
    },
    /// A log-probability is NaN or +∞.
    #[error("arc {index} has log-probability {value}")]
    BadWeight {
        /// Index of the arc.
        index: usize,
        /// The value.
        value: f64,
    },
    /// No path leads from the start to the final node.
    #[error("no path from the start node to the final node")]
    NoPath,
}

/// A syllable lattice: an acyclic graph of syllable arcs with acoustic
/// log-probabilities, one start node (0) and one final node (the last), numbered in
/// topological order.
///
/// Probability convention: an arc's `log_prob` is the natural log of the probability of
/// taking it from its source node; the arcs leaving each non-final node sum to 1, so the
/// lattice is a distribution over its start-to-final paths and a path's score (the sum
/// of its arcs' `log_prob`) is its log-probability. [`Lattice::normalized`] brings any
/// valid lattice to this form without changing the ranking of paths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lattice {
    nodes: usize,
    arcs: Vec<Arc>,
}

impl Lattice {
    /// A lattice of `nodes` nodes (start 0, final `nodes − 1`) from its arcs, which must
    /// go forward. Arcs on no start-to-final path are dropped (and nodes renumbered).
    pub fn new(nodes: usize, mut arcs: Vec<Arc>) -> Result<Self, LatticeError> {
        for (index, a) in arcs.iter().enumerate() {
            if a.to <= a.from || a.to >= nodes {
                return Err(LatticeError::NotForward {
                    index,
                    from: a.from,
                    to: a.to,
                });
            }
            if a.log_prob.is_nan() || a.log_prob == f64::INFINITY {
                return Err(LatticeError::BadWeight {
                    index,
                    value: a.log_prob,
                });
            }
        }
        if nodes == 0 {
            return Err(LatticeError::NoPath);
        }
        arcs.sort_by_key(|a| (a.from, a.to, a.syllable));
        let mut forward = vec![false; nodes];
        forward[0] = true;
        for a in &arcs {
            if forward[a.from] {
                forward[a.to] = true;
            }
        }
        let mut backward = vec![false; nodes];
        backward[nodes - 1] = true;
        for a in arcs.iter().rev() {
            if backward[a.to] {
                backward[a.from] = true;
            }
        }
        if !forward[nodes - 1] || nodes == 1 {
            return Err(LatticeError::NoPath);
        }
        let keep: Vec<bool> = (0..nodes).map(|n| forward[n] && backward[n]).collect();
        let mut renumber = vec![usize::MAX; nodes];
        let mut count = 0;
        for n in 0..nodes {
            if keep[n] {
                renumber[n] = count;
                count += 1;
            }
        }
        let arcs = arcs
            .into_iter()
            .filter(|a| keep[a.from] && keep[a.to])
            .map(|a| Arc {
                from: renumber[a.from],
                to: renumber[a.to],
                ..a
            })
            .collect();
        Ok(Self { nodes: count, arcs })
    }

    /// A one-path lattice spelling `syllables` with probability 1 (plain text).
    pub fn from_sequence(syllables: &[Syllable]) -> Result<Self, LatticeError> {
        let arcs = syllables
            .iter()
            .enumerate()
            .map(|(i, &s)| Arc {
                from: i,
                to: i + 1,
                syllable: s,
                log_prob: 0.0,
            })
            .collect();
        Self::new(syllables.len() + 1, arcs)
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// The final node.
    pub fn final_node(&self) -> usize {
        self.nodes - 1
    }

    /// Arcs, sorted by source node.
    pub fn arcs(&self) -> &[Arc] {
        &self.arcs
    }

    /// The arcs leaving node `n`.
    pub fn arcs_from(&self, n: usize) -> &[Arc] {
        let lo = self.arcs.partition_point(|a| a.from < n);
        let hi = self.arcs.partition_point(|a| a.from <= n);
        &self.arcs[lo..hi]
    }

    /// `ln Σ` of the scores of the paths from node `from` to node `to` that spell exactly
    /// `spelling` (syllable ids, as [`super::syllable_ids`] gives them); −∞ if none does.
    pub fn spelling_log_prob(&self, from: usize, to: usize, spelling: &[u32]) -> f64 {
        self.spelling_ends(from, to, spelling)
            .iter()
            .find(|(n, _)| *n == to)
            .map_or(f64::NEG_INFINITY, |&(_, s)| s)
    }

    /// The nodes up to `limit` that the paths from `from` spelling `spelling` end at,
    /// each with the log probability summed over those paths.
    pub fn spelling_ends(&self, from: usize, limit: usize, spelling: &[u32]) -> Vec<(usize, f64)> {
        // The nodes reached after each prefix of the spelling, with their scores.
        let mut at: Vec<(usize, f64)> = vec![(from, 0.0)];
        for &c in spelling {
            let mut next: Vec<(usize, f64)> = Vec::new();
            for &(node, score) in &at {
                for arc in self.arcs_from(node) {
                    if arc.to > limit || u32::from(arc.syllable.0) != c {
                        continue;
                    }
                    let s = score + arc.log_prob;
                    match next.iter_mut().find(|(n, _)| *n == arc.to) {
                        Some((_, v)) => *v = log_sum_exp(*v, s),
                        None => next.push((arc.to, s)),
                    }
                }
            }
            at = next;
        }
        at
    }

    /// Whether a path between some two nodes spells `spelling` (non-empty): whether a
    /// recognizer restricted to this lattice can hear it as a word at all.
    pub fn contains_spelling(&self, spelling: &[u32]) -> bool {
        let mut at: Vec<usize> = (0..self.nodes).collect();
        for &c in spelling {
            let mut next: Vec<usize> = self
                .arcs
                .iter()
                .filter(|a| u32::from(a.syllable.0) == c && at.binary_search(&a.from).is_ok())
                .map(|a| a.to)
                .collect();
            next.sort_unstable();
            next.dedup();
            at = next;
        }
        !spelling.is_empty() && !at.is_empty()
    }

    /// `β(n)`: log of the summed probability of all paths from `n` to the final node.
    pub fn backward(&self) -> Vec<f64> {
        let mut beta = vec![f64::NEG_INFINITY; self.nodes];
        beta[self.final_node()] = 0.0;
        for a in self.arcs.iter().rev() {
            beta[a.from] = log_sum_exp(beta[a.from], a.log_prob + beta[a.to]);
        }
        beta
    }

    /// `α(n)`: log of the summed probability of all paths from the start to `n`.
    pub fn forward(&self) -> Vec<f64> {
        let mut alpha = vec![f64::NEG_INFINITY; self.nodes];
        alpha[0] = 0.0;
        for a in &self.arcs {
            alpha[a.to] = log_sum_exp(alpha[a.to], alpha[a.from] + a.log_prob);
        }
        alpha
    }

    /// Log of the total probability of all start-to-final paths (0 when normalized).
    pub fn total_log_prob(&self) -> f64 {
        self.backward()[0]
    }

    /// The same lattice with weights pushed towards the start so that each node's
    /// outgoing arcs sum to 1: `log_prob' = log_prob + β(to) − β(from)`. Every path's
    /// score shifts by the same constant `−β(0)`, so rankings are unchanged.
    pub fn normalized(&self) -> Lattice {
        let beta = self.backward();
        let arcs = self
            .arcs
            .iter()
            .map(|a| Arc {
                log_prob: a.log_prob + beta[a.to] - beta[a.from],
                ..*a
            })
            .collect();
        Lattice {
            nodes: self.nodes,
            arcs,
        }
    }

    /// How much the lattice doubts its own best path: the summed posterior probability,
    /// over the best path's arcs, that a path avoids the arc (`1 − α(from)·p·β(to)/β(0)`
    /// each), and the number of those arcs. Zero doubt for a one-path lattice.
    pub fn best_path_doubt(&self) -> (f64, usize) {
        let (alpha, beta) = (self.forward(), self.backward());
        // Viterbi: the best-scoring arc into each node, over the best path to its source.
        let mut into: Vec<(f64, Option<usize>)> = vec![(f64::NEG_INFINITY, None); self.nodes];
        into[0].0 = 0.0;
        for (i, a) in self.arcs.iter().enumerate() {
            let score = into[a.from].0 + a.log_prob;
            if score > into[a.to].0 {
                into[a.to] = (score, Some(i));
            }
        }
        let (mut doubt, mut arcs) = (0.0, 0);
        let mut node = self.final_node();
        while let Some(i) = into[node].1 {
            let a = self.arcs[i];
            let posterior = (alpha[a.from] + a.log_prob + beta[a.to] - beta[0]).exp();
            doubt += (1.0 - posterior).max(0.0);
            arcs += 1;
            node = a.from;
        }
        (doubt, arcs)
    }

    /// The `k` highest-scoring distinct syllable sequences, best first, with scores.
    ///
    /// Exact: at every node only the `k` best distinct prefixes are kept, and a prefix
    /// outside them cannot complete to one of the `k` best sequences (the `k` better
    /// distinct prefixes, completed the same way, would be `k` better distinct sequences).
    pub fn n_best(&self, k: usize) -> Vec<(Vec<Syllable>, f64)> {
        self.n_best_between(0, self.final_node(), k)
    }

    /// The `k` highest-scoring distinct syllable sequences of the paths from node `from`
    /// to node `to`, best first, with scores (exact, as [`Lattice::n_best`]); empty when
    /// no path joins them.
    pub fn n_best_between(&self, from: usize, to: usize, k: usize) -> Vec<(Vec<Syllable>, f64)> {
        let mut best: Vec<Vec<(Vec<Syllable>, f64)>> = vec![Vec::new(); self.nodes];
        best[from].push((Vec::new(), 0.0));
        let inside = self.arcs.partition_point(|a| a.from < from);
        for a in self.arcs[inside..].iter().filter(|a| a.to <= to) {
            let extended: Vec<(Vec<Syllable>, f64)> = best[a.from]
                .iter()
                .map(|(seq, score)| {
                    let mut s = seq.clone();
                    s.push(a.syllable);
                    (s, score + a.log_prob)
                })
                .collect();
            let list = &mut best[a.to];
            for (seq, score) in extended {
                match list.iter_mut().find(|(s, _)| *s == seq) {
                    Some(entry) => entry.1 = entry.1.max(score),
                    None => list.push((seq, score)),
                }
            }
            list.sort_by(|x, y| y.1.total_cmp(&x.1).then_with(|| x.0.cmp(&y.0)));
            list.truncate(k);
        }
        std::mem::take(&mut best[to])
    }

    /// The highest-scoring path's syllables.
    pub fn best_path(&self) -> Vec<Syllable> {
        self.n_best(1)
            .into_iter()
            .next()
            .map(|(s, _)| s)
            .unwrap_or_default()
    }

    /// The least edit distance between `truth` and any path of the lattice.
    pub fn oracle_distance(&self, truth: &[Syllable]) -> usize {
        let n = truth.len();
        // d[node][j]: least edits turning some path prefix ending at node into truth[..j].
        let mut d = vec![vec![usize::MAX; n + 1]; self.nodes];
        d[0] = (0..=n).collect();
        let mut by_from: Vec<Vec<&Arc>> = vec![Vec::new(); self.nodes];
        for a in &self.arcs {
            by_from[a.from].push(a);
        }
        for node in 0..self.nodes {
            // Insertions into truth at this node.
            for j in 1..=n {
                if d[node][j - 1] != usize::MAX {
                    d[node][j] = d[node][j].min(d[node][j - 1] + 1);
                }
            }
            let row = d[node].clone();
            for a in &by_from[node] {
                let target = &mut d[a.to];
                for j in 0..=n {
                    if row[j] == usize::MAX {
                        continue;
                    }
                    target[j] = target[j].min(row[j] + 1); // the arc's syllable is extra
                    if j < n {
                        let cost = usize::from(truth[j] != a.syllable);
                        target[j + 1] = target[j + 1].min(row[j] + cost);
                    }
                }
            }
        }
        d[self.final_node()][n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::parse_romaji;

    fn syl(r: &str) -> Syllable {
        parse_romaji(r).unwrap()[0]
    }

    /// An arc of probability `p`.
    fn arc(from: usize, to: usize, s: &str, p: f64) -> Arc {
        Arc {
            from,
            to,
            syllable: syl(s),
            log_prob: p.ln(),
        }
    }

    /// 0 -ka/ga-> 1 -ki/ko-> 4, 1 -ku-> 2 -ke-> 4, and a dangling 1 -zo-> 3 arc.
    fn small() -> Lattice {
        Lattice::new(
            5,
            vec![
                arc(0, 1, "ka", 0.6),
                arc(0, 1, "ga", 0.4),
                arc(1, 4, "ko", 0.1),
                arc(1, 2, "ku", 0.3),
                arc(2, 4, "ke", 1.0),
                arc(1, 4, "ki", 0.7),
                arc(1, 3, "zo", 0.5),
            ],
        )
        .unwrap()
    }

    /// Two ka arcs (0 → 1, 0 → 2) lead to two ki arcs (→ 3) among others, then to.
    fn two_ka() -> Lattice {
        Lattice::new(
            5,
            vec![
                arc(0, 1, "ka", 0.5),
                arc(0, 2, "ka", 0.5),
                arc(1, 3, "ki", 0.4),
                arc(1, 3, "ku", 0.6),
                arc(2, 3, "ki", 0.2),
                arc(2, 3, "ko", 0.8),
                arc(3, 4, "to", 1.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn spelling_probability_sums_the_paths_that_spell_it() {
        // "kaki" from 0 to 3 is 0.5·0.4 + 0.5·0.2.
        let l = two_ka();
        let ids = |r: &str| crate::speech::syllable_ids(&parse_romaji(r).unwrap());
        let close = |a: f64, b: f64| (a - b.ln()).abs() < 1e-12;
        assert!(close(l.spelling_log_prob(0, 3, &ids("kaki")), 0.3));
        assert!(close(l.spelling_log_prob(0, 4, &ids("kakito")), 0.3));
        assert!(close(l.spelling_log_prob(0, 3, &ids("kaku")), 0.3));
        assert!(close(l.spelling_log_prob(2, 4, &ids("koto")), 0.8));
        assert!(close(l.spelling_log_prob(1, 3, &ids("ki")), 0.4));
        // Spelled, but not between these nodes; or not spelled at all.
        assert_eq!(l.spelling_log_prob(0, 4, &ids("kaki")), f64::NEG_INFINITY);
        assert!(close(l.spelling_log_prob(0, 3, &ids("kako")), 0.4));
        assert_eq!(l.spelling_log_prob(0, 3, &ids("gaki")), f64::NEG_INFINITY);
        assert_eq!(l.arcs_from(1).len(), 2);
        // Somewhere in the lattice, between any two nodes.
        for (word, inside) in [
            ("kaki", true),
            ("kikito", false),
            ("kito", true),
            ("koto", true),
            ("to", true),
            ("kaku", true),
            ("kuko", false),
            ("", false),
        ] {
            assert_eq!(l.contains_spelling(&ids(word)), inside, "{word}");
        }
    }

    #[test]
    fn best_path_doubt_sums_the_posteriors_of_avoiding_its_arcs() {
        // Best path ka·ki; from node 1 the paths weigh 0.1 + 0.3 + 0.7 = 1.1, so ka's
        // posterior is 0.6 and ki's 0.7 / 1.1.
        let (doubt, arcs) = small().best_path_doubt();
        assert_eq!(arcs, 2);
        assert!((doubt - (0.4 + 0.4 / 1.1)).abs() < 1e-12, "{doubt}");
        let one_path = Lattice::from_sequence(&parse_romaji("kakito").unwrap()).unwrap();
        assert_eq!(one_path.best_path_doubt(), (0.0, 3));
    }

    #[test]
    fn dangling_arcs_are_trimmed() {
        let arc = |from, to| Arc {
            from,
            to,
            syllable: syl("a"),
            log_prob: 0.0,
        };
        let l = Lattice::new(4, vec![arc(0, 1), arc(1, 3), arc(0, 2)]).unwrap();
        assert_eq!(l.nodes(), 3);
        assert_eq!(l.arcs().len(), 2);
    }

    #[test]
    fn n_best_matches_enumeration() {
        let l = small();
        let nb = l.n_best(10);
        let names: Vec<String> = nb
            .iter()
            .map(|(s, _)| crate::speech::to_romaji(s))
            .collect();
        // 0.6*0.7=0.42 kaki, 0.4*0.7=0.28 gaki, 0.6*0.3=0.18 kakuke, 0.6*.1 kako .06, ...
        assert_eq!(names, ["kaki", "gaki", "kakuke", "gakuke", "kako", "gako"]);
        for w in nb.windows(2) {
            assert!(w[0].1 >= w[1].1);
        }
        assert!((nb[0].1 - 0.42f64.ln()).abs() < 1e-12);
        assert_eq!(l.best_path(), parse_romaji("kaki").unwrap());
    }

    #[test]
    fn n_best_between_two_nodes_ranks_the_paths_that_join_them() {
        let l = two_ka();
        let between = |from, to, k| -> Vec<(String, f64)> {
            l.n_best_between(from, to, k)
                .into_iter()
                .map(|(s, p)| (crate::speech::to_romaji(&s), p.exp()))
                .collect()
        };
        let close = |got: Vec<(String, f64)>, want: &[(&str, f64)]| {
            assert_eq!(got.len(), want.len(), "{got:?}");
            for ((g, p), (w, q)) in got.iter().zip(want) {
                assert!(g == w && (p - q).abs() < 1e-12, "{got:?}");
            }
        };
        // 0 → 3: kako 0.5·0.8, kaku 0.5·0.6, kaki (the better of its two paths) 0.5·0.4.
        close(between(0, 3, 2), &[("kako", 0.4), ("kaku", 0.3)]);
        close(
            between(0, 3, 5),
            &[("kako", 0.4), ("kaku", 0.3), ("kaki", 0.2)],
        );
        close(between(1, 3, 5), &[("ku", 0.6), ("ki", 0.4)]);
        close(between(2, 4, 5), &[("koto", 0.8), ("kito", 0.2)]);
        assert!(between(1, 2, 5).is_empty());
        assert_eq!(l.n_best_between(0, 4, 3), l.n_best(3));
    }

    #[test]
    fn normalized_lattice_is_a_distribution_with_the_same_ranking() {
        let l = small();
        let n = l.normalized();
        assert!(n.total_log_prob().abs() < 1e-12);
        let mut out = vec![f64::NEG_INFINITY; n.nodes()];
        for a in n.arcs() {
            out[a.from] = log_sum_exp(out[a.from], a.log_prob);
        }
        for (node, &o) in out.iter().enumerate().take(n.nodes() - 1) {
            assert!(o.abs() < 1e-12, "node {node} sums to {}", o.exp());
        }
        let (a, b) = (l.n_best(6), n.n_best(6));
        let shift = l.total_log_prob();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.0, y.0);
            assert!((x.1 - shift - y.1).abs() < 1e-12);
        }
    }

    #[test]
    fn oracle_distance_finds_the_closest_path() {
        let l = small();
        assert_eq!(l.oracle_distance(&parse_romaji("kaki").unwrap()), 0);
        assert_eq!(l.oracle_distance(&parse_romaji("gakuke").unwrap()), 0);
        assert_eq!(l.oracle_distance(&parse_romaji("kake").unwrap()), 1);
        assert_eq!(l.oracle_distance(&parse_romaji("gakukeke").unwrap()), 1);
        assert_eq!(l.oracle_distance(&parse_romaji("zozokaki").unwrap()), 2);
        assert_eq!(l.oracle_distance(&[]), 2);
    }

    #[test]
    fn bad_graphs_are_refused() {
        let arc = |from, to| Arc {
            from,
            to,
            syllable: syl("a"),
            log_prob: 0.0,
        };
        assert!(matches!(
            Lattice::new(3, vec![arc(0, 1), arc(1, 0)]),
            Err(LatticeError::NotForward { .. })
        ));
        assert_eq!(Lattice::new(3, vec![arc(0, 1)]), Err(LatticeError::NoPath));
    }
}
