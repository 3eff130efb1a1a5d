//! Weight normalisation, effective sample size and systematic resampling.

use crate::math::ln_sum_exp;

/// Normalised weights `exp(l_i − log Σ_j exp l_j)` of log-weights `l`.
pub fn normalized_weights(log_weights: &[f64]) -> Vec<f64> {
    let total = ln_sum_exp(log_weights);
    log_weights.iter().map(|l| (l - total).exp()).collect()
}

/// `N_eff = 1 / Σ w_i²` of normalised weights.
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    1.0 / weights.iter().map(|w| w * w).sum::<f64>()
}

/// Systematic resampling (Kitagawa 1996): with one uniform `u ∈ [0, 1)`, draws the
/// particles whose cumulative weight intervals contain `(u + k) / n`, `k = 0 … n − 1`.
/// Particle `i` is drawn `⌊n·W_i − u⌋`-ish times: always `⌊n w_i⌋` or `⌈n w_i⌉`.
pub fn systematic_resample(weights: &[f64], u: f64) -> Vec<usize> {
    let n = weights.len();
    let mut out = Vec::with_capacity(n);
    let mut cumulative = 0.0;
    let mut i = 0;
    for k in 0..n {
        let target = (u + k as f64) / n as f64;
        while i + 1 < n && cumulative + weights[i] <= target {
            cumulative += weights[i];
            i += 1;
        }
        out.push(i);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_particle_is_drawn_floor_or_ceil_of_n_times_its_weight() {
        let w = [0.05, 0.4, 0.0, 0.25, 0.3];
        for k in 0..50 {
            let u = k as f64 / 50.0;
            let draws = systematic_resample(&w, u);
            assert_eq!(draws.len(), 5);
            assert!(draws.windows(2).all(|p| p[0] <= p[1]));
            for (i, &wi) in w.iter().enumerate() {
                let count = draws.iter().filter(|&&d| d == i).count() as f64;
                let expected = 5.0 * wi;
                assert!(
                    count >= expected.floor() - 1e-9 && count <= expected.ceil() + 1e-9,
                    "u {u} particle {i}: {count} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn counts_are_unbiased_over_u() {
        let w = [0.1, 0.27, 0.63];
        let mut counts = [0.0; 3];
        let m = 10_000;
        for k in 0..m {
            for i in systematic_resample(&w, (k as f64 + 0.5) / m as f64) {
                counts[i] += 1.0;
            }
        }
        for i in 0..3 {
            assert!((counts[i] / (m as f64 * 3.0) - w[i]).abs() < 1e-3);
        }
    }

    #[test]
    fn effective_sample_size_limits() {
        assert!((effective_sample_size(&[0.25; 4]) - 4.0).abs() < 1e-12);
        assert!((effective_sample_size(&[1.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        let w = normalized_weights(&[-1000.0, -1000.0]);
        assert!((w[0] - 0.5).abs() < 1e-12);
    }
}
