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
        let why = "a real scanner's few thousand at most; a scan's cost grows with them";
        src.check_count("lidar.beams", self.beams, (1, MAX_BEAMS), why)?;
        src.check_within("lidar.fov_deg", self.fov_deg, (0.0, 360.0), true, "degrees")?;
        let why = "metres; beyond any laser, and the ray casts and maps grow with it";
        src.check_within(
            "lidar.max_range",
            self.max_range,
            (0.0, MAX_RANGE),
            true,
            why,
        )?;
        let why = "scans per second, one frame each: faster, a session's frames outgrow memory";
        src.check_within("lidar.rate_hz", self.rate_hz, (0.0, MAX_RATE_HZ), true, why)?;
        let why = "metres of range noise";
        src.check_within(
            "lidar.range_sigma",
            self.range_sigma,
            (0.0, 1.0),
            false,
            why,
        )?;
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(src.error(
                "lidar.dropout",
                format!("must be in [0, 1), got {}", self.dropout),
            ));
        }
        Ok(())
    }
}

/// The most rays per scan a lidar may have.
pub const MAX_BEAMS: usize = 4096;
/// The longest maximum range (m).
pub const MAX_RANGE: f64 = 1000.0;
/// The highest scan (frame) rate (Hz).
pub const MAX_RATE_HZ: f64 = 100.0;
