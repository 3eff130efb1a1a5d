//! Lattices in OpenFst text format: arc lines `src dst isym osym [cost]` and final-state
//! lines `state [cost]`, with `cost = −ln p` (the log semiring's weight). The source of
//! the first arc line is the start state. Symbols are syllables in romaji or kana; a
//! label of several syllables (a recognizer's word, as in Julius lattices converted for
//! latticelm) becomes a chain of arcs, the cost on the first.

use super::builder::LatticeBuilder;
use super::lattice::{Lattice, LatticeError};
use super::syllabary::{parse_syllables, to_kana};
use crate::io::FileError;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// How syllables are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Script {
    /// `kyu`, `N`, `q`.
    Romaji,
    /// `きゅ`, `ん`, `っ`.
    Kana,
}

/// The lattice in OpenFst text format.
pub fn to_fst_text(lattice: &Lattice, script: Script) -> String {
    let mut out = String::new();
    for a in lattice.arcs() {
        let label = match script {
            Script::Romaji => a.syllable.romaji().to_string(),
            Script::Kana => to_kana(&[a.syllable]),
        };
        let cost = if a.log_prob == 0.0 { 0.0 } else { -a.log_prob };
        let _ = writeln!(out, "{} {} {label} {label} {cost}", a.from, a.to);
    }
    let _ = writeln!(out, "{}", lattice.final_node());
    out
}

/// Parses OpenFst text; `path` names the file in errors.
pub fn parse_fst_text(path: &Path, text: &str) -> Result<Lattice, FileError> {
    let fst = FstLines::parse(path, text)?;
    let lines = text.lines().count().max(1);
    fst.into_lattice(path, lines)
}

/// An arc as written: (source, destination) in state ids of first appearance, its
/// syllables, its cost, and its line.
type RawArc = (usize, usize, Vec<super::Syllable>, f64, usize);

/// The lines of an OpenFst text file, each checked on its own.
struct FstLines {
    /// The state numbers as written, per state id (`u64::MAX` if not a number).
    values: Vec<u64>,
    arcs: Vec<RawArc>,
    /// (state id, cost, line) of each final-state line.
    finals: Vec<(usize, f64, usize)>,
    /// The first arc's source state (OpenFst's start state).
    start: Option<usize>,
}

impl FstLines {
    fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        let mut ids: HashMap<String, usize> = HashMap::new();
        let mut values: Vec<u64> = Vec::new();
        let mut id = |name: &str| {
            let next = ids.len();
            let k = *ids.entry(name.to_string()).or_insert(next);
            if k == values.len() {
                values.push(name.parse().unwrap_or(u64::MAX));
            }
            k
        };
        let (mut arcs, mut finals, mut start) = (Vec::new(), Vec::new(), None);
        for (k, line) in text.lines().enumerate() {
            let number = k + 1;
            let fields: Vec<&str> = line.split_whitespace().collect();
            let bad = |field: &str, message: String| FileError::parse(path, number, field, message);
            let cost = |s: Option<&&str>| -> Result<f64, FileError> {
                match s {
                    None => Ok(0.0),
                    Some(v) => match v.parse::<f64>() {
                        Ok(c) if !c.is_nan() && c != f64::NEG_INFINITY => Ok(c),
                        _ => Err(bad("cost", format!("`{v}` is not a cost"))),
                    },
                }
            };
            match fields.len() {
                0 => continue,
                1 | 2 => {
                    if fields[0].parse::<u64>().is_err() {
                        return Err(bad(
                            "state",
                            format!("`{}` is not a state number", fields[0]),
                        ));
                    }
                    finals.push((id(fields[0]), cost(fields.get(1))?, number));
                }
                4 | 5 => {
                    for (f, name) in [(fields[0], "src"), (fields[1], "dst")] {
                        if f.parse::<u64>().is_err() {
                            return Err(bad(name, format!("`{f}` is not a state number")));
                        }
                    }
                    let from = id(fields[0]);
                    let to = id(fields[1]);
                    start.get_or_insert(from);
                    let label = fields[2];
                    if label == "<eps>" || label == "0" || label == "<epsilon>" {
                        return Err(bad(
                            "isym",
                            "epsilon arcs are not supported in syllable lattices".into(),
                        ));
                    }
                    if fields[3] != label {
                        let message = format!(
                            "`{}` differs from isym `{label}`: a lattice is an acceptor",
                            fields[3]
                        );
                        return Err(bad("osym", message));
                    }
                    let syllables =
                        parse_syllables(label).map_err(|e| bad("isym", e.to_string()))?;
                    arcs.push((from, to, syllables, cost(fields.get(4))?, number));
                }
                n => {
                    return Err(bad(
                        "line",
                        format!("{n} fields; expected 4 or 5 (arc) or 1 or 2 (final state)"),
                    ))
                }
            }
        }
        Ok(FstLines {
            values,
            arcs,
            finals,
            start,
        })
    }

    /// The lattice the lines describe: one start and one final state, acyclic, nodes in
    /// topological order (unreachable states dropped), costs as log-probabilities (a
    /// final state's cost on the arcs into it). `lines` is the file's line count, for
    /// an error about a missing final state.
    fn into_lattice(self, path: &Path, lines: usize) -> Result<Lattice, FileError> {
        let start = self
            .start
            .ok_or_else(|| FileError::parse(path, 1, "arcs", "the lattice has no arcs"))?;
        let (final_state, final_cost) = match self.finals.as_slice() {
            [] => return Err(FileError::parse(path, lines, "final", "no final state")),
            [(s, c, _)] => (*s, *c),
            [_, (_, _, line), ..] => {
                return Err(FileError::parse(
                    path,
                    *line,
                    "final",
                    "more than one final state",
                ))
            }
        };
        let order = topological_order(&self.values, start, &self.arcs)
            .map_err(|line| FileError::parse(path, line, "dst", "the lattice is cyclic"))?;
        // Times: topological rank, the final state last; unreachable states are dropped.
        let mut builder = LatticeBuilder::new();
        let mut node = vec![usize::MAX; self.values.len()];
        for (rank, &st) in order.iter().filter(|&&st| st != final_state).enumerate() {
            node[st] = builder.node(rank as f64);
        }
        node[final_state] = builder.node(order.len() as f64);
        for (from, to, syllables, cost, line) in &self.arcs {
            let (a, b) = (node[*from], node[*to]);
            if a == usize::MAX || b == usize::MAX {
                continue;
            }
            if *from == final_state {
                return Err(FileError::parse(
                    path,
                    *line,
                    "src",
                    "the final state must have no outgoing arcs",
                ));
            }
            let extra = if *to == final_state { final_cost } else { 0.0 };
            builder.chain(a, b, syllables, -(cost + extra));
        }
        builder.build().map_err(|e| match e {
            LatticeError::NoPath => FileError::parse(
                path,
                1,
                "final",
                "no path from the start state to the final state",
            ),
            other => FileError::parse(path, 1, "arcs", other.to_string()),
        })
    }
}

/// States reachable from `start` in topological order, smallest state number first
/// among the ready ones (so a file already in order keeps its numbering);
/// `Err(line)` of an arc on a cycle.
fn topological_order(values: &[u64], start: usize, arcs: &[RawArc]) -> Result<Vec<usize>, usize> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let states = values.len();
    let mut out_arcs: Vec<Vec<usize>> = vec![Vec::new(); states];
    for (from, to, ..) in arcs {
        out_arcs[*from].push(*to);
    }
    let mut reachable = vec![false; states];
    reachable[start] = true;
    let mut stack = vec![start];
    while let Some(s) = stack.pop() {
        for &t in &out_arcs[s] {
            if !reachable[t] {
                reachable[t] = true;
                stack.push(t);
            }
        }
    }
    let mut indegree = vec![0usize; states];
    for (from, to, ..) in arcs {
        if reachable[*from] {
            indegree[*to] += 1;
        }
    }
    let mut ready = BinaryHeap::new();
    if indegree[start] == 0 {
        ready.push(Reverse((values[start], start)));
    }
    let mut order = Vec::new();
    while let Some(Reverse((_, s))) = ready.pop() {
        order.push(s);
        for &t in &out_arcs[s] {
            indegree[t] -= 1;
            if indegree[t] == 0 {
                ready.push(Reverse((values[t], t)));
            }
        }
    }
    let emitted = order.len();
    if emitted < reachable.iter().filter(|&&r| r).count() {
        let mut done = vec![false; states];
        for &s in &order {
            done[s] = true;
        }
        let line = arcs
            .iter()
            .rev()
            .find(|(from, to, ..)| reachable[*from] && !done[*from] && !done[*to])
            .map_or(1, |a| a.4);
        return Err(line);
    }
    Ok(order)
}

/// Reads a lattice file.
pub fn read_fst(path: &Path) -> Result<Lattice, FileError> {
    parse_fst_text(path, &crate::io::read_text(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::{parse_romaji, to_romaji};

    #[test]
    fn round_trips_in_both_scripts() {
        let text = "0 1 ko ko 0.5\n0 1 go go 1.5\n1 2 ko ko\n2\n";
        let l = parse_fst_text(Path::new("t.fst"), text).unwrap();
        for script in [Script::Romaji, Script::Kana] {
            let back = parse_fst_text(Path::new("t.fst"), &to_fst_text(&l, script)).unwrap();
            assert_eq!(back, l);
        }
        assert_eq!(to_romaji(&l.best_path()), "koko");
    }

    #[test]
    fn multi_syllable_labels_become_chains_and_states_are_reordered() {
        // States named out of order; a kana word of three syllables; a final cost.
        let text = "5 9 きゅうけい きゅうけい 0.25\n9 2 じょ じょ 0.5\n5 2 こ こ 3.0\n2 0.125\n";
        let l = parse_fst_text(Path::new("t.fst"), text).unwrap();
        let nb = l.n_best(2);
        assert_eq!(to_romaji(&nb[0].0), "kyuukeijo");
        assert!((nb[0].1 + 0.875).abs() < 1e-12);
        assert_eq!(nb[1].0, parse_romaji("ko").unwrap());
        assert!((nb[1].1 + 3.125).abs() < 1e-12);
        assert_eq!(l.nodes(), 6);
    }

    #[test]
    fn malformed_text_names_its_line() {
        let cases = [
            ("0 1 ka ka\n1 2 xa xa\n2\n", "t.fst:2: isym:"),
            (
                "0 1 ka ka\n1 0 ki ki\n1\n",
                "t.fst:2: dst: the lattice is cyclic",
            ),
            ("0 1 ka ka\n2 3 ki ki\n3\n", "no path from the start state"),
            ("0 1 ka ka abc\n1\n", "t.fst:1: cost:"),
            ("0 1 ka\n1\n", "t.fst:1: line: 3 fields"),
            ("0 1 ka ka\n", "no final state"),
            ("0 1 <eps> <eps>\n1\n", "t.fst:1: isym: epsilon"),
            (
                "0 1 ka ki\n1\n",
                "t.fst:1: osym: `ki` differs from isym `ka`",
            ),
        ];
        for (text, want) in cases {
            let e = parse_fst_text(Path::new("t.fst"), text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "`{e}` should contain `{want}`");
        }
    }
}
