//! Navigation from speech, in the loop: a goal recognized from an utterance with the
//! learner's model, a path planned on the learner's own map, and the drive in the world
//! by the robot's own estimate of its pose — the true pose only scores it.
//!
//! - [`costmap`]: the learned map as free space (cells known free, clear of occupied and
//!   unknown cells by the robot's radius and margin), the goal moved to the nearest free
//!   cell;
//! - [`localizer`]: odometry predicts, scan matching against the learned map corrects;
//! - [`tracker`]: that localizer, or the SLAM filter kept running, as the drive's pose;
//! - [`drive`]: plan, follow, stop short of what the lidar sees, replan after a block, stop at the goal or give up, with the
//!   outcome said.

pub mod costmap;
pub mod drive;
pub mod localizer;
pub mod tracker;

pub use costmap::{free_space, nearest_free, GOAL_REACH};
pub use drive::{drive_to, Drive, NavLimits, Outcome};
pub use localizer::Localizer;
pub use tracker::{FilterTracker, Tracker, Tracking};
