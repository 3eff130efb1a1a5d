//! A simulated teaching session: what the learner may observe, kept apart from the
//! ground truth it is scored against.
//!
//! On disk (see [`write`](crate::session::write_session)):
//! - `session.json` — [`SessionMeta`];
//! - `observations.jsonl` — per frame its number, time and teaching (image features);
//! - `scans.npy` — the laser ranges, `frames × beams` float32 (NumPy's format);
//! - `odometry.npy` — the odometry readings, `frames × 3` float64 (x, y, θ);
//! - `truth/poses.tum` — the true pose of every frame (TUM: `t x y z qx qy qz qw`);
//! - `truth/teaching.jsonl` — one [`TruthEvent`] per teaching step;
//! - `lattices/step-NNN.fst` — the syllable lattice heard at teaching step NNN, and
//!   `lattices/query-NN.fst` — the place-recognition test utterances (OpenFst text,
//!   romaji, `cost = −ln p`);
//! - `truth/utterances.jsonl`, `truth/queries.jsonl` — one [`UtteranceTruth`] per
//!   teaching utterance and per test utterance;
//! - `truth/map.pgm`, `truth/map.yaml` — the ground-truth occupancy raster (map_server);
//! - `session.clf` — only if asked ([`write_session_with_carmen`]): the observations as
//!   a CARMEN log (FLASER lines with odometry);
//! - `world.toml`, `scenario.toml` — the input files as written, for provenance.

pub mod files;

pub use files::{
    lattice_file, load_session, query_file, write_session, write_session_with_carmen,
    SessionFileError,
};

use crate::grid::Grid;
use crate::math::Pose2;
use crate::sensors::{LidarConfig, OdometryConfig, RobotConfig, VisionConfig};
use crate::speech::SpeechConfig;
use crate::speech::{Lattice, Spoken};
use serde::{Deserialize, Serialize};

/// Version of the session directory layout.
pub const FORMAT_VERSION: u32 = 2;

/// Everything a session directory holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// Configuration and provenance.
    pub meta: SessionMeta,
    /// The stream the learner sees, one entry per frame.
    pub observations: Vec<Observation>,
    /// Place-recognition test utterances ("{name} ni iqte"), one per place, as heard.
    pub queries: Vec<Lattice>,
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
    /// The speech channel.
    pub speech: SpeechConfig,
}

impl Session {
    /// The teaching events, in order.
    pub fn teachings(&self) -> impl Iterator<Item = &Teaching> + '_ {
        self.observations.iter().filter_map(|o| o.teaching.as_ref())
    }
}

/// What the learner receives at one frame. Never contains ground truth.
#[derive(Debug, Clone, PartialEq)]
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
    pub teaching: Option<Teaching>,
}

/// A teaching event as the learner perceives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Teaching {
    /// Teaching step, from 1.
    pub step: usize,
    /// Image-feature histogram of the view at this place.
    pub image: Vec<u32>,
    /// What the recognizer heard (stored in `lattices/`, not in the JSON line).
    pub lattice: Lattice,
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
    /// What was said at each teaching step.
    pub utterances: Vec<UtteranceTruth>,
    /// What was said in each test utterance, in the order of `Session::queries`.
    pub queries: Vec<UtteranceTruth>,
}

/// What was said in one utterance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UtteranceTruth {
    /// Teaching step, from 1; absent for test utterances.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<usize>,
    /// Id of the place meant.
    pub place: String,
    /// The place's name as said.
    pub name: String,
    /// The carrier phrase template.
    pub phrase: String,
    /// Test utterances: the first and last teaching step at which the place bears this
    /// name (a place renamed at step s has one query per name it held).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held: Option<[usize; 2]>,
    /// Syllables, morphemes, phrase segmentation and the name's span.
    #[serde(flatten)]
    pub spoken: Spoken,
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
