//! The robot's body: the disc the simulator drives and the planner keeps clear.

use crate::config::{ConfigError, SourceFile};
use serde::{Deserialize, Serialize};

/// The robot's body and speed limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Radius of the robot's disc (m).
    pub radius: f64,
    /// Safety margin kept between the disc and obstacles when planning (m).
    pub margin: f64,
    /// Maximum forward speed (m/s).
    pub max_linear: f64,
    /// Maximum turning rate (rad/s).
    pub max_angular: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius: 0.2,
            margin: 0.1,
            max_linear: 0.5,
            max_angular: 1.0,
        }
    }
}

impl RobotConfig {
    /// Fails, naming the field and its value in `src`, unless every field is usable.
    pub fn validate(&self, src: &SourceFile) -> Result<(), ConfigError> {
        let metres = "metres: a mobile robot's body";
        src.check_within("robot.radius", self.radius, (0.0, 5.0), true, metres)?;
        src.check_within("robot.margin", self.margin, (0.0, 5.0), false, metres)?;
        let why = "m/s: slower, a tour would take forever; faster, no indoor robot";
        src.check_within(
            "robot.max_linear",
            self.max_linear,
            (0.01, 10.0),
            false,
            why,
        )?;
        let why = "rad/s: slower, a turn would take forever";
        src.check_within(
            "robot.max_angular",
            self.max_angular,
            (0.01, 20.0),
            false,
            why,
        )
    }
}
