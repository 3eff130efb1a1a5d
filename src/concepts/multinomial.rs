//! Word and image-feature likelihoods of a concept (SpCoSLAM eqs. 16–17), in log space:
//! the plug-in posterior-mean multinomial the paper prints, and the exact
//! Dirichlet-multinomial predictive for comparison.

use statrs::function::gamma::ln_gamma;

/// Eq. 16/17 for an existing concept: `Σ_e f_e · ln((n_e + β) / Σ_e' (n_e' + β))`, the
/// observation `f` scored by the concept's posterior-mean multinomial.
pub fn ln_plug_in(counts: &[u32], observation: &[u32], concentration: f64) -> f64 {
    let total: f64 = counts.iter().map(|&n| f64::from(n) + concentration).sum();
    counts
        .iter()
        .zip(observation)
        .filter(|(_, &f)| f > 0)
        .map(|(&n, &f)| f64::from(f) * ((f64::from(n) + concentration) / total).ln())
        .sum()
}

/// Eq. 16/17 for a new concept: `−F · ln E`, the uniform multinomial over `E` dimensions.
pub fn ln_uniform(dimensions: usize, observation: &[u32]) -> f64 {
    let draws = observation.iter().sum::<u32>();
    if draws == 0 {
        // No observation has probability 1, even over no dimensions (not 0 · ln 0).
        return 0.0;
    }
    -f64::from(draws) * (dimensions as f64).ln()
}

/// The exact Dirichlet-multinomial predictive of the *sequence* of `F` draws summarised
/// by `f`: `Γ(A)/Γ(A+F) · Π_e Γ(n_e + β + f_e)/Γ(n_e + β)`, `A = Σ_e (n_e + β)`.
pub fn ln_dirichlet_multinomial(counts: &[u32], observation: &[u32], concentration: f64) -> f64 {
    let a: f64 = counts.iter().map(|&n| f64::from(n) + concentration).sum();
    let f: f64 = observation.iter().map(|&x| f64::from(x)).sum();
    let mut out = ln_gamma(a) - ln_gamma(a + f);
    for (&n, &x) in counts.iter().zip(observation) {
        if x > 0 {
            let b = f64::from(n) + concentration;
            out += ln_gamma(b + f64::from(x)) - ln_gamma(b);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Multinomial coefficient: the number of sequences with these counts.
    fn ln_sequences(f: &[u32]) -> f64 {
        let total: u32 = f.iter().sum();
        ln_gamma(f64::from(total) + 1.0)
            - f.iter().map(|&x| ln_gamma(f64::from(x) + 1.0)).sum::<f64>()
    }

    #[test]
    fn both_sum_to_one_over_every_count_vector() {
        let counts = [3u32, 0, 1];
        let draws = 4u32;
        let (mut plug, mut exact) = (0.0, 0.0);
        for a in 0..=draws {
            for b in 0..=draws - a {
                let f = [a, b, draws - a - b];
                plug += (ln_sequences(&f) + ln_plug_in(&counts, &f, 0.2)).exp();
                exact += (ln_sequences(&f) + ln_dirichlet_multinomial(&counts, &f, 0.2)).exp();
            }
        }
        assert!((plug - 1.0).abs() < 1e-12, "{plug}");
        assert!((exact - 1.0).abs() < 1e-12, "{exact}");
    }

    #[test]
    fn one_draw_agrees_and_a_new_concept_is_uniform() {
        let counts = [5u32, 1, 0, 2];
        let f = [0u32, 0, 1, 0];
        assert!(
            (ln_plug_in(&counts, &f, 0.2) - ln_dirichlet_multinomial(&counts, &f, 0.2)).abs()
                < 1e-12
        );
        assert!((ln_uniform(4, &[2, 0, 1, 0]) + 3.0 * 4f64.ln()).abs() < 1e-12);
        assert_eq!(ln_uniform(0, &[]), 0.0);
        assert_eq!(ln_uniform(3, &[0, 0, 0]), 0.0);
        assert!(
            (ln_plug_in(&[0; 4], &[2, 0, 1, 0], 0.2) - ln_uniform(4, &[2, 0, 1, 0])).abs() < 1e-12
        );
    }
}
