//! The odometry noise fitted as the filter runs: gmapping's motion model
//! ([`MotionNoise`]) with one variance scale for its translation terms (σx, σy) and one
//! for its rotation term (σθ), each the posterior mean of the filter's own corrections —
//! a particle's move against the odometry, over gmapping's σ, squared, averaged with
//! the particles' weights — after `prior` pseudo-updates at scale 1. gmapping's
//! defaults (0.2 rad of heading noise per metre) let a single update turn by 20–55° on
//! a log whose odometry is much better; the fit narrows the model to what the scans
//! show the odometry to be.

use crate::math::{normalize_angle, MotionNoise, Pose2};

/// The variance scales so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionNoiseFit {
    prior: f64,
    /// Σ of each update's weighted mean of `(z_x² + z_y²) / 2`.
    translation: f64,
    /// Σ of each update's weighted mean of `z_θ²`.
    rotation: f64,
    updates: f64,
}

impl MotionNoiseFit {
    /// No data yet: `prior` pseudo-updates at scale 1.
    pub fn new(prior: f64) -> Self {
        Self {
            prior,
            translation: 0.0,
            rotation: 0.0,
            updates: 0.0,
        }
    }

    /// The variance scales `[translation, rotation]`.
    pub fn scales(&self) -> [f64; 2] {
        let n = self.prior + self.updates;
        if n <= 0.0 {
            return [1.0, 1.0];
        }
        [
            (self.prior + self.translation) / n,
            (self.prior + self.rotation) / n,
        ]
    }

    /// `base` with its translation and rotation coefficients scaled by the square roots
    /// of [`MotionNoiseFit::scales`].
    pub fn noise(&self, base: &MotionNoise) -> MotionNoise {
        let [t, r] = self.scales().map(f64::sqrt);
        MotionNoise {
            srr: base.srr * t,
            str: base.str * t,
            srt: base.srt * r,
            stt: base.stt * r,
        }
    }

    /// Adds one update: the particles moved `moves` (each from its previous pose, in
    /// its frame) with normalised weights `weights`, where the odometry read `u`; the
    /// errors are measured in `base`'s σ at `u`, floored at `min_sigma` (m, rad).
    pub fn add(
        &mut self,
        base: &MotionNoise,
        min_sigma: [f64; 2],
        u: &Pose2,
        moves: &[Pose2],
        weights: &[f64],
    ) {
        let [sx, sy, st] = base.sigmas(u);
        let sigma = [
            sx.max(min_sigma[0]),
            sy.max(min_sigma[0]),
            st.max(min_sigma[1]),
        ];
        let (mut translation, mut rotation) = (0.0, 0.0);
        for (m, w) in moves.iter().zip(weights) {
            let z = [
                (m.x - u.x) / sigma[0],
                (m.y - u.y) / sigma[1],
                normalize_angle(m.theta - u.theta) / sigma[2],
            ];
            translation += w * 0.5 * (z[0] * z[0] + z[1] * z[1]);
            rotation += w * z[2] * z[2];
        }
        self.translation += translation;
        self.rotation += rotation;
        self.updates += 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scales_are_the_mean_squared_normalised_errors_shrunk_by_the_prior() {
        let base = MotionNoise::default();
        let mut fit = MotionNoiseFit::new(10.0);
        assert_eq!(fit.scales(), [1.0, 1.0]);
        let u = Pose2::new(1.0, 0.0, 0.0);
        // σ at u: x 0.1, y 0.03, θ 0.2. Two particles, errors (0.05, 0, 0.1) and (0, 0.03, 0).
        let moves = [Pose2::new(1.05, 0.0, 0.1), Pose2::new(1.0, 0.03, 0.0)];
        for _ in 0..30 {
            fit.add(&base, [0.01, 0.005], &u, &moves, &[0.5, 0.5]);
        }
        let translation = 0.5 * 0.5 * 0.25 + 0.5 * 0.5 * 1.0;
        let rotation = 0.5 * 0.25;
        let [t, r] = fit.scales();
        assert!(
            (t - (10.0 + 30.0 * translation) / 40.0).abs() < 1e-12,
            "{t}"
        );
        assert!((r - (10.0 + 30.0 * rotation) / 40.0).abs() < 1e-12, "{r}");
        let noise = fit.noise(&base);
        assert!((noise.srr - 0.1 * t.sqrt()).abs() < 1e-12);
        assert!((noise.stt - 0.2 * r.sqrt()).abs() < 1e-12);
        assert!((noise.srt - 0.2 * r.sqrt()).abs() < 1e-12);
        assert!((noise.str - 0.1 * t.sqrt()).abs() < 1e-12);
    }
}
