//! Clustering agreement for concept and position indices: normalized mutual information
//! with the arithmetic-mean normalisation (scikit-learn's default since 0.22; the
//! SpCoSLAM authors' older scikit-learn used the geometric mean), the adjusted Rand
//! index, and the estimation accuracy rate of the number of clusters.

use crate::det::DetHashMap as HashMap;

/// The contingency table of two labelings and its margins.
struct Contingency {
    n: f64,
    joint: HashMap<(usize, usize), f64>,
    truth: HashMap<usize, f64>,
    estimate: HashMap<usize, f64>,
}

fn counts(truth: &[usize], estimate: &[usize]) -> Contingency {
    let mut c = Contingency {
        n: truth.len().min(estimate.len()) as f64,
        joint: HashMap::default(),
        truth: HashMap::default(),
        estimate: HashMap::default(),
    };
    for (&t, &e) in truth.iter().zip(estimate) {
        *c.joint.entry((t, e)).or_insert(0.0) += 1.0;
        *c.truth.entry(t).or_insert(0.0) += 1.0;
        *c.estimate.entry(e).or_insert(0.0) += 1.0;
    }
    c
}

fn entropy(c: &HashMap<usize, f64>, n: f64) -> f64 {
    -c.values().map(|&x| x / n * (x / n).ln()).sum::<f64>()
}

/// `NMI = I(T; E) / ((H(T) + H(E)) / 2)`; 1 when both labelings have one cluster, 0 when
/// only one of them has (scikit-learn's conventions).
pub fn nmi(truth: &[usize], estimate: &[usize]) -> f64 {
    let Contingency {
        n,
        joint,
        truth: a,
        estimate: b,
    } = counts(truth, estimate);
    let (ha, hb) = (entropy(&a, n), entropy(&b, n));
    if a.len() == 1 && b.len() == 1 {
        return 1.0;
    }
    if ha == 0.0 || hb == 0.0 {
        return 0.0;
    }
    let mi: f64 = joint
        .iter()
        .map(|(&(t, e), &x)| x / n * (x * n / (a[&t] * b[&e])).ln())
        .sum();
    (mi / ((ha + hb) / 2.0)).clamp(0.0, 1.0)
}

/// The adjusted Rand index (Hubert & Arabie 1985); 1 for identical labelings.
pub fn ari(truth: &[usize], estimate: &[usize]) -> f64 {
    let Contingency {
        n,
        joint,
        truth: a,
        estimate: b,
    } = counts(truth, estimate);
    if n < 2.0 {
        // One sample (or none): nothing is split; scikit-learn's limit case.
        return 1.0;
    }
    let pairs = |x: f64| x * (x - 1.0) / 2.0;
    let index: f64 = joint.values().map(|&x| pairs(x)).sum();
    let sa: f64 = a.values().map(|&x| pairs(x)).sum();
    let sb: f64 = b.values().map(|&x| pairs(x)).sum();
    let expected = sa * sb / pairs(n);
    let max = (sa + sb) / 2.0;
    if max == expected {
        return 1.0;
    }
    (index - expected) / (max - expected)
}

/// Estimation accuracy rate of a number of clusters: `max(1 − |n_T − n_E| / n_T, 0)`
/// (the paper prints `min`, a typo).
pub fn ear(true_count: usize, estimated_count: usize) -> f64 {
    if true_count == 0 {
        return 0.0;
    }
    (1.0 - (true_count as f64 - estimated_count as f64).abs() / true_count as f64).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected values from scikit-learn 1.x (normalized_mutual_info_score with its default
    // arithmetic normalisation, adjusted_rand_score), computed independently.
    #[test]
    fn matches_scikit_learn() {
        let (a, b) = ([0, 0, 0, 1, 1, 1, 2, 2, 3], [1, 1, 0, 0, 2, 2, 2, 2, 3]);
        assert!((nmi(&a, &b) - 0.6569251577912937).abs() < 1e-12);
        assert!((ari(&a, &b) - 0.24299065420560748).abs() < 1e-12);
        assert!((nmi(&[0, 0, 1, 1], &[0, 0, 1, 2]) - 0.8).abs() < 1e-12);
        assert!((ari(&[0, 0, 1, 1], &[0, 0, 1, 2]) - 0.5714285714285714).abs() < 1e-12);
        assert_eq!(
            (nmi(&[0, 0, 0], &[1, 1, 1]), ari(&[0, 0, 0], &[1, 1, 1])),
            (1.0, 1.0)
        );
        assert_eq!(
            (nmi(&[0, 1, 2], &[0, 0, 0]), ari(&[0, 1, 2], &[0, 0, 0])),
            (0.0, 0.0)
        );
        // One sample: scikit-learn returns 1.0 for both.
        assert_eq!((nmi(&[4], &[2]), ari(&[4], &[2])), (1.0, 1.0));
    }

    #[test]
    fn relabelling_does_not_change_the_scores() {
        let a = [0, 0, 1, 2, 2, 2, 1];
        let b = [5, 5, 7, 9, 9, 7, 7];
        let b2: Vec<usize> = b.iter().map(|x| 100 - x).collect();
        assert!((nmi(&a, &b) - nmi(&a, &b2)).abs() < 1e-12);
        assert!((ari(&a, &b) - ari(&a, &b2)).abs() < 1e-12);
        assert!((nmi(&a, &a) - 1.0).abs() < 1e-12 && (ari(&a, &a) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ear_is_one_minus_the_relative_count_error() {
        assert_eq!(ear(9, 9), 1.0);
        assert!((ear(9, 12) - (1.0 - 3.0 / 9.0)).abs() < 1e-12);
        assert_eq!(ear(10, 25), 0.0);
    }
}
