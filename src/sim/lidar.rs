//! The simulated laser: rays cast from the true pose (as rapier casts them, `rays`),
//! then Gaussian range noise and dropouts.

use super::rays::Fan;
use super::scene::Scene;
use crate::math::Pose2;
use crate::sensors::LidarConfig;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Normal};

/// Exact ranges (m) from `pose` for every ray of `lidar`: the distance to the first
/// obstacle, or `max_range` where no obstacle lies within it.
pub fn exact_scan(scene: &Scene, pose: &Pose2, lidar: &LidarConfig) -> Vec<f64> {
    scene
        .cast_fan(&fan(pose, lidar), lidar.max_range)
        .into_iter()
        .map(|hit| hit.unwrap_or(lidar.max_range))
        .collect()
}

/// The rays of `lidar` at `pose`: ray `k` at `θ + min_angle + k · increment`.
pub fn fan(pose: &Pose2, lidar: &LidarConfig) -> Fan {
    Fan {
        origin: [pose.x, pose.y],
        first: pose.theta + lidar.min_angle(),
        step: lidar.increment(),
        count: lidar.beams,
        wraps: lidar.fov_deg >= 360.0,
    }
}

/// A scan as the sensor reports it: `exact` with noise of σ = `range_sigma` added to
/// each return (kept within `[0, max_range]`), and each ray lost with probability
/// `dropout` (reads `max_range`, the "no return" value of CARMEN logs).
pub fn noisy_scan<R: Rng + ?Sized>(exact: &[f64], lidar: &LidarConfig, rng: &mut R) -> Vec<f32> {
    let noise = Normal::new(0.0, lidar.range_sigma).ok();
    exact
        .iter()
        .map(|&r| {
            let lost = lidar.dropout > 0.0 && rng.random_bool(lidar.dropout);
            if lost || r >= lidar.max_range {
                return lidar.max_range as f32;
            }
            let e = noise.map_or(0.0, |n| n.sample(rng));
            (r + e).clamp(0.0, lidar.max_range) as f32
        })
        .collect()
}
