//! Wheel odometry and its error model.

use crate::config::{ConfigError, SourceFile};
use crate::math::MotionNoise;
use serde::{Deserialize, Serialize};

/// Wheel odometry: gmapping's proportional noise plus optional systematic bias.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OdometryConfig {
    /// Translation error per metre of translation (m/m), gmapping's `srr`.
    pub srr: f64,
    /// Rotation error per metre of translation (rad/m), gmapping's `srt`.
    pub srt: f64,
    /// Translation error per radian of rotation (m/rad), gmapping's `str`.
    pub str: f64,
    /// Rotation error per radian of rotation (rad/rad), gmapping's `stt`.
    pub stt: f64,
    /// Systematic scale error of travelled distance (0.01 reads 1 % long).
    pub scale_bias: f64,
    /// Systematic heading drift per metre travelled (rad/m), as from unequal wheels.
    pub rotation_bias: f64,
}

impl Default for OdometryConfig {
    fn default() -> Self {
        let n = MotionNoise::default();
        Self {
            srr: n.srr,
            srt: n.srt,
            str: n.str,
            stt: n.stt,
            scale_bias: 0.0,
            rotation_bias: 0.0,
        }
    }
}

impl OdometryConfig {
    /// The random part of the error as gmapping's motion model.
    pub fn noise(&self) -> MotionNoise {
        MotionNoise {
            srr: self.srr,
            srt: self.srt,
            str: self.str,
            stt: self.stt,
        }
    }
}

impl OdometryConfig {
    /// Fails, naming the field and its value in `src`, unless every field is usable.
    pub fn validate(&self, src: &SourceFile) -> Result<(), ConfigError> {
        for (key, v) in [
            ("srr", self.srr),
            ("srt", self.srt),
            ("str", self.str),
            ("stt", self.stt),
        ] {
            let why = "noise per unit of motion; gmapping's defaults are 0.1 and 0.2";
            src.check_within(&format!("odometry.{key}"), v, (0.0, 10.0), false, why)?;
        }
        let why = "the fraction by which travel reads long";
        src.check_within(
            "odometry.scale_bias",
            self.scale_bias,
            (-1.0, 1.0),
            true,
            why,
        )?;
        let why = "rad of heading drift per metre";
        src.check_within(
            "odometry.rotation_bias",
            self.rotation_bias,
            (-1.0, 1.0),
            false,
            why,
        )?;
        Ok(())
    }
}
