//! The odometry's scale, fitted as the filter runs. Wheel odometry reads travel a few
//! per cent long or short, and along a corridor, where the scans cannot fix the travel,
//! the motion samples carry that error into the map. Each particle keeps the
//! least-squares slope of its own travel along the odometry's direction against the
//! odometry's travel; the motion model reads the odometry's travel times `ŝ`, the
//! slopes averaged over the particles by weight. Where the scans do not constrain the
//! travel the particles move `ŝ·ℓ` on average, so such updates leave `ŝ` where it is.

use crate::math::Pose2;

/// One particle's sums for the slope, started from `prior` pseudo-updates of 1 m at
/// scale 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleFit {
    /// `Σ ℓ·a`: odometry travel times the particle's travel along it.
    along: f64,
    /// `Σ ℓ²`.
    squared: f64,
}

impl ScaleFit {
    /// No data yet: `prior` pseudo-updates of 1 m read at scale 1.
    pub fn new(prior: f64) -> Self {
        Self {
            along: prior,
            squared: prior,
        }
    }

    /// The least-squares slope `Σ ℓ·a / Σ ℓ²`.
    pub fn slope(&self) -> f64 {
        if self.squared > 0.0 {
            self.along / self.squared
        } else {
            1.0
        }
    }

    /// Adds one update: the odometry read `odometry` (robot frame), the particle moved
    /// `moved`.
    pub fn add(&mut self, odometry: &Pose2, moved: &Pose2) {
        let length = odometry.translation_norm();
        if length <= 0.0 {
            return;
        }
        let along = (moved.x * odometry.x + moved.y * odometry.y) / length;
        self.along += length * along;
        self.squared += length * length;
    }
}

/// The odometry motion `u` with its travel times `scale`.
pub fn scaled(u: &Pose2, scale: f64) -> Pose2 {
    Pose2 {
        x: u.x * scale,
        y: u.y * scale,
        theta: u.theta,
    }
}

/// `ŝ`: the particles' slopes averaged with their normalised weights `weights`.
pub fn weighted_scale<'a>(fits: impl Iterator<Item = &'a ScaleFit>, weights: &[f64]) -> f64 {
    fits.zip(weights).map(|(f, w)| w * f.slope()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slope_is_the_least_squares_fit_shrunk_to_one_by_the_prior() {
        let mut fit = ScaleFit::new(10.0);
        assert_eq!(fit.slope(), 1.0);
        // Twenty 1 m readings of a robot that moved 0.98 m each, along them.
        for _ in 0..20 {
            fit.add(&Pose2::new(1.0, 0.0, 0.0), &Pose2::new(0.98, 0.05, 0.01));
        }
        // (10 + 20 · 0.98) / (10 + 20)
        assert!((fit.slope() - (10.0 + 19.6) / 30.0).abs() < 1e-12);
        // A reading sideways (1 m along y) counts the move's y part only.
        let mut side = ScaleFit::new(0.0);
        side.add(&Pose2::new(0.0, 2.0, 0.0), &Pose2::new(0.3, 2.2, 0.0));
        assert!((side.slope() - 1.1).abs() < 1e-12);
        // No travel read, nothing learned.
        side.add(&Pose2::new(0.0, 0.0, 0.4), &Pose2::new(0.5, 0.0, 0.4));
        assert!((side.slope() - 1.1).abs() < 1e-12);
    }

    #[test]
    fn the_scale_is_the_weighted_mean_of_the_slopes() {
        let mut a = ScaleFit::new(0.0);
        a.add(&Pose2::new(1.0, 0.0, 0.0), &Pose2::new(1.2, 0.0, 0.0));
        let b = ScaleFit::new(1.0);
        let s = weighted_scale([a, b].iter(), &[0.25, 0.75]);
        assert!((s - (0.25 * 1.2 + 0.75)).abs() < 1e-12);
        let u = scaled(&Pose2::new(1.0, -2.0, 0.3), s);
        assert!((u.x - s).abs() < 1e-12 && (u.y + 2.0 * s).abs() < 1e-12 && u.theta == 0.3);
    }
}
