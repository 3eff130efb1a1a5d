//! A drive ordered from outside the learners of this crate (the Python bindings'
//! `Sim.navigate`): the map that a path — the learner's own pose estimates, each with
//! the scan taken there — makes of the world, then the drive on it by scan matching.

use crate::math::Pose2;
use crate::nav::{drive_to, free_space, Drive, Localizer, NavLimits};
use crate::sim::Sim;
use crate::slam::{map_along, SlamParams};

/// Drives the robot of `sim` to `goal` on the map that `mapped` (poses with the scans
/// taken there, as [`map_along`] integrates them) makes, tracked by a [`Localizer`]
/// started at `estimate` (the caller's estimate of the robot's pose now, in the map's
/// frame), within `limits`; `slam` gives the map's resolution and the scan matcher.
pub fn drive_on_path<'a>(
    sim: &mut Sim,
    mapped: impl IntoIterator<Item = (Pose2, &'a [f32])>,
    estimate: Pose2,
    goal: [f64; 2],
    limits: &NavLimits,
    slam: &SlamParams,
) -> Drive {
    let (lidar, robot) = (sim.scenario().lidar, sim.scenario().robot);
    let map = map_along(mapped, slam, &lidar);
    let free = free_space(&map, slam.occupied_threshold, robot.radius + robot.margin);
    let mut tracker = Localizer::new(&map, *slam, &lidar, estimate, sim.odometry());
    drive_to(sim, &mut tracker, &free, Some(goal), limits)
}
