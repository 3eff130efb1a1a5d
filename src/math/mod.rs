//! Plain geometry and numerics shared by every stage: planar poses, the odometry noise
//! model, sums in log space, 2×2 Cholesky factors, means and quantiles.

pub mod cholesky2;
pub mod log_space;
pub mod motion;
pub mod pose;
pub mod stats;

pub use cholesky2::Cholesky2;
pub use log_space::{ln_sum_exp, log_sum_exp};
pub use motion::MotionNoise;
pub use pose::{normalize_angle, Pose2, Transform2};
pub use stats::{mean_sd, quantile, Spread};
