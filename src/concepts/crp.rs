//! The Chinese restaurant process joint prior of the spatial concept `C_t = l` and the
//! position distribution `i_t = k` (SpCoSLAM eqs. 13–15), in log space.

/// Counts the prior depends on.
pub trait ConceptCounts {
    /// `n_t`: data so far.
    fn total(&self) -> u32;
    /// `n_t^(l)`: data of concept `l`.
    fn concept(&self, l: usize) -> u32;
    /// `n_t^(l,k)`: data of concept `l` in position distribution `k`.
    fn concept_position(&self, l: usize, k: usize) -> u32;
}

/// Which of eq. 15's three cases a choice is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// An existing concept with an existing position distribution of it.
    Existing {
        /// Concept.
        l: usize,
        /// Position distribution.
        k: usize,
    },
    /// An existing concept with a new position distribution.
    NewPosition {
        /// Concept.
        l: usize,
    },
    /// A new concept with a new position distribution.
    NewConcept,
}

/// `ln p(i_t = k, C_t = l | i_{1:t−1}, C_{1:t−1}, α, γ)` (eq. 15):
/// `n^(l,k)/(n^(l)+γ) · n^(l)/(n+α)`, `γ/(n^(l)+γ) · n^(l)/(n+α)`, or `α/(n+α)`.
pub fn ln_prior(counts: &impl ConceptCounts, choice: Choice, alpha: f64, gamma: f64) -> f64 {
    let n = f64::from(counts.total());
    match choice {
        Choice::Existing { l, k } => {
            let (nl, nlk) = (
                f64::from(counts.concept(l)),
                f64::from(counts.concept_position(l, k)),
            );
            (nlk / (nl + gamma)).ln() + (nl / (n + alpha)).ln()
        }
        Choice::NewPosition { l } => {
            let nl = f64::from(counts.concept(l));
            (gamma / (nl + gamma)).ln() + (nl / (n + alpha)).ln()
        }
        Choice::NewConcept => (alpha / (n + alpha)).ln(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Table(Vec<Vec<u32>>);

    impl ConceptCounts for Table {
        fn total(&self) -> u32 {
            self.0.iter().flatten().sum()
        }
        fn concept(&self, l: usize) -> u32 {
            self.0[l].iter().sum()
        }
        fn concept_position(&self, l: usize, k: usize) -> u32 {
            self.0[l][k]
        }
    }

    #[test]
    fn the_three_cases_sum_to_one() {
        // Concept 0 uses positions 0 and 2, concept 1 uses position 1.
        let t = Table(vec![vec![3, 0, 2], vec![0, 4, 0]]);
        let (alpha, gamma) = (20.0, 10.0);
        let mut total = ln_prior(&t, Choice::NewConcept, alpha, gamma).exp();
        for l in 0..2 {
            total += ln_prior(&t, Choice::NewPosition { l }, alpha, gamma).exp();
            for k in 0..3 {
                if t.0[l][k] > 0 {
                    total += ln_prior(&t, Choice::Existing { l, k }, alpha, gamma).exp();
                }
            }
        }
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        // Hand-computed: existing (0, 0): 3/(5+10) · 5/(9+20).
        let p = ln_prior(&t, Choice::Existing { l: 0, k: 0 }, alpha, gamma).exp();
        assert!((p - 3.0 / 15.0 * 5.0 / 29.0).abs() < 1e-15);
    }
}
