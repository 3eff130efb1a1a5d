//! Lattices in OpenFst text format: arc lines `src dst isym osym [weight]` and
//! final-state lines `state [weight]`, the weight a cost `−ln p` (the log semiring's, as
//! this crate writes them) or a recognizer's log-likelihood `ln p` ([`Weights`]). The
//! source of the first arc line is the start state. Symbols are syllables in romaji or
//! kana; a label of several syllables (a recognizer's word, as in Julius lattices
//! converted for latticelm) becomes a chain of arcs, the weight on the first. Silence and
//! epsilon labels (`<eps>`, `0`, `<s>`, `</s>`, `<sp>`) say nothing: their arcs are
//! removed, each path through them keeping its weight.

use super::builder::LatticeBuilder;
use super::lattice::{Lattice, LatticeError};
use super::syllabary::{parse_syllables, to_kana};
use crate::io::FileError;
use crate::math::log_sum_exp;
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

/// What an arc's or final state's weight is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weights {
    /// A cost, `−ln p` (OpenFst's log semiring; what this crate writes).
    #[default]
    Cost,
    /// A log-likelihood, `ln p` (negative; higher is better), as recognizers print.
    LogLik,
}

impl std::str::FromStr for Weights {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "cost" => Ok(Weights::Cost),
            "loglik" => Ok(Weights::LogLik),
            other => Err(format!("`{other}`: weights are `cost` or `loglik`")),
        }
    }
}

/// What a state number is, as errors say it.
const STATES: &str = " (0 to 2147483647, OpenFst's state ids)";

/// Whether `s` is an OpenFst state id: a 32-bit signed integer, not negative.
fn is_state_number(s: &str) -> bool {
    s.parse::<i32>().is_ok_and(|v| v >= 0)
}

/// Labels that carry no syllable: epsilon and the recognizer's silences.
const SILENT: [&str; 6] = ["<eps>", "<epsilon>", "0", "<s>", "</s>", "<sp>"];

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

/// Parses OpenFst text whose weights are costs; `path` names the file in errors.
pub fn parse_fst_text(path: &Path, text: &str) -> Result<Lattice, FileError> {
    parse_fst_weighted(path, text, Weights::Cost)
}

/// Parses OpenFst text whose weights are `weights`; `path` names the file in errors.
pub fn parse_fst_weighted(path: &Path, text: &str, weights: Weights) -> Result<Lattice, FileError> {
    let fst = FstLines::parse(path, text, weights)?;
    let lines = text.lines().count().max(1);
    fst.without_silences(path)?.into_lattice(path, lines)
}

/// An arc as written: (source, destination) in state ids of first appearance, its
/// syllables (none: a silence), its cost, and its line.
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
    fn parse(path: &Path, text: &str, weights: Weights) -> Result<Self, FileError> {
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
                let Some(v) = s else { return Ok(0.0) };
                match (v.parse::<f64>(), weights) {
                    (Ok(c), Weights::Cost) if c.is_finite() && c >= 0.0 => Ok(c),
                    (Ok(l), Weights::LogLik) if l.is_finite() && l <= 0.0 => Ok(-l),
                    (Ok(c), Weights::Cost) if c < 0.0 => Err(bad(
                        "cost",
                        format!("`{v}` is negative, a probability above 1 (log-likelihoods? read them as such: --weights loglik)"),
                    )),
                    (Ok(l), Weights::LogLik) if l > 0.0 => Err(bad(
                        "weight",
                        format!("`{v}` is positive, a probability above 1 (costs? read them as such: --weights cost)"),
                    )),
                    (_, Weights::Cost) => Err(bad(
                        "cost",
                        format!("`{v}` is not a cost (a finite −ln p)"),
                    )),
                    (_, Weights::LogLik) => Err(bad(
                        "weight",
                        format!("`{v}` is not a log-likelihood (a finite ln p)"),
                    )),
                }
            };
            match fields.len() {
                0 => continue,
                1 | 2 => {
                    if !is_state_number(fields[0]) {
                        return Err(bad(
                            "state",
                            format!("`{}` is not a state number{STATES}", fields[0]),
                        ));
                    }
                    finals.push((id(fields[0]), cost(fields.get(1))?, number));
                }
                4 | 5 => {
                    for (f, name) in [(fields[0], "src"), (fields[1], "dst")] {
                        if !is_state_number(f) {
                            return Err(bad(name, format!("`{f}` is not a state number{STATES}")));
                        }
                    }
                    let from = id(fields[0]);
                    let to = id(fields[1]);
                    start.get_or_insert(from);
                    let label = fields[2];
                    let silent = |l: &str| SILENT.contains(&l);
                    if fields[3] != label && !(silent(label) && silent(fields[3])) {
                        let message = format!(
                            "`{}` differs from isym `{label}`: a lattice is an acceptor",
                            fields[3]
                        );
                        return Err(bad("osym", message));
                    }
                    let syllables = if silent(label) {
                        Vec::new()
                    } else {
                        parse_syllables(label).map_err(|e| bad("isym", e.to_string()))?
                    };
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

    /// The same paths without silent arcs: every arc that a run of silences reaches from
    /// a state also leaves that state, its cost the run's added (the runs' probabilities
    /// summed); an arc into a state from which silences reach the final state also goes
    /// to the final state, so each path keeps its syllables and its probability.
    fn without_silences(mut self, path: &Path) -> Result<Self, FileError> {
        if self.arcs.iter().all(|a| !a.2.is_empty()) {
            return Ok(self);
        }
        if let Some(start) = self.start {
            topological_order(&self.values, start, &self.arcs)
                .map_err(|line| FileError::parse(path, line, "dst", "the lattice is cyclic"))?;
        }
        let states = self.values.len();
        let final_state = self.finals.first().map(|f| f.0);
        // Silent closures, each state's from the closures of the states it reaches.
        let mut silent_out: Vec<Vec<(usize, f64)>> = vec![Vec::new(); states];
        for (from, to, syllables, cost, _) in &self.arcs {
            if syllables.is_empty() {
                silent_out[*from].push((*to, *cost));
            }
        }
        let mut closure: Vec<Option<Vec<(usize, f64)>>> = vec![None; states];
        for s in 0..states {
            closure_of(s, &silent_out, &mut closure, 0);
        }
        let closure: Vec<Vec<(usize, f64)>> =
            closure.into_iter().map(Option::unwrap_or_default).collect();
        let mut spoken_out: Vec<Vec<&RawArc>> = vec![Vec::new(); states];
        for a in self.arcs.iter().filter(|a| !a.2.is_empty()) {
            spoken_out[a.0].push(a);
        }
        let mut arcs = Vec::new();
        for (s, reached) in closure.iter().enumerate() {
            for &(t, to_t) in reached {
                for (_, to, syllables, cost, line) in &spoken_out[t] {
                    arcs.push((s, *to, syllables.clone(), cost + to_t, *line));
                }
            }
        }
        if let Some(f) = final_state {
            let into_final: Vec<RawArc> = arcs
                .iter()
                .filter(|a| a.1 != f)
                .flat_map(|(from, to, syllables, cost, line)| {
                    closure[*to]
                        .iter()
                        .filter(|(t, _)| *t == f)
                        .map(move |(_, c)| (*from, f, syllables.clone(), cost + c, *line))
                })
                .collect();
            arcs.extend(into_final);
        }
        self.arcs = arcs;
        Ok(self)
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

/// The states that silent arcs (`silent_out`, per state its `(target, cost)`) reach from
/// `s`, with the cost of all the ways there (`−ln Σ e^{−cost}`), `s` itself at 0;
/// memoised in `closure`. (The arcs were checked acyclic; `depth` beyond the state count
/// ends the walk all the same.)
fn closure_of(
    s: usize,
    silent_out: &[Vec<(usize, f64)>],
    closure: &mut Vec<Option<Vec<(usize, f64)>>>,
    depth: usize,
) {
    if closure[s].is_some() || depth > silent_out.len() {
        return;
    }
    let mut reached: Vec<(usize, f64)> = vec![(s, 0.0)];
    for &(t, cost) in &silent_out[s] {
        closure_of(t, silent_out, closure, depth + 1);
        for &(u, c) in closure[t].as_deref().unwrap_or(&[]) {
            match reached.iter_mut().find(|(v, _)| *v == u) {
                Some((_, total)) => *total = -log_sum_exp(-*total, -(cost + c)),
                None => reached.push((u, cost + c)),
            }
        }
    }
    closure[s] = Some(reached);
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
        // Left: the states on or after a cycle. Peeling off those that lead nowhere
        // among them leaves the cycles (and what joins them): name the last arc written
        // there, the one that closed a cycle.
        let mut left: Vec<bool> = (0..states).map(|s| reachable[s]).collect();
        for &s in &order {
            left[s] = false;
        }
        loop {
            let leads_on = |s: usize| out_arcs[s].iter().any(|&t| left[t]);
            let dead: Vec<usize> = (0..states).filter(|&s| left[s] && !leads_on(s)).collect();
            if dead.is_empty() {
                break;
            }
            for s in dead {
                left[s] = false;
            }
        }
        let line = arcs
            .iter()
            .filter(|(from, to, ..)| left[*from] && left[*to])
            .map(|a| a.4)
            .max()
            .unwrap_or(1);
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
    use crate::speech::{parse_romaji, syllable_ids, to_romaji};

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

    /// `ln Σ` of the lattice's paths spelling `romaji`, start to end.
    fn spelled(l: &Lattice, romaji: &str) -> f64 {
        let ids = syllable_ids(&parse_romaji(romaji).unwrap());
        l.spelling_log_prob(0, l.final_node(), &ids)
    }

    #[test]
    fn silences_are_removed_and_every_path_keeps_its_probability() {
        // <s> ka (<sp> | ki) ko </s>, with a final weight: the paths `kako` (through the
        // pause) and `kakiko`; `<s>` and `</s>` as a recognizer writes them.
        let text = "0 1 <s> <s> 0.5\n1 2 ka ka 1.0\n2 3 <sp> <sp> 0.25\n2 3 ki ki 2.0\n\
                    3 4 ko ko 0.125\n4 5 </s> </s> 0.0625\n5 0.03125\n";
        let l = parse_fst_text(Path::new("t.fst"), text).unwrap();
        let tail = 0.125 + 0.0625 + 0.03125;
        assert!((spelled(&l, "kako") + (0.5 + 1.0 + 0.25 + tail)).abs() < 1e-12);
        assert!((spelled(&l, "kakiko") + (0.5 + 1.0 + 2.0 + tail)).abs() < 1e-12);
        assert_eq!(l.n_best(5).len(), 2);
        assert!(l.arcs().iter().all(|a| !a.syllable.romaji().is_empty()));
        // Two silent ways from one state to the same place: their probabilities add.
        let twice = "0 1 ka ka\n1 2 <sp> <sp> 1.0\n1 2 <eps> <eps> 2.0\n2 3 ko ko\n3\n";
        let l = parse_fst_text(Path::new("t.fst"), twice).unwrap();
        let want = -log_sum_exp(-1.0, -2.0);
        assert!((spelled(&l, "kako") + want).abs() < 1e-12);
    }

    #[test]
    fn log_likelihood_weights_are_costs_negated() {
        let costs = "0 1 か か 1.5\n0 1 が が 0.25\n1 2 こ こ\n2 0.5\n";
        let logliks = "0 1 か か -1.5\n0 1 が が -0.25\n1 2 こ こ\n2 -0.5\n";
        let a = parse_fst_text(Path::new("c.fst"), costs).unwrap();
        let b = parse_fst_weighted(Path::new("l.fst"), logliks, Weights::LogLik).unwrap();
        assert_eq!(a, b);
        assert!((spelled(&a, "gako") + 0.75).abs() < 1e-12);
        assert_eq!("loglik".parse(), Ok(Weights::LogLik));
        assert!("likelihood".parse::<Weights>().is_err());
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
            ("0 1 ka ka -50\n1\n", "t.fst:1: cost: `-50` is negative"),
            (
                "0 4294967296 ka ka\n4294967296\n",
                "t.fst:1: dst: `4294967296` is not a state number (0 to",
            ),
            ("0 1 ka ka inf\n1\n", "t.fst:1: cost: `inf` is not a cost"),
            (
                "0 1 ka ka 0.5\n1 -0.25\n",
                "t.fst:2: cost: `-0.25` is negative",
            ),
            ("0 1 ka\n1\n", "t.fst:1: line: 3 fields"),
            ("0 1 ka ka\n", "no final state"),
            ("0 1 <eps> <eps>\n1\n", "no path from the start state"),
            (
                "0 1 <sp> <sp>\n1 0 <sp> <sp>\n1 2 ka ka\n2\n",
                "t.fst:2: dst: the lattice is cyclic",
            ),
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
