//! A hierarchical Pitman-Yor language model (Teh 2006): restaurants per context, each
//! context's parent its context shortened by one symbol (the oldest), the empty
//! context's parent a base measure given by the caller. Discount `d_m` and strength
//! `θ_m` per depth, resampled with auxiliary variables (Teh 2006, technical report
//! TRA2/06, appendix C).

use super::restaurant::Restaurant;
use crate::det::DetHashMap;
use rand::{Rng, RngExt};
use rand_distr::{Beta, Distribution, Gamma};

/// Hyperpriors: `d ~ Beta(a, b)`, `θ ~ Gamma(shape, rate)`.
const DISCOUNT_PRIOR: (f64, f64) = (1.0, 1.0);
const STRENGTH_PRIOR: (f64, f64) = (1.0, 1.0);

/// An HPYLM of order `n` (contexts of up to `n − 1` symbols).
#[derive(Debug, Clone)]
pub struct Hpylm {
    order: usize,
    discount: Vec<f64>,
    strength: Vec<f64>,
    restaurants: DetHashMap<Vec<u32>, Restaurant>,
}

impl Hpylm {
    /// An empty model of order `order` (≥ 1), `d = 0.5`, `θ = 1` at every depth.
    pub fn new(order: usize) -> Self {
        let order = order.max(1);
        Self {
            order,
            discount: vec![0.5; order],
            strength: vec![1.0; order],
            restaurants: DetHashMap::default(),
        }
    }

    /// The model's order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Discount of depth `m`.
    pub fn discount(&self, m: usize) -> f64 {
        self.discount[m]
    }

    /// Strength of depth `m`.
    pub fn strength(&self, m: usize) -> f64 {
        self.strength[m]
    }

    /// The last `order − 1` symbols of `history`.
    fn context<'a>(&self, history: &'a [u32]) -> &'a [u32] {
        &history[history.len().saturating_sub(self.order - 1)..]
    }

    /// `P(w | history)` with base probability `base = G0(w)`.
    pub fn prob(&self, history: &[u32], w: u32, base: f64) -> f64 {
        let ctx = self.context(history);
        let mut p = base;
        for m in 0..=ctx.len() {
            match self.restaurants.get(&ctx[ctx.len() - m..]) {
                Some(r) => p = r.predictive(w, p, self.discount[m], self.strength[m]),
                None => break,
            }
        }
        p
    }

    /// The restaurant of context `ctx`, if it holds anyone.
    pub fn restaurant(&self, ctx: &[u32]) -> Option<&Restaurant> {
        self.restaurants.get(ctx)
    }

    /// Every restaurant of contexts of `depth` symbols, with its context.
    pub fn restaurants_at(&self, depth: usize) -> impl Iterator<Item = (&[u32], &Restaurant)> {
        self.restaurants
            .iter()
            .filter(move |(k, _)| k.len() == depth)
            .map(|(k, r)| (k.as_slice(), r))
    }

    /// `P(w | ctx)` at the single level of `ctx`, given its parent's probability.
    #[inline]
    pub fn predictive_at(&self, r: Option<&Restaurant>, depth: usize, w: u32, parent: f64) -> f64 {
        r.map_or(parent, |r| {
            r.predictive(w, parent, self.discount[depth], self.strength[depth])
        })
    }

    /// The probabilities from the base up: `[G0, P(w | ∅), P(w | h₁), …]`.
    fn chain(&self, ctx: &[u32], w: u32, base: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(ctx.len() + 2);
        out.push(base);
        let mut p = base;
        for m in 0..=ctx.len() {
            p = self.restaurants.get(&ctx[ctx.len() - m..]).map_or(p, |r| {
                r.predictive(w, p, self.discount[m], self.strength[m])
            });
            out.push(p);
        }
        out
    }

    /// Adds an observation of `w` after `history`; returns whether it reached the base
    /// (a new table in the empty context: a new draw from G0).
    pub fn add<R: Rng + ?Sized>(
        &mut self,
        history: &[u32],
        w: u32,
        base: f64,
        rng: &mut R,
    ) -> bool {
        let ctx = self.context(history).to_vec();
        let chain = self.chain(&ctx, w, base);
        for m in (0..=ctx.len()).rev() {
            let key = ctx[ctx.len() - m..].to_vec();
            let r = self.restaurants.entry(key).or_default();
            if !r.add(w, chain[m], self.discount[m], self.strength[m], rng) {
                return false;
            }
        }
        true
    }

    /// Removes an observation of `w` after `history`; returns whether a base draw was
    /// removed (a table of the empty context emptied). `None` if `w` was never added there.
    pub fn remove<R: Rng + ?Sized>(
        &mut self,
        history: &[u32],
        w: u32,
        rng: &mut R,
    ) -> Option<bool> {
        let ctx = self.context(history).to_vec();
        for m in (0..=ctx.len()).rev() {
            let key = &ctx[ctx.len() - m..];
            let r = self.restaurants.get_mut(key)?;
            let emptied = r.remove(w, rng)?;
            if r.is_empty() {
                self.restaurants.remove(key);
            }
            if !emptied {
                return Some(false);
            }
        }
        Some(true)
    }

    /// Whether no observation is held.
    pub fn is_empty(&self) -> bool {
        self.restaurants.is_empty()
    }

    /// Resamples `d_m` and `θ_m` of every depth from their posteriors given the seating,
    /// with Teh's auxiliary variables.
    pub fn resample_hyperparameters<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        for m in 0..self.order {
            let (d, theta) = (self.discount[m], self.strength[m]);
            let (mut a, mut b) = DISCOUNT_PRIOR;
            let (mut shape, mut rate) = STRENGTH_PRIOR;
            for (key, r) in &self.restaurants {
                if key.len() != m || r.tables() < 2 {
                    continue;
                }
                let x: f64 = Beta::new(theta + 1.0, f64::from(r.customers()) - 1.0)
                    .map_or(1.0, |dist| dist.sample(rng));
                rate -= x.max(f64::MIN_POSITIVE).ln();
                for i in 1..r.tables() {
                    let y = rng.random_bool((theta / (theta + d * f64::from(i))).clamp(0.0, 1.0));
                    if y {
                        shape += 1.0;
                    } else {
                        a += 1.0;
                    }
                }
                for n in r.table_sizes() {
                    for j in 1..n {
                        let z = rng.random_bool(
                            ((f64::from(j) - 1.0) / (f64::from(j) - d)).clamp(0.0, 1.0),
                        );
                        if !z {
                            b += 1.0;
                        }
                    }
                }
            }
            if let Ok(beta) = Beta::new(a, b) {
                self.discount[m] = beta.sample(rng).clamp(1e-6, 1.0 - 1e-6);
            }
            if let Ok(gamma) = Gamma::new(shape, 1.0 / rate) {
                self.strength[m] = gamma.sample(rng).max(1e-6);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};

    #[test]
    fn predictive_sums_to_one_in_every_context() {
        let mut m = Hpylm::new(3);
        let mut rng = stream(3, Channel::Lexicon, 0);
        let base = 1.0 / 6.0;
        let text = [0u32, 1, 2, 0, 1, 3, 0, 1, 2, 4, 5, 0, 1];
        for i in 0..text.len() {
            m.add(&text[..i], text[i], base, &mut rng);
        }
        m.resample_hyperparameters(&mut rng);
        for h in [&[][..], &[0], &[0, 1], &[1, 2], &[5, 5]] {
            let sum: f64 = (0..6).map(|w| m.prob(h, w, base)).sum();
            assert!((sum - 1.0).abs() < 1e-12, "context {h:?}: {sum}");
        }
    }

    #[test]
    fn adding_then_removing_everything_restores_the_empty_model() {
        let mut m = Hpylm::new(2);
        let mut rng = stream(4, Channel::Lexicon, 0);
        let text: Vec<u32> = (0..200).map(|k| (k * 13 % 7) as u32).collect();
        let mut base_draws = 0i64;
        for i in 0..text.len() {
            base_draws += i64::from(m.add(&text[..i], text[i], 0.1, &mut rng));
        }
        assert!(base_draws >= 7);
        for i in (0..text.len()).rev() {
            base_draws -= i64::from(m.remove(&text[..i], text[i], &mut rng).unwrap());
        }
        assert_eq!(base_draws, 0);
        assert!(m.is_empty());
        assert_eq!(m.prob(&[3], 2, 0.1), 0.1);
    }
}
