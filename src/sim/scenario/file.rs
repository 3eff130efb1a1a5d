//! The scenario file's format, as serde reads it: what a user writes, before any check.

use super::super::world::{BoxFile, WallFile};
use crate::sensors::{LidarConfig, OdometryConfig, RobotConfig, VisionConfig};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioFile {
    pub(super) name: Option<String>,
    pub(super) world: String,
    pub(super) seed: u64,
    #[serde(default = "default_steps")]
    pub(super) steps: usize,
    #[serde(default)]
    pub(super) tour: TourFile,
    #[serde(default)]
    pub(super) robot: RobotConfig,
    #[serde(default)]
    pub(super) lidar: LidarConfig,
    #[serde(default)]
    pub(super) odometry: OdometryConfig,
    #[serde(default)]
    pub(super) vision: VisionConfig,
    #[serde(default)]
    pub(super) speech: SpeechFile,
    #[serde(default)]
    pub(super) rename: Vec<RenameFile>,
    #[serde(default)]
    pub(super) category: Vec<CategoryFile>,
    #[serde(default)]
    pub(super) walls: Vec<WallFile>,
    #[serde(default)]
    pub(super) boxes: Vec<BoxFile>,
    #[serde(default)]
    pub(super) change: Vec<ChangeFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ChangeFile {
    pub(super) step: usize,
    #[serde(default)]
    pub(super) remove: Vec<String>,
    #[serde(default)]
    pub(super) add: Vec<String>,
}

fn default_steps() -> usize {
    50
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(super) enum TourFile {
    Rule(String),
    Places(Vec<String>),
}

impl Default for TourFile {
    fn default() -> Self {
        TourFile::Rule(BALANCED.to_string())
    }
}

/// The tour rule "random order, each place about equally often".
pub const BALANCED: &str = "balanced";

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SpeechFile {
    pub(super) error_rate: Option<f64>,
    pub(super) alternatives: Option<usize>,
    pub(super) recovery: Option<f64>,
    pub(super) phrases: Option<Vec<String>>,
}

/// A place's scene category set by the scenario instead of the world.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CategoryFile {
    pub(super) place: String,
    pub(super) category: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RenameFile {
    pub(super) step: usize,
    pub(super) place: String,
    pub(super) name: String,
}
