//! Experiments: what the commands `run`, `learn`, `sweep`, `merge`, `ask`, `eval model`,
//! `slam`, `segment --session` and `segment --lattices` do, as library functions — so that tests, the Python
//! bindings and the CLI (which parses, calls one of these, and prints) share them.
//!
//! Each takes plain data (a session, parameters, paths) and an [`Observer`] for what it
//! has to tell while it runs; none prints.

pub mod ask;
pub mod drive_on_path;
pub mod error;
pub mod in_the_loop;
pub mod learn;
#[cfg(feature = "rerun")]
pub mod live;
pub mod model_scores;
pub mod navigate;
pub mod navigate_saved;
pub mod observer;
pub mod run;
pub mod run_dir;
pub mod segment_lattices;
pub mod segment_session;
pub mod session_summary;
pub mod shard;
pub mod slam;
pub mod sweep;

pub use ask::{ask, model_path, Answer, ConceptAnswer};
pub use drive_on_path::drive_on_path;
pub use error::ExperimentError;
pub use in_the_loop::{learn_and_drive_into, simulate_and_learn, simulate_and_learn_into};
pub use learn::{check_snapshots, learn_and_score, score, truth_card, Scored};
pub use model_scores::{score_model, ModelScores};
pub use navigate::{navigate, navigate_at, Navigation};
pub use navigate_saved::{navigate_saved, saved_map, SavedDrive, SavedRun};
pub use observer::{Observer, Quiet};
pub use run::{learn_session, run_scenario, LiveStream, RunDone, RunRequest};
pub use run_dir::{labels_of, learn_into, model_file, write_run, write_slam_params};
pub use segment_lattices::{lattice_files, segment_lattices, SegmentedLattices};
pub use segment_session::{
    segment_csv, segment_session, SegmentRow, SegmentSessionParams, SegmentedSession,
};
pub use session_summary::session_summary;
pub use shard::{Shard, ShardError};
pub use slam::{slam_into, FlaserLaser, ScanLog};
pub use sweep::{merge, read_trials, run_sweep, settings, Aggregate, SweepPlan};
