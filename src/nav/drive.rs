//! One drive to a goal on the robot's own map: plan (A* keeping the robot's clearance),
//! follow the plan by the localizer's estimate, stop short of what the lidar sees in the
//! way (a safety stop) or after a bump, back off and replan, stop at the goal or give up.

use super::costmap::{nearest_free, GOAL_REACH};
use super::tracker::Tracker;
pub use crate::eval::navigation::Outcome;
use crate::math::Pose2;
use crate::sim::{plan_path, Command, FreeSpace, Sim, SimError, WaypointFollower};

/// The limits of one drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavLimits {
    /// Time allowed (s of simulated time).
    pub seconds: f64,
    /// Times the way may be blocked — a safety stop or a bump — before the robot gives
    /// up; each is followed by a back-off and a new plan from where it believes it is.
    pub blocks: usize,
    /// Distance (m) at which a way point counts as reached by the estimate.
    pub tolerance: f64,
}

impl Default for NavLimits {
    /// Two minutes (the longest default tour leg takes under one), three blocks, 5 cm.
    fn default() -> Self {
        Self {
            seconds: 120.0,
            blocks: 3,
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
    /// Moves not made because the last scan saw something in the way.
    pub stops: usize,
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
/// estimate of `localizer` (a scan-matching [`super::Localizer`] or the filter kept
/// running), within `limits`.
pub fn drive_to(
    sim: &mut Sim,
    localizer: &mut dyn Tracker,
    free: &FreeSpace,
    goal: Option<[f64; 2]>,
    limits: &NavLimits,
) -> Drive {
    let mut drive = Drive {
        outcome: Outcome::NoGoal,
        goal: None,
        poses: vec![sim.true_pose()],
        bumps: 0,
        stops: 0,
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

/// Plans from the estimate and follows, replanning after each block; how it ended.
fn follow_plans(
    sim: &mut Sim,
    localizer: &mut dyn Tracker,
    free: &FreeSpace,
    goal: [f64; 2],
    limits: &NavLimits,
    drive: &mut Drive,
) -> Outcome {
    let robot = sim.scenario().robot;
    let dt = sim.frame_period();
    let safety = Safety::of(sim);
    let mut scan = sim.observe().ranges;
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
            match try_move(sim, localizer, (&safety, &scan), command, drive) {
                Some(ranges) => scan = ranges,
                None if drive.bumps + drive.stops > limits.blocks => return Outcome::Blocked,
                None => {
                    scan = back_off(sim, localizer, (&safety, scan), drive);
                    break;
                }
            }
        }
    }
}

/// One move under `command` unless the last `scan` sees something in its way (a safety
/// stop) or the world refuses it (a bump), each counted; the new scan if it was made.
fn try_move(
    sim: &mut Sim,
    localizer: &mut dyn Tracker,
    (safety, scan): (&Safety, &[f32]),
    command: Command,
    drive: &mut Drive,
) -> Option<Vec<f32>> {
    if !safety.clear(scan, command.linear * sim.frame_period()) {
        drive.stops += 1;
        return None;
    }
    let moved = advance(sim, localizer, command, drive);
    drive.bumps += usize::from(moved.is_err());
    moved.ok()
}

/// Half a second backwards while the lidar sees the way clear; the last scan.
fn back_off(
    sim: &mut Sim,
    localizer: &mut dyn Tracker,
    (safety, mut scan): (&Safety, Vec<f32>),
    drive: &mut Drive,
) -> Vec<f32> {
    let robot = sim.scenario().robot;
    let back = Command {
        linear: -robot.max_linear / 2.0,
        angular: 0.0,
    };
    for _ in 0..(0.5 / sim.frame_period()).ceil() as usize {
        if !safety.clear(&scan, back.linear * sim.frame_period()) {
            break;
        }
        match advance(sim, localizer, back, drive) {
            Ok(ranges) => scan = ranges,
            Err(_) => break,
        }
    }
    scan
}

/// The lidar's view of what is in the way: each beam's direction in the robot frame and
/// how near a return the robot's disc may come.
struct Safety {
    directions: Vec<(f64, f64)>,
    reach: f64,
    max_range: f64,
}

impl Safety {
    /// For the robot and lidar of `sim`: clear by three standard deviations of the range
    /// noise beyond the disc's radius.
    fn of(sim: &Sim) -> Self {
        let scenario = sim.scenario();
        let lidar = &scenario.lidar;
        let (start, increment) = (lidar.min_angle(), lidar.increment());
        let directions = (0..lidar.beams)
            .map(|k| {
                let (sin, cos) = (start + k as f64 * increment).sin_cos();
                (cos, sin)
            })
            .collect();
        Self {
            directions,
            reach: scenario.robot.radius + 3.0 * lidar.range_sigma,
            max_range: lidar.max_range,
        }
    }

    /// Whether a straight move of `step` (m, forward; negative backward) keeps the disc
    /// [`Safety::reach`] clear of every return of `scan`, or at least does not move it
    /// nearer a return already that close: a safety stop is the frame before a bump,
    /// which a robot that passes by a corner closely does not make. Turning on the spot
    /// is always clear.
    fn clear(&self, scan: &[f32], step: f64) -> bool {
        if step == 0.0 {
            return true;
        }
        scan.iter().zip(&self.directions).all(|(&r, &(cos, sin))| {
            let r = f64::from(r);
            if r >= self.max_range {
                return true;
            }
            let after = (r * cos - step).hypot(r * sin);
            after >= self.reach || after >= r
        })
    }
}

/// One frame under `command`: the world moves, the localizer follows; the new scan. A
/// refused move (a bump) still takes the frame's time.
fn advance(
    sim: &mut Sim,
    localizer: &mut dyn Tracker,
    command: Command,
    drive: &mut Drive,
) -> Result<Vec<f32>, SimError> {
    drive.seconds += sim.frame_period();
    let observation = sim.step(command)?;
    localizer.update(observation.odometry, &observation.ranges);
    drive.poses.push(sim.true_pose());
    Ok(observation.ranges)
}
