//! A simulated teaching session: what the learner may observe, kept apart from the
//! ground truth it is scored against.
//!
//! On disk (see [`write`](crate::session::write_session)):
//! - `session.json` — [`SessionMeta`];
//! - `observations.jsonl` — one [`Observation`] per frame;
//! - `truth/poses.tum` — the true pose of every frame (TUM: `t x y z qx qy qz qw`);
//! - `truth/teaching.jsonl` — one [`TruthEvent`] per teaching step;
//! - `truth/map.pgm`, `truth/map.yaml` — the ground-truth occupancy raster (map_server);
//! - `session.clf` — the observations as a CARMEN log (FLASER lines with odometry);
//! - `world.toml`, `scenario.toml` — the input files as written, for provenance.

mod files;

pub use files::{load_session, write_session, SessionFileError};

use crate::grid::Grid;
use crate::math::Pose2;
use crate::sim::{LidarConfig, OdometryConfig, RobotConfig, VisionConfig};
use serde::{Deserialize, Serialize};

/// Version of the session directory layout.
pub const FORMAT_VERSION: u32 = 1;

/// Everything a session directory holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// Configuration and provenance.
    pub meta: SessionMeta,
    /// The stream the learner sees, one entry per frame.
    pub observations: Vec<Observation>,
    /// What really happened.
    pub truth: GroundTruth,
    /// The world and scenario files the session was made from, as written.
    pub sources: Sources,
}

/// The input files of a session, kept for provenance.
#[derive(Debug, Clone, PartialEq)]
pub struct Sources {
    /// The world file's text.
    pub world: String,
    /// The scenario file's text.
    pub scenario: String,
}

/// Configuration and provenance of a session; no timestamps or host names, so that
/// equal seeds give byte-identical files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionMeta {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// `spcoslam` and its version.
    pub generator: String,
    /// Scenario name.
    pub scenario: String,
    /// World name.
    pub world: String,
    /// Seed of every random stream.
    pub seed: u64,
    /// Number of teaching events.
    pub steps: usize,
    /// Number of frames.
    pub frames: usize,
    /// Seconds between frames (one scan and one odometry reading each).
    pub frame_period: f64,
    /// The robot.
    pub robot: RobotConfig,
    /// The laser.
    pub lidar: LidarConfig,
    /// The odometry model.
    pub odometry: OdometryConfig,
    /// The image features.
    pub vision: VisionConfig,
}

/// What the learner receives at one frame. Never contains ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Frame index, from 0.
    pub frame: usize,
    /// Time (s) since the session started.
    pub time: f64,
    /// The odometry reading (integrated, drifting).
    pub odometry: Pose2,
    /// Laser ranges (m), ray `k` at angle `lidar.min_angle() + k · lidar.increment()`;
    /// `lidar.max_range` means no return.
    pub ranges: Vec<f32>,
    /// Present when a person teaches at this frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teaching: Option<Teaching>,
}

/// A teaching event as the learner perceives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Teaching {
    /// Teaching step, from 1.
    pub step: usize,
    /// Image-feature histogram of the view at this place.
    pub image: Vec<u32>,
}

/// The truth a session is scored against.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// True pose of every frame.
    pub poses: Vec<Pose2>,
    /// Every teaching event.
    pub events: Vec<TruthEvent>,
    /// The true occupancy raster (true = occupied).
    pub map: Grid<bool>,
}

/// What was true at a teaching event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthEvent {
    /// Teaching step, from 1.
    pub step: usize,
    /// The frame it happened at.
    pub frame: usize,
    /// Id of the place taught.
    pub place: String,
    /// The place's name at this step (renames applied).
    pub name: String,
    /// The place's scene category.
    pub category: String,
    /// The robot's true pose.
    pub pose: Pose2,
}
