//! Absolute trajectory error: the estimate is aligned to the truth by the rigid SE(2)
//! transform minimising the squared position residuals (Umeyama 1991, without scale),
//! then the RMSE of the residuals is reported.

use crate::math::Pose2;

/// The least-squares rigid transform `T` with `T ⊕ estimate[i] ≈ truth[i]` (positions).
pub fn align(estimate: &[[f64; 2]], truth: &[[f64; 2]]) -> Pose2 {
    let n = estimate.len().min(truth.len()).max(1) as f64;
    let mean = |v: &[[f64; 2]]| {
        let s = v.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
        [s[0] / n, s[1] / n]
    };
    let (pe, pt) = (mean(estimate), mean(truth));
    let (mut sxx, mut sxy, mut syx, mut syy) = (0.0, 0.0, 0.0, 0.0);
    for (e, t) in estimate.iter().zip(truth) {
        let (ex, ey, tx, ty) = (e[0] - pe[0], e[1] - pe[1], t[0] - pt[0], t[1] - pt[1]);
        sxx += ex * tx;
        sxy += ex * ty;
        syx += ey * tx;
        syy += ey * ty;
    }
    let theta = (sxy - syx).atan2(sxx + syy);
    let (s, c) = theta.sin_cos();
    Pose2::new(
        pt[0] - (c * pe[0] - s * pe[1]),
        pt[1] - (s * pe[0] + c * pe[1]),
        theta,
    )
}

/// ATE RMSE (m) of `estimate` against `truth` (same length, paired by index) after
/// [`align`].
pub fn ate_rmse(estimate: &[Pose2], truth: &[Pose2]) -> f64 {
    let e: Vec<[f64; 2]> = estimate.iter().map(|p| [p.x, p.y]).collect();
    let t: Vec<[f64; 2]> = truth.iter().map(|p| [p.x, p.y]).collect();
    let a = align(&e, &t);
    let n = e.len().min(t.len());
    if n == 0 {
        return f64::NAN;
    }
    let sum: f64 = e
        .iter()
        .zip(&t)
        .map(|(p, q)| {
            let m = a.transform_point(*p);
            (m[0] - q[0]).powi(2) + (m[1] - q[1]).powi(2)
        })
        .sum();
    (sum / n as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigidly_moved_trajectory_has_zero_error() {
        let truth: Vec<Pose2> = (0..50)
            .map(|k| Pose2::new(k as f64 * 0.3, (k as f64 * 0.2).sin(), 0.0))
            .collect();
        let motion = Pose2::new(4.0, -2.0, 0.7);
        let moved: Vec<Pose2> = truth.iter().map(|p| motion.compose(p)).collect();
        assert!(ate_rmse(&moved, &truth) < 1e-9);
    }

    #[test]
    fn a_constant_offset_after_alignment_is_removed_but_noise_is_not() {
        let truth = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.0, 0.0),
            Pose2::new(1.0, 1.0, 0.0),
            Pose2::new(0.0, 1.0, 0.0),
        ];
        // Corners pushed outwards by 0.1 along both axes: after centring, an RMSE of 0.1·√2.
        let est = [
            Pose2::new(-0.1, -0.1, 0.0),
            Pose2::new(1.1, -0.1, 0.0),
            Pose2::new(1.1, 1.1, 0.0),
            Pose2::new(-0.1, 1.1, 0.0),
        ];
        assert!((ate_rmse(&est, &truth) - 0.1 * 2f64.sqrt()).abs() < 1e-12);
    }
}
