//! One Chinese restaurant of a Pitman-Yor process: customers seated at tables, each table
//! serving one dish (a symbol), with exact table counts (the Chinese restaurant franchise
//! of Teh 2006).

use crate::det::DetHashMap;
use rand::{Rng, RngExt};

/// The tables of one dish.
#[derive(Debug, Clone, Default, PartialEq)]
struct Dish {
    /// Customers of this dish.
    customers: u32,
    /// Customers at each of its tables.
    tables: Vec<u32>,
}

/// The seating of one restaurant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Restaurant {
    /// Per dish, its tables.
    tables: DetHashMap<u32, Dish>,
    /// Customers in all.
    customers: u32,
    /// Tables in all.
    table_count: u32,
}

impl Restaurant {
    /// Customers in all (`c_u·`).
    pub fn customers(&self) -> u32 {
        self.customers
    }

    /// Tables in all (`t_u·`).
    pub fn tables(&self) -> u32 {
        self.table_count
    }

    /// Customers and tables of dish `w` (`c_uw`, `t_uw`).
    pub fn dish(&self, w: u32) -> (u32, u32) {
        self.tables
            .get(&w)
            .map_or((0, 0), |d| (d.customers, d.tables.len() as u32))
    }

    /// Whether nobody is seated.
    pub fn is_empty(&self) -> bool {
        self.customers == 0
    }

    /// `P(w | u) = (c_uw − d·t_uw + (θ + d·t_u·) · parent) / (θ + c_u·)` (Teh 2006, eq. 4);
    /// `parent` when the restaurant is empty.
    pub fn predictive(&self, w: u32, parent: f64, discount: f64, strength: f64) -> f64 {
        if self.customers == 0 {
            return parent;
        }
        let (cw, tw) = self.dish(w);
        self.predictive_of((cw, tw), parent, discount, strength)
    }

    /// [`Restaurant::predictive`] of every dish at once: `row[i]` for the dish whose
    /// `index` is `i`, given its parent probability `parents[i]` — the same values, bit
    /// for bit, with one pass over the seated dishes instead of a look-up per dish.
    pub fn predictive_row(
        &self,
        parents: &[f64],
        discount: f64,
        strength: f64,
        index: impl Fn(u32) -> Option<usize>,
    ) -> Vec<f64> {
        if self.customers == 0 {
            return parents.to_vec();
        }
        let mut row: Vec<f64> = parents
            .iter()
            .map(|&p| self.predictive_of((0, 0), p, discount, strength))
            .collect();
        for (&w, dish) in &self.tables {
            if let Some(i) = index(w) {
                let seated = (dish.customers, dish.tables.len() as u32);
                row[i] = self.predictive_of(seated, parents[i], discount, strength);
            }
        }
        row
    }

    /// Teh's eq. 4 for a dish of `cw` customers at `tw` tables, in a restaurant that
    /// holds someone.
    #[inline]
    fn predictive_of(
        &self,
        (cw, tw): (u32, u32),
        parent: f64,
        discount: f64,
        strength: f64,
    ) -> f64 {
        let c = f64::from(self.customers);
        let t = f64::from(self.table_count);
        (f64::from(cw) - discount * f64::from(tw) + (strength + discount * t) * parent)
            / (strength + c)
    }

    /// Seats a customer for dish `w`: at table k with weight `max(0, n_k − d)`, at a new
    /// table with weight `(θ + d·t_u·) · parent`. Returns whether a new table was opened
    /// (which sends a customer to the parent restaurant).
    pub fn add<R: Rng + ?Sized>(
        &mut self,
        w: u32,
        parent: f64,
        discount: f64,
        strength: f64,
        rng: &mut R,
    ) -> bool {
        let new_weight = (strength + discount * f64::from(self.table_count)) * parent;
        let dish = self.tables.entry(w).or_default();
        let existing = (f64::from(dish.customers) - discount * dish.tables.len() as f64).max(0.0);
        let mut u = rng.random::<f64>() * (existing + new_weight);
        self.customers += 1;
        dish.customers += 1;
        let tables = &mut dish.tables;
        for n in tables.iter_mut() {
            let weight = (f64::from(*n) - discount).max(0.0);
            if u < weight {
                *n += 1;
                return false;
            }
            u -= weight;
        }
        tables.push(1);
        self.table_count += 1;
        true
    }

    /// Removes a customer of dish `w`, from a table chosen in proportion to its size.
    /// Returns whether its table became empty (which removes a customer from the parent),
    /// or `None` if no customer has dish `w`.
    pub fn remove<R: Rng + ?Sized>(&mut self, w: u32, rng: &mut R) -> Option<bool> {
        let dish = self.tables.get_mut(&w)?;
        let mut u = rng.random_range(0..dish.customers);
        dish.customers -= 1;
        let tables = &mut dish.tables;
        let mut k = 0;
        while u >= tables[k] {
            u -= tables[k];
            k += 1;
        }
        tables[k] -= 1;
        self.customers -= 1;
        let emptied = tables[k] == 0;
        if emptied {
            tables.swap_remove(k);
            self.table_count -= 1;
            if tables.is_empty() {
                self.tables.remove(&w);
            }
        }
        Some(emptied)
    }

    /// The seating as plain data: per dish, in dish order, its tables' sizes.
    pub fn seating(&self) -> Vec<(u32, Vec<u32>)> {
        let mut dishes: Vec<(u32, Vec<u32>)> = self
            .tables
            .iter()
            .map(|(&w, d)| (w, d.tables.clone()))
            .collect();
        dishes.sort_unstable_by_key(|&(w, _)| w);
        dishes
    }

    /// The restaurant seated as `seating` ([`Restaurant::seating`]) says; `Err((i, why))`
    /// for its entry `i` if no restaurant is seated so: a dish out of order or twice, a
    /// dish without tables, an empty table, or more customers than a `u32` counts.
    pub fn seated(seating: &[(u32, Vec<u32>)]) -> Result<Self, (usize, String)> {
        let mut r = Self::default();
        for (i, (w, tables)) in seating.iter().enumerate() {
            if i > 0 && seating[i - 1].0 >= *w {
                return Err((
                    i,
                    format!("dish {w} is not after dish {}", seating[i - 1].0),
                ));
            }
            if tables.is_empty() || tables.contains(&0) {
                return Err((
                    i,
                    format!(
                        "dish {w}: every dish has tables and every table customers, got {tables:?}"
                    ),
                ));
            }
            let too_many = || (i, "more customers than a restaurant counts".to_string());
            let customers = tables
                .iter()
                .try_fold(0u32, |n, &k| n.checked_add(k))
                .ok_or_else(too_many)?;
            r.customers = r.customers.checked_add(customers).ok_or_else(too_many)?;
            r.table_count += tables.len() as u32;
            r.tables.insert(
                *w,
                Dish {
                    customers,
                    tables: tables.clone(),
                },
            );
        }
        Ok(r)
    }

    /// Every table's size, for hyperparameter sampling: dish by dish in dish order (not
    /// the hash map's, which a new standard library may change), so that draws made
    /// per table are reproducible.
    pub fn table_sizes(&self) -> impl Iterator<Item = u32> + '_ {
        let mut dishes: Vec<(&u32, &Dish)> = self.tables.iter().collect();
        dishes.sort_unstable_by_key(|&(w, _)| *w);
        dishes
            .into_iter()
            .flat_map(|(_, d)| d.tables.iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};

    #[test]
    fn a_row_holds_the_bits_of_each_dish_predictive() {
        let mut r = Restaurant::default();
        let mut rng = stream(3, Channel::Lexicon, 0);
        let parents: Vec<f64> = (0..7).map(|w| (f64::from(w) + 1.0) / 28.0).collect();
        let index = |w: u32| (w != 6).then_some(w as usize);
        assert_eq!(r.predictive_row(&parents, 0.4, 1.5, index), parents);
        for w in [0, 0, 1, 3, 0, 3, 4, 6, 4, 4] {
            r.add(w, parents[w as usize], 0.4, 1.5, &mut rng);
        }
        let row = r.predictive_row(&parents, 0.4, 1.5, index);
        for w in 0..6u32 {
            let one = r.predictive(w, parents[w as usize], 0.4, 1.5);
            assert_eq!(row[w as usize].to_bits(), one.to_bits(), "dish {w}");
        }
        // A dish without an index is left out: its slot is the empty-dish value.
        assert_eq!(
            row[6].to_bits(),
            r.predictive(99, parents[6], 0.4, 1.5).to_bits()
        );
    }

    #[test]
    fn predictive_sums_to_one_over_a_finite_base() {
        let mut r = Restaurant::default();
        let mut rng = stream(1, Channel::Lexicon, 0);
        let base = 1.0 / 5.0;
        for w in [0, 0, 1, 3, 0, 3, 4, 4, 4, 4] {
            r.add(w, base, 0.4, 1.5, &mut rng);
        }
        let sum: f64 = (0..5).map(|w| r.predictive(w, base, 0.4, 1.5)).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert_eq!(r.customers(), 10);
    }

    #[test]
    fn adding_then_removing_every_customer_empties_the_restaurant() {
        let mut rng = stream(2, Channel::Lexicon, 0);
        for round in 0..50u32 {
            let mut r = Restaurant::default();
            let dishes: Vec<u32> = (0..40).map(|k| (k * 7 + round) % 5).collect();
            for &w in &dishes {
                r.add(w, 0.2, 0.5, 1.0, &mut rng);
            }
            assert_eq!(r.customers(), 40);
            assert!(r.tables() >= 5 && r.tables() <= 40);
            for &w in dishes.iter().rev() {
                assert!(r.remove(w, &mut rng).is_some());
            }
            assert_eq!(r, Restaurant::default());
            assert_eq!(r.remove(0, &mut rng), None);
        }
    }
}
