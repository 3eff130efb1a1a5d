//! Plain geometry shared by every stage: planar poses and the odometry noise model.

mod motion;
mod pose;

pub use motion::MotionNoise;
pub use pose::{normalize_angle, Pose2};
