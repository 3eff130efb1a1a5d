//! Building a lattice from nodes placed in time: arcs go from earlier to later nodes,
//! and the nodes are numbered in time order, which is a topological order.

use super::lattice::{Arc, Lattice, LatticeError};
use super::Syllable;

/// A lattice under construction.
#[derive(Debug, Default)]
pub struct LatticeBuilder {
    times: Vec<f64>,
    arcs: Vec<(usize, usize, Syllable, f64)>,
}

impl LatticeBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// A new node at `time`; returns its handle.
    pub fn node(&mut self, time: f64) -> usize {
        self.times.push(time);
        self.times.len() - 1
    }

    /// An arc between two nodes, the later in time being `to`.
    pub fn arc(&mut self, from: usize, to: usize, syllable: Syllable, log_prob: f64) {
        self.arcs.push((from, to, syllable, log_prob));
    }

    /// Arcs spelling `syllables` from `from` to `to` through new nodes spaced evenly in
    /// time between them; `log_prob` goes on the first arc.
    pub fn chain(&mut self, from: usize, to: usize, syllables: &[Syllable], log_prob: f64) {
        let (a, b) = (self.times[from], self.times[to]);
        let n = syllables.len();
        let mut prev = from;
        for (i, &s) in syllables.iter().enumerate() {
            let next = if i + 1 == n {
                to
            } else {
                self.node(a + (b - a) * (i + 1) as f64 / n as f64)
            };
            self.arc(prev, next, s, if i == 0 { log_prob } else { 0.0 });
            prev = next;
        }
    }

    /// The lattice, nodes numbered by time (ties by creation order); `start` and `end`
    /// must be the earliest and latest nodes.
    pub fn build(self) -> Result<Lattice, LatticeError> {
        let mut order: Vec<usize> = (0..self.times.len()).collect();
        order.sort_by(|&x, &y| self.times[x].total_cmp(&self.times[y]).then(x.cmp(&y)));
        let mut number = vec![0; self.times.len()];
        for (k, &n) in order.iter().enumerate() {
            number[n] = k;
        }
        let arcs = self
            .arcs
            .into_iter()
            .map(|(f, t, syllable, log_prob)| Arc {
                from: number[f],
                to: number[t],
                syllable,
                log_prob,
            })
            .collect();
        Lattice::new(self.times.len(), arcs)
    }
}
