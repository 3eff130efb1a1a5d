//! A hierarchical Pitman-Yor language model (Teh 2006): restaurants per context, each
//! context's parent its context shortened by one symbol (the oldest), the empty
//! context's parent a base measure given by the caller. Discount `d_m` and strength
//! `θ_m` per depth, resampled with auxiliary variables (Teh 2006, technical report
//! TRA2/06, appendix C).

use super::restaurant::Restaurant;
use super::saved::{SavedHpylm, SavedModelError, SavedRestaurant};
use crate::det::DetHashMap;
use rand::{Rng, RngExt};
use rand_distr::{Beta, Distribution, Gamma};

/// Hyperpriors: `d ~ Beta(a, b)`, `θ ~ Gamma(shape, rate)`.
const DISCOUNT_PRIOR: (f64, f64) = (1.0, 1.0);
const STRENGTH_PRIOR: (f64, f64) = (1.0, 1.0);

/// The highest order a model can have: the spelling model's trigram.
pub const MAX_ORDER: usize = 3;

/// A context of at most `MAX_ORDER − 1` symbols, held inline and zero-padded: a key
/// hashed and compared as a few words, where a `Vec<u32>` key cost a slice hash and a
/// `memcmp` call per look-up (7 % of a default run, in the lattice walk's word
/// probabilities).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Context {
    len: usize,
    symbols: [u32; MAX_ORDER - 1],
}

impl Context {
    /// The context `symbols` (at most `MAX_ORDER − 1` of them, as [`Hpylm::context`]
    /// cuts a history).
    fn of(symbols: &[u32]) -> Self {
        let mut inline = [0; MAX_ORDER - 1];
        inline[..symbols.len()].copy_from_slice(symbols);
        Self {
            len: symbols.len(),
            symbols: inline,
        }
    }

    fn as_slice(&self) -> &[u32] {
        &self.symbols[..self.len]
    }
}

/// An HPYLM of order `n` (contexts of up to `n − 1` symbols).
#[derive(Debug, Clone)]
pub struct Hpylm {
    order: usize,
    discount: Vec<f64>,
    strength: Vec<f64>,
    restaurants: DetHashMap<Context, Restaurant>,
}

impl Hpylm {
    /// An empty model of order `order` (clamped to 1..=[`MAX_ORDER`]), `d = 0.5`,
    /// `θ = 1` at every depth.
    pub fn new(order: usize) -> Self {
        let order = order.clamp(1, MAX_ORDER);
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
            match self.restaurants.get(&Context::of(&ctx[ctx.len() - m..])) {
                Some(r) => p = r.predictive(w, p, self.discount[m], self.strength[m]),
                None => break,
            }
        }
        p
    }

    /// The restaurant of context `ctx`, if it holds anyone.
    pub fn restaurant(&self, ctx: &[u32]) -> Option<&Restaurant> {
        if ctx.len() >= self.order {
            return None;
        }
        self.restaurants.get(&Context::of(ctx))
    }

    /// Every restaurant of contexts of `depth` symbols, with its context.
    pub fn restaurants_at(&self, depth: usize) -> impl Iterator<Item = (&[u32], &Restaurant)> {
        self.restaurants
            .iter()
            .filter(move |(k, _)| k.len == depth)
            .map(|(k, r)| (k.as_slice(), r))
    }

    /// `P(w | ctx)` at the single level of `ctx`, given its parent's probability.
    #[inline]
    pub fn predictive_at(&self, r: Option<&Restaurant>, depth: usize, w: u32, parent: f64) -> f64 {
        r.map_or(parent, |r| {
            r.predictive(w, parent, self.discount[depth], self.strength[depth])
        })
    }

    /// [`Hpylm::predictive_at`] of every outcome at once (see
    /// [`Restaurant::predictive_row`]).
    pub fn predictive_row_at(
        &self,
        r: Option<&Restaurant>,
        depth: usize,
        parents: &[f64],
        index: impl Fn(u32) -> Option<usize>,
    ) -> Vec<f64> {
        r.map_or_else(
            || parents.to_vec(),
            |r| r.predictive_row(parents, self.discount[depth], self.strength[depth], index),
        )
    }

    /// The probabilities from the base up: `[G0, P(w | ∅), P(w | h₁), …]`.
    fn chain(&self, ctx: &[u32], w: u32, base: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(ctx.len() + 2);
        out.push(base);
        let mut p = base;
        for m in 0..=ctx.len() {
            p = self
                .restaurants
                .get(&Context::of(&ctx[ctx.len() - m..]))
                .map_or(p, |r| {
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
        let ctx = self.context(history);
        let chain = self.chain(ctx, w, base);
        for m in (0..=ctx.len()).rev() {
            let key = Context::of(&ctx[ctx.len() - m..]);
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
        let ctx = self.context(history);
        for m in (0..=ctx.len()).rev() {
            let key = Context::of(&ctx[ctx.len() - m..]);
            let r = self.restaurants.get_mut(&key)?;
            let emptied = r.remove(w, rng)?;
            if r.is_empty() {
                self.restaurants.remove(&key);
            }
            if !emptied {
                return Some(false);
            }
        }
        Some(true)
    }

    /// The model as plain data, restaurants in context order.
    pub fn saved(&self) -> SavedHpylm {
        let mut restaurants: Vec<SavedRestaurant> = self
            .restaurants
            .iter()
            .map(|(ctx, r)| SavedRestaurant {
                context: ctx.as_slice().to_vec(),
                dishes: r.seating(),
            })
            .collect();
        restaurants.sort_unstable_by(|a, b| a.context.cmp(&b.context));
        SavedHpylm {
            order: self.order,
            discount: self.discount.clone(),
            strength: self.strength.clone(),
            restaurants,
        }
    }

    /// The model `saved` describes, over dishes and context symbols below `symbols`,
    /// of an order in `orders`; checked as a learner leaves one: hyperparameters in
    /// range (`0 ≤ d < 1`, `θ > −d`), contexts shorter than the order, in order and each
    /// once, and no restaurant with more tables of a dish than its parent context has
    /// customers of it (each table sends one customer to the parent).
    pub fn restored(
        saved: &SavedHpylm,
        symbols: u32,
        orders: std::ops::RangeInclusive<usize>,
    ) -> Result<Self, SavedModelError> {
        let order = saved.order;
        if !orders.contains(&order) || order > MAX_ORDER {
            let message = format!("{order}: must be {} to {}", orders.start(), orders.end());
            return Err(SavedModelError::new("order", message));
        }
        for (name, values) in [("discount", &saved.discount), ("strength", &saved.strength)] {
            if values.len() != order {
                let message = format!("{} values for a model of order {order}", values.len());
                return Err(SavedModelError::new(name, message));
            }
        }
        for (m, (&d, &theta)) in saved.discount.iter().zip(&saved.strength).enumerate() {
            if !(0.0..1.0).contains(&d) {
                let message = format!("{d}: must be in [0, 1)");
                return Err(SavedModelError::new(format!("discount[{m}]"), message));
            }
            if !(theta.is_finite() && theta > -d) {
                let message = format!("{theta}: must be finite and above −discount ({})", -d);
                return Err(SavedModelError::new(format!("strength[{m}]"), message));
            }
        }
        let mut restaurants: DetHashMap<Context, Restaurant> = DetHashMap::default();
        for (i, r) in saved.restaurants.iter().enumerate() {
            let field = |part: String| format!("restaurants[{i}]{part}");
            let invalid =
                |part: String, message: String| SavedModelError::new(field(part), message);
            let ctx = &r.context;
            if ctx.len() >= order || ctx.iter().any(|&c| c >= symbols) {
                let message = format!(
                    "{ctx:?}: contexts have fewer than {order} symbols, each below {symbols}"
                );
                return Err(invalid(".context".into(), message));
            }
            if i > 0 && saved.restaurants[i - 1].context >= *ctx {
                let message = format!(
                    "{ctx:?} is not after {:?}",
                    saved.restaurants[i - 1].context
                );
                return Err(invalid(".context".into(), message));
            }
            if let Some((j, (w, _))) = r
                .dishes
                .iter()
                .enumerate()
                .find(|(_, (w, _))| *w >= symbols)
            {
                return Err(invalid(
                    format!(".dishes[{j}]"),
                    format!("dish {w}: dishes are below {symbols}"),
                ));
            }
            let seated = Restaurant::seated(&r.dishes)
                .map_err(|(j, message)| invalid(format!(".dishes[{j}]"), message))?;
            restaurants.insert(Context::of(ctx), seated);
        }
        // Customers each parent context receives of each dish: its children's tables.
        let mut sent: DetHashMap<(&[u32], u32), u32> = DetHashMap::default();
        for r in saved.restaurants.iter().filter(|r| !r.context.is_empty()) {
            for (w, tables) in &r.dishes {
                let n = sent.entry((&r.context[1..], *w)).or_default();
                *n = n.saturating_add(tables.len() as u32);
            }
        }
        for (i, r) in saved.restaurants.iter().enumerate() {
            let Some(parent_ctx) = r.context.get(1..) else {
                continue;
            };
            let parent = restaurants.get(&Context::of(parent_ctx));
            for (j, (w, tables)) in r.dishes.iter().enumerate() {
                let held = parent.map_or(0, |p| p.dish(*w).0);
                let all = sent[&(parent_ctx, *w)];
                if all > held {
                    let message = format!(
                        "dish {w}: {} tables here, {all} in all contexts of parent {parent_ctx:?}, whose restaurant has {held} customers of it",
                        tables.len()
                    );
                    return Err(SavedModelError::new(
                        format!("restaurants[{i}].dishes[{j}]"),
                        message,
                    ));
                }
            }
        }
        Ok(Self {
            order,
            discount: saved.discount.clone(),
            strength: saved.strength.clone(),
            restaurants,
        })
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
            // Restaurants in context order, not the map's: the draws must not depend on
            // the hash table's layout, which a new standard library may change.
            let mut busy: Vec<(&[u32], &Restaurant)> = self
                .restaurants
                .iter()
                .filter(|(key, r)| key.len == m && r.customers() >= 2)
                .map(|(key, r)| (key.as_slice(), r))
                .collect();
            busy.sort_unstable_by(|a, b| a.0.cmp(b.0));
            // A restaurant of one customer has no auxiliary variable; one of a single
            // table still has x (and z), only no y.
            for (_, r) in busy {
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

    /// `ln p(d, θ | seating)` of one depth, up to a constant: the hyperpriors times, per
    /// restaurant, `Γ(θ+1)/Γ(θ+c) · Π_{i<t} (θ + d·i) · Π_tables Γ(n_k − d)/Γ(1 − d)`.
    fn log_posterior(seatings: &[(u32, Vec<u32>)], d: f64, theta: f64) -> f64 {
        use statrs::function::gamma::ln_gamma;
        let (a, b) = DISCOUNT_PRIOR;
        let (shape, rate) = STRENGTH_PRIOR;
        let mut l = (a - 1.0) * d.ln() + (b - 1.0) * (1.0 - d).ln() + (shape - 1.0) * theta.ln()
            - rate * theta;
        for (c, tables) in seatings {
            l += ln_gamma(theta + 1.0) - ln_gamma(theta + f64::from(*c));
            l += (1..tables.len())
                .map(|i| (theta + d * i as f64).ln())
                .sum::<f64>();
            l += tables
                .iter()
                .map(|&n| ln_gamma(f64::from(n) - d) - ln_gamma(1.0 - d))
                .sum::<f64>();
        }
        l
    }

    #[test]
    fn hyperparameter_draws_follow_the_exact_posterior() {
        // A bigram model whose contexts hold from one to many customers, some at a single
        // table; the seating stays fixed while (d, θ) are redrawn.
        let mut m = Hpylm::new(2);
        let mut rng = stream(5, Channel::Lexicon, 0);
        let mut text: Vec<u32> = (0..120u32).map(|k| (k * k + 3 * k) % 9).collect();
        text.extend([7, 7, 7, 7, 5, 6, 5, 6, 5, 6, 5, 6]);
        for i in 0..text.len() {
            m.add(&text[..i], text[i], 1.0 / 9.0, &mut rng);
        }
        let seatings: Vec<(u32, Vec<u32>)> = m
            .restaurants_at(1)
            .map(|(_, r)| (r.customers(), r.table_sizes().collect()))
            .collect();
        assert!(
            seatings.iter().any(|(c, t)| *c >= 2 && t.len() == 1),
            "the test needs a restaurant of one table and several customers"
        );
        // Posterior means of d and θ at depth 1 by quadrature on a fine grid.
        let (nd, nt, theta_max) = (400, 1200, 40.0);
        let mut cells = Vec::with_capacity(nd * nt);
        for i in 0..nd {
            for j in 0..nt {
                let d = (i as f64 + 0.5) / nd as f64;
                let theta = (j as f64 + 0.5) * theta_max / nt as f64;
                cells.push((d, theta, log_posterior(&seatings, d, theta)));
            }
        }
        let top = cells.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max);
        let (mut z, mut mean_d, mut mean_theta) = (0.0, 0.0, 0.0);
        for &(d, theta, l) in &cells {
            let w = (l - top).exp();
            z += w;
            mean_d += w * d;
            mean_theta += w * theta;
        }
        let (exact_d, exact_theta) = (mean_d / z, mean_theta / z);
        // The auxiliary-variable Gibbs chain.
        let draws = 40_000;
        let (mut sum_d, mut sum_theta) = (0.0, 0.0);
        for k in 0..draws + 1000 {
            m.resample_hyperparameters(&mut rng);
            if k >= 1000 {
                sum_d += m.discount(1);
                sum_theta += m.strength(1);
            }
        }
        let (chain_d, chain_theta) = (sum_d / draws as f64, sum_theta / draws as f64);
        assert!(
            (chain_d - exact_d).abs() < 0.02,
            "d: chain {chain_d:.4}, exact {exact_d:.4}"
        );
        assert!(
            (chain_theta - exact_theta).abs() < 0.05 * exact_theta,
            "θ: chain {chain_theta:.4}, exact {exact_theta:.4}"
        );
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

    #[test]
    fn a_context_is_found_by_its_symbols_and_none_beyond_the_order() {
        let mut m = Hpylm::new(3);
        let mut rng = stream(6, Channel::Lexicon, 0);
        m.add(&[9, 4, 1], 2, 0.1, &mut rng);
        // The history's last two symbols are the context; shorter ones are its parents.
        for ctx in [&[4, 1][..], &[1], &[]] {
            let r = m
                .restaurant(ctx)
                .expect("every level of the chain is seated");
            assert_eq!(r.customers(), 1, "{ctx:?}");
        }
        assert!(m.restaurant(&[0, 1]).is_none());
        assert!(m.restaurant(&[9, 4, 1]).is_none());
        assert_eq!(Hpylm::new(7).order(), MAX_ORDER);
    }
}
