//! Plain geometry shared by every stage: planar poses and the odometry noise model.

pub mod motion;
pub mod pose;

pub use motion::MotionNoise;
pub use pose::{normalize_angle, Pose2};
