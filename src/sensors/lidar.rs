//! The laser range finder: its configuration and its rays' geometry.

use crate::config::{ConfigError, SourceFile};
use serde::{Deserialize, Serialize};

/// Geometry of a laser's rays, as the SLAM filter and CARMEN logs describe it (a log's
/// FLASER messages do not carry it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserGeometry {
    /// Angle of the first ray relative to the robot's heading (rad).
    pub start_angle: f64,
    /// Angle between consecutive rays (rad).
    pub increment: f64,
    /// Maximum range (m); readings at or above it are "no return".
    pub max_range: f64,
}

/// A planar laser range finder mounted at the robot's centre, facing forward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    /// Rays per scan.
    pub beams: usize,
    /// Field of view (degrees, at most 360). Below 360 the first and last rays lie on its
    /// edges (361 beams over 180° is 0.5° spacing); at 360 they are spaced 360°/beams.
    pub fov_deg: f64,
    /// Maximum range (m); rays without a return read exactly this.
    pub max_range: f64,
    /// Scans (and simulation frames) per second.
    pub rate_hz: f64,
    /// Standard deviation of Gaussian range noise (m).
    pub range_sigma: f64,
    /// Probability that a ray returns nothing (reads `max_range`).
    pub dropout: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            beams: 360,
            fov_deg: 360.0,
            max_range: 12.0,
            rate_hz: 5.0,
            range_sigma: 0.01,
            dropout: 0.0,
        }
    }
}

impl LidarConfig {
    /// Seconds between scans, which are the simulator's frames.
    pub fn frame_period(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The ray geometry, as the SLAM filter and CARMEN logs describe it.
    pub fn geometry(&self) -> LaserGeometry {
        LaserGeometry {
            start_angle: self.min_angle(),
            increment: self.increment(),
            max_range: self.max_range,
        }
    }

    /// Angle of the first ray, relative to the robot's heading (rad).
    pub fn min_angle(&self) -> f64 {
        -self.fov_deg.to_radians() / 2.0
    }

    /// Angle between consecutive rays (rad).
    pub fn increment(&self) -> f64 {
        let fov = self.fov_deg.to_radians();
        if self.fov_deg >= 360.0 {
            fov / self.beams as f64
        } else if self.beams > 1 {
            fov / (self.beams - 1) as f64
        } else {
            0.0
        }
    }
}

impl LidarConfig {
    /// Fails, naming the field and its value in `src`, unless every field is usable.
    pub fn validate(&self, src: &SourceFile) -> Result<(), ConfigError> {
        if self.beams == 0 {
            return Err(src.error("lidar.beams", "must be at least 1"));
        }
        src.check_positive("lidar.fov_deg", self.fov_deg)?;
        if self.fov_deg > 360.0 {
            return Err(src.error(
                "lidar.fov_deg",
                format!("must be at most 360, got {}", self.fov_deg),
            ));
        }
        src.check_positive("lidar.max_range", self.max_range)?;
        src.check_positive("lidar.rate_hz", self.rate_hz)?;
        src.check_non_negative("lidar.range_sigma", self.range_sigma)?;
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(src.error(
                "lidar.dropout",
                format!("must be in [0, 1), got {}", self.dropout),
            ));
        }
        Ok(())
    }
}
