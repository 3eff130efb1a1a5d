//! The odometry motion-noise model of gmapping (Grisetti et al. 2007), shared by the
//! simulator (to corrupt true motion) and the SLAM filter (`sample_motion_model`).

use super::Pose2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Noise proportional to motion, with gmapping's four coefficients.
///
/// For a relative motion `δ = (Δx, Δy, Δθ)` in the robot frame the error is zero-mean
/// Gaussian, independent per coordinate, with standard deviations
/// - `σx = srr·|Δx| + str·|Δθ| + 0.3·srr·|Δy|`
/// - `σy = srr·|Δy| + str·|Δθ| + 0.3·srr·|Δx|`
/// - `σθ = stt·|Δθ| + srt·√(Δx² + Δy²)`
///
/// (`srr`: translation error per translation, `srt`: rotation error per translation,
/// `str`: translation error per rotation, `stt`: rotation error per rotation; the
/// `0.3·srr` lateral term is gmapping's.) Defaults are the ROS gmapping defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionNoise {
    /// Translation error per metre of translation (m/m).
    pub srr: f64,
    /// Rotation error per metre of translation (rad/m).
    pub srt: f64,
    /// Translation error per radian of rotation (m/rad).
    pub str: f64,
    /// Rotation error per radian of rotation (rad/rad).
    pub stt: f64,
}

impl Default for MotionNoise {
    fn default() -> Self {
        Self {
            srr: 0.1,
            srt: 0.2,
            str: 0.1,
            stt: 0.2,
        }
    }
}

/// The fraction of `srr` that lateral motion adds to the error along the other axis.
const CROSS_TERM: f64 = 0.3;

impl MotionNoise {
    /// The standard deviations `[σx, σy, σθ]` of the error of motion `delta`.
    pub fn sigmas(&self, delta: &Pose2) -> [f64; 3] {
        let (dx, dy, dt) = (delta.x.abs(), delta.y.abs(), delta.theta.abs());
        let cross = CROSS_TERM * self.srr;
        [
            self.srr * dx + self.str * dt + cross * dy,
            self.srr * dy + self.str * dt + cross * dx,
            self.stt * dt + self.srt * delta.translation_norm(),
        ]
    }

    /// Draws a noisy version of the relative motion `delta`.
    pub fn sample<R: Rng + ?Sized>(&self, delta: &Pose2, rng: &mut R) -> Pose2 {
        let [sx, sy, st] = self.sigmas(delta);
        let mut normal = || -> f64 { StandardNormal.sample(rng) };
        Pose2::new(
            delta.x + sx * normal(),
            delta.y + sy * normal(),
            delta.theta + st * normal(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_translation_has_gmapping_sigmas() {
        let n = MotionNoise::default();
        let s = n.sigmas(&Pose2::new(2.0, 0.0, 0.0));
        assert!((s[0] - 0.2).abs() < 1e-12);
        assert!((s[1] - 0.06).abs() < 1e-12);
        assert!((s[2] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn no_motion_no_noise() {
        let n = MotionNoise::default();
        assert_eq!(n.sigmas(&Pose2::default()), [0.0; 3]);
    }
}
