//! A unicycle controller that follows a polyline of way points within speed limits:
//! turn in place towards the next way point, then drive to it while correcting heading.

use crate::math::{normalize_angle, Pose2};

/// Heading error (rad) above which the robot turns in place instead of driving.
const TURN_IN_PLACE: f64 = 0.1;

/// Distance (m) at which a way point counts as reached.
pub const ARRIVAL_TOLERANCE: f64 = 0.01;

/// Velocity command for one control period, clipped to the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Forward speed (m/s).
    pub linear: f64,
    /// Turning rate (rad/s).
    pub angular: f64,
}

/// The command that moves `pose` towards `target` during `dt` seconds.
pub fn command_towards(
    pose: &Pose2,
    target: [f64; 2],
    max_linear: f64,
    max_angular: f64,
    dt: f64,
) -> Command {
    let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
    let distance = dx.hypot(dy);
    let error = normalize_angle(dy.atan2(dx) - pose.theta);
    let angular = (error / dt).clamp(-max_angular, max_angular);
    let linear = if error.abs() > TURN_IN_PLACE {
        0.0
    } else {
        (distance / dt).min(max_linear)
    };
    Command { linear, angular }
}

/// Exact unicycle motion under a constant command for `dt` seconds.
pub fn integrate(pose: &Pose2, c: Command, dt: f64) -> Pose2 {
    let dtheta = c.angular * dt;
    let delta = if dtheta.abs() < 1e-12 {
        Pose2::new(c.linear * dt, 0.0, 0.0)
    } else {
        let r = c.linear / c.angular;
        Pose2::new(r * dtheta.sin(), r * (1.0 - dtheta.cos()), dtheta)
    };
    pose.compose(&delta)
}

/// A policy that follows a polyline of way points (the first is where the robot
/// stands): at each control period, the command towards the first way point not yet
/// reached within [`ARRIVAL_TOLERANCE`] (or the tolerance given).
#[derive(Debug, Clone)]
pub struct WaypointFollower<'a> {
    waypoints: &'a [[f64; 2]],
    next: usize,
    max_linear: f64,
    max_angular: f64,
    tolerance: f64,
}

impl<'a> WaypointFollower<'a> {
    /// Follows `waypoints` within the speed limits.
    pub fn new(waypoints: &'a [[f64; 2]], max_linear: f64, max_angular: f64) -> Self {
        Self {
            waypoints,
            next: 1,
            max_linear,
            max_angular,
            tolerance: ARRIVAL_TOLERANCE,
        }
    }

    /// The same, a way point counting as reached within `tolerance` (m): for a robot
    /// steering by its own estimate of its pose, which wavers by more than a centimetre.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// The command for the period of `dt` seconds from `pose`; `None` once the last way
    /// point is reached.
    pub fn command(&mut self, pose: &Pose2, dt: f64) -> Option<Command> {
        while let Some(target) = self.waypoints.get(self.next) {
            if (target[0] - pose.x).hypot(target[1] - pose.y) > self.tolerance {
                return Some(command_towards(
                    pose,
                    *target,
                    self.max_linear,
                    self.max_angular,
                    dt,
                ));
            }
            self.next += 1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_integration_matches_circle() {
        // A quarter circle of radius 1 m: from (0,0) heading +x to (1,1) heading +y.
        let c = Command {
            linear: std::f64::consts::FRAC_PI_2,
            angular: std::f64::consts::FRAC_PI_2,
        };
        let p = integrate(&Pose2::default(), c, 1.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn follows_an_l_shaped_path_within_limits() {
        let path = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.5]];
        let dt = 0.2;
        let mut follower = WaypointFollower::new(&path, 0.5, 1.0);
        let mut poses = Vec::new();
        let mut pose = Pose2::default();
        while let Some(c) = follower.command(&pose, dt) {
            pose = integrate(&pose, c, dt);
            poses.push(pose);
            assert!(poses.len() < 1000, "the follower does not arrive");
        }
        let last = poses.last().unwrap();
        assert!((last.x - 2.0).hypot(last.y - 1.5) <= ARRIVAL_TOLERANCE);
        let mut prev = Pose2::default();
        for p in &poses {
            let d = prev.between(p);
            assert!(d.translation_norm() <= 0.5 * dt + 1e-9);
            assert!(d.theta.abs() <= 1.0 * dt + 1e-9);
            // Never strays more than a few centimetres from the L.
            let off = if p.x < 1.9 {
                p.y.abs()
            } else {
                (p.x - 2.0).abs().min(p.y.abs())
            };
            assert!(off < 0.03, "{p:?}");
            prev = *p;
        }
    }
}
