//! `sample_motion_model` and the motion prior `p(x_t | x_{t−1}, u_t)` of the proposal,
//! both from gmapping's odometry noise model ([`MotionNoise`]).

use crate::math::{normalize_angle, MotionNoise, Pose2};
use rand::Rng;

/// `sample_motion_model(u_t, x_{t−1})` (Algorithm 1, line 6): the previous pose moved by a
/// noisy version of the odometry motion `u`.
pub fn sample_motion_model<R: Rng + ?Sized>(
    previous: &Pose2,
    u: &Pose2,
    noise: &MotionNoise,
    rng: &mut R,
) -> Pose2 {
    previous.compose(&noise.sample(u, rng))
}

/// `log p(x | x_{t−1}, u)`: Gaussian on the difference between the motion that takes
/// `previous` to `x` and the odometry motion `u`, per coordinate, with the model's
/// standard deviations floored at `min_sigma` (m, rad).
pub fn motion_log_prior(
    previous: &Pose2,
    u: &Pose2,
    x: &Pose2,
    noise: &MotionNoise,
    min_sigma: [f64; 2],
) -> f64 {
    let [sx, sy, st] = noise.sigmas(u);
    let sigma = [
        sx.max(min_sigma[0]),
        sy.max(min_sigma[0]),
        st.max(min_sigma[1]),
    ];
    let delta = previous.between(x);
    let error = [
        delta.x - u.x,
        delta.y - u.y,
        normalize_angle(delta.theta - u.theta),
    ];
    let half_log_two_pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
    (0..3)
        .map(|k| -0.5 * (error[k] / sigma[k]).powi(2) - sigma[k].ln() - half_log_two_pi)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prior_peaks_at_the_odometry_prediction() {
        let noise = MotionNoise::default();
        let prev = Pose2::new(1.0, 2.0, 0.5);
        let u = Pose2::new(1.0, 0.0, 0.2);
        let at = prev.compose(&u);
        let best = motion_log_prior(&prev, &u, &at, &noise, [0.01, 0.005]);
        for off in [
            Pose2::new(0.05, 0.0, 0.0),
            Pose2::new(0.0, 0.05, 0.0),
            Pose2::new(0.0, 0.0, 0.05),
        ] {
            assert!(motion_log_prior(&prev, &u, &at.compose(&off), &noise, [0.01, 0.005]) < best);
        }
        // At the mean, the density is the product of 1 / (σ √(2π)): σ = (0.12, 0.05, 0.24).
        let want = -(0.12f64 * 0.05 * 0.24).ln() - 1.5 * (2.0 * std::f64::consts::PI).ln();
        assert!((best - want).abs() < 1e-9, "{best} vs {want}");
    }
}
