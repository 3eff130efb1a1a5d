//! One drive to a goal on the robot's own map: plan (A* keeping the robot's clearance),
//! follow the plan by the localizer's estimate, back off and replan after a bump, stop
//! at the goal or give up.

use super::costmap::{nearest_free, GOAL_REACH};
use super::localizer::Localizer;
pub use crate::eval::navigation::Outcome;
use crate::math::Pose2;
use crate::sim::{plan_path, Command, FreeSpace, Sim, SimError, WaypointFollower};

/// The limits of one drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavLimits {
    /// Time allowed (s of simulated time).
    pub seconds: f64,
    /// Bumps after which the robot gives up; each one is followed by a back-off and a
    /// new plan from where the robot believes it is.
    pub bumps: usize,
    /// Distance (m) at which a way point counts as reached by the estimate.
    pub tolerance: f64,
}

impl Default for NavLimits {
    /// Two minutes (the longest default tour leg takes under one), three bumps, 5 cm.
    fn default() -> Self {
        Self {
            seconds: 120.0,
            bumps: 3,
            tolerance: 0.05,
        }
    }
}

/// A drive, as it happened.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// How it ended.
    pub outcome: Outcome,
    /// The goal driven to (moved to free space), if any.
    pub goal: Option<[f64; 2]>,
    /// The true pose at every frame, the start first.
    pub poses: Vec<Pose2>,
    /// Moves refused because the robot's disc would have touched a wall or box.
    pub bumps: usize,
    /// Simulated time (s).
    pub seconds: f64,
}

impl Drive {
    /// The length of the path driven (m).
    pub fn length(&self) -> f64 {
        self.poses
            .windows(2)
            .map(|w| w[0].between(&w[1]).translation_norm())
            .sum()
    }
}

/// Drives the robot of `sim` to `goal` on `free` (its own map's free space) by the
/// estimate of `localizer`, within `limits`.
pub fn drive_to(
    sim: &mut Sim,
    localizer: &mut Localizer<'_>,
    free: &FreeSpace,
    goal: Option<[f64; 2]>,
    limits: &NavLimits,
) -> Drive {
    let mut drive = Drive {
        outcome: Outcome::NoGoal,
        goal: None,
        poses: vec![sim.true_pose()],
        bumps: 0,
        seconds: 0.0,
    };
    let Some(asked) = goal else {
        return drive;
    };
    let Some(goal) = nearest_free(free, asked, GOAL_REACH) else {
        drive.outcome = Outcome::Unreachable;
        return drive;
    };
    drive.goal = Some(goal);
    drive.outcome = follow_plans(sim, localizer, free, goal, limits, &mut drive);
    drive
}

/// Plans from the estimate and follows, replanning after each bump; how it ended.
fn follow_plans(
    sim: &mut Sim,
    localizer: &mut Localizer<'_>,
    free: &FreeSpace,
    goal: [f64; 2],
    limits: &NavLimits,
    drive: &mut Drive,
) -> Outcome {
    let robot = sim.scenario().robot;
    let dt = sim.frame_period();
    loop {
        let here = localizer.pose();
        let Some(path) = plan_path(free, [here.x, here.y], goal) else {
            return Outcome::Unreachable;
        };
        let mut follower = WaypointFollower::new(&path, robot.max_linear, robot.max_angular)
            .with_tolerance(limits.tolerance);
        loop {
            let Some(command) = follower.command(&localizer.pose(), dt) else {
                return Outcome::Stopped;
            };
            if drive.seconds + dt > limits.seconds {
                return Outcome::TimedOut;
            }
            match advance(sim, localizer, command, drive) {
                Ok(()) => {}
                Err(_) if drive.bumps < limits.bumps => {
                    drive.bumps += 1;
                    // Back off half a second, then plan again from there.
                    let back = Command {
                        linear: -robot.max_linear / 2.0,
                        angular: 0.0,
                    };
                    for _ in 0..(0.5 / dt).ceil() as usize {
                        if advance(sim, localizer, back, drive).is_err() {
                            break;
                        }
                    }
                    break;
                }
                Err(_) => return Outcome::Blocked,
            }
        }
    }
}

/// One frame under `command`: the world moves, the localizer follows; a refused move
/// still takes the frame's time.
fn advance(
    sim: &mut Sim,
    localizer: &mut Localizer<'_>,
    command: Command,
    drive: &mut Drive,
) -> Result<(), SimError> {
    drive.seconds += sim.frame_period();
    let observation = sim.step(command)?;
    localizer.update(observation.odometry, &observation.ranges);
    drive.poses.push(sim.true_pose());
    Ok(())
}
