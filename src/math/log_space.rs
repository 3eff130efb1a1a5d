//! Sums of probabilities held as logarithms.

/// `ln(eᵃ + eᵇ)`, stable: the larger term is factored out, so neither exponential
/// overflows, and −∞ (probability zero) leaves the other term exactly. One exponential:
/// the larger term's is `e⁰ = 1` (exactly, as `exp` would return it). A NaN gives NaN.
#[inline]
pub fn log_sum_exp(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY {
        return b;
    }
    if b == f64::NEG_INFINITY {
        return a;
    }
    let (high, low) = if a >= b { (a, b) } else { (b, a) };
    high + (1.0 + (low - high).exp()).ln()
}

/// `ln Σᵢ exp(xᵢ)`, stable: the largest term factored out, one exponential per term and
/// one logarithm in all. No terms, or all −∞ (probability zero), give −∞; a +∞ term
/// gives +∞. Summed in the order given: a caller whose terms come in an order that is
/// not reproducible (a hash map's) sorts them first.
pub fn ln_sum_exp(terms: &[f64]) -> f64 {
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top.is_infinite() {
        return top;
    }
    top + terms.iter().map(|&x| (x - top).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_many_probabilities_and_agrees_with_the_pairwise_sum() {
        let p = [0.1, 0.25, 0.05, 0.6];
        let logs: Vec<f64> = p.iter().map(|x: &f64| x.ln()).collect();
        assert!(
            ln_sum_exp(&logs).abs() < 1e-15,
            "probabilities summing to one"
        );
        let pairwise = logs
            .iter()
            .fold(f64::NEG_INFINITY, |a, &b| log_sum_exp(a, b));
        assert!((ln_sum_exp(&logs) - pairwise).abs() < 1e-15);
        assert!((ln_sum_exp(&[-1000.0, -1000.0, -1000.0]) - (-1000.0 + 3f64.ln())).abs() < 1e-12);
        assert!((ln_sum_exp(&[800.0, 800.0]) - (800.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(ln_sum_exp(&[]), f64::NEG_INFINITY);
        assert_eq!(ln_sum_exp(&[f64::NEG_INFINITY; 3]), f64::NEG_INFINITY);
        assert_eq!(ln_sum_exp(&[f64::NEG_INFINITY, -2.0]), -2.0);
        assert_eq!(ln_sum_exp(&[f64::INFINITY, 1.0]), f64::INFINITY);
    }

    #[test]
    fn sums_probabilities_without_overflow_and_keeps_zero_neutral() {
        assert!((log_sum_exp(0.2f64.ln(), 0.3f64.ln()) - 0.5f64.ln()).abs() < 1e-15);
        assert!((log_sum_exp(1000.0, 1000.0) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp(f64::NEG_INFINITY, -3.5), -3.5);
        assert_eq!(log_sum_exp(-3.5, f64::NEG_INFINITY), -3.5);
        assert_eq!(
            log_sum_exp(f64::NEG_INFINITY, f64::NEG_INFINITY),
            f64::NEG_INFINITY
        );
    }

    #[test]
    fn one_exponential_gives_the_bits_of_both_exponentials() {
        // The textbook form, both terms shifted by the maximum: its result to the bit.
        let both = |a: f64, b: f64| {
            let m = a.max(b);
            m + ((a - m).exp() + (b - m).exp()).ln()
        };
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let a = -((x >> 11) as f64 / (1u64 << 53) as f64) * 60.0;
            let b = a - ((x & 0xffff) as f64 / 4096.0);
            for (p, q) in [(a, b), (b, a), (a, a)] {
                assert_eq!(log_sum_exp(p, q).to_bits(), both(p, q).to_bits(), "{p} {q}");
            }
        }
        assert!(log_sum_exp(f64::NAN, 1.0).is_nan() && log_sum_exp(1.0, f64::NAN).is_nan());
    }
}
