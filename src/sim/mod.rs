//! The simulator: a rapier2d world, a robot driving a tour of teaching places, and its
//! sensors (lidar, odometry, image features), producing a [`Session`](crate::session::Session).
//!
//! Stages of [`simulate()`], in order:
//! 1. `tour` — the place taught at each step (`scenario.tour`);
//! 2. [`plan_tour`] — a reachable free spot inside each place's rectangle, and an A*
//!    path to it on the inflated raster;
//! 3. `drive_leg` — each path followed ([`WaypointFollower`], a unicycle controller) in
//!    the stepping simulator [`Sim`], frame by frame, the world's layout changing where
//!    the scenario says; at each frame [`Sim::step`] moves the robot's disc (refusing a
//!    pose that touches a wall), draws the frame's odometry noise ([`noisy_motion`]) and
//!    casts its lidar rays as rapier would ([`lidar::exact_scan`] through [`rays`] +
//!    [`lidar::noisy_scan`]);
//! 4. [`Sim::teach`] — at each teaching event the image-feature histogram
//!    ([`vision::prototype`] + [`vision::view`]) and the utterance heard (a carrier phrase
//!    with the place's name through the speech channel, [`crate::speech::hear`]);
//! 5. `test_utterances` — a place-recognition test utterance per place and name.

pub mod drive;
pub mod embedded;
pub mod geometry;
pub mod lidar;
pub mod odometry;
pub mod planner;
pub mod raster;
pub mod rays;
pub mod scenario;
pub mod scene;
pub mod simulate;
pub mod speech_sample;
pub mod stepper;
pub mod terrain;
pub mod utterance;
pub mod vision;
pub mod world;

pub use drive::{command_towards, integrate, Command, WaypointFollower, ARRIVAL_TOLERANCE};
pub use geometry::{Obstacle, Rect};
pub use lidar::{exact_scan, fan, noisy_scan};
pub use odometry::{integrate_odometry, noisy_motion};
pub use planner::{geodesic_distance, plan_path, reachable};
pub use raster::{occupancy, FreeSpace, GOAL_INSET, RASTER_RESOLUTION};
pub use rays::{Fan, RayBoxes};
pub use scenario::{Phase, Rename, Scenario, Tour, BALANCED, DEFAULT_SCENARIO};
pub use scene::Scene;
pub use simulate::{plan_tour, simulate, simulate_streamed, test_utterances, Leg, Progress};
pub use speech_sample::{speech_samples, SpeechSample, SpeechSamples};
pub use stepper::{Sim, Taught};
pub use terrain::Terrain;
pub use utterance::{utterance, Occasion};
pub use vision::{multinomial, prototype, view};
pub use world::{Place, World, DEFAULT_WALL_THICKNESS};

use crate::config::ConfigError;

/// Why a simulation could not be run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A world or scenario file is unusable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The planner found no path although the place passed the reachability check.
    #[error("step {step}: no collision-free path to place `{place}`")]
    NoPath {
        /// Teaching step.
        step: usize,
        /// Place id.
        place: String,
    },
    /// The controller did not reach its goal in time.
    #[error("step {step}: the robot did not reach place `{place}` within {seconds:.0} s")]
    Stuck {
        /// Teaching step.
        step: usize,
        /// Place id.
        place: String,
        /// Time allowed.
        seconds: f64,
    },
    /// The robot's disc touched an obstacle (a planner or controller fault).
    #[error("frame {frame}: the robot touched a wall or box at ({x:.3}, {y:.3})")]
    Collision {
        /// Frame.
        frame: usize,
        /// Position x (m).
        x: f64,
        /// Position y (m).
        y: f64,
    },
    /// Image features could not be drawn.
    #[error("image features: {0}")]
    Vision(String),
    /// A carrier phrase is malformed.
    #[error("speech: {0}")]
    Phrase(#[from] crate::speech::PhraseError),
    /// An utterance could not be heard.
    #[error("speech: {0}")]
    Speech(#[from] crate::speech::LatticeError),
}
