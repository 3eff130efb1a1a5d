//! Planar rigid poses (SE(2)) and their composition, the `⊕` and `⊖` of
//! Lu & Milios (1997) used throughout the SLAM literature.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Wraps an angle into `(-π, π]`.
pub fn normalize_angle(theta: f64) -> f64 {
    let mut a = theta.rem_euclid(TAU);
    if a > PI {
        a -= TAU;
    }
    a
}

/// A pose in the plane: position in metres, heading in radians (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x coordinate (m).
    pub x: f64,
    /// y coordinate (m).
    pub y: f64,
    /// Heading (rad), kept in `(-π, π]` by the operations of this type.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its three coordinates; the heading is normalised.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: normalize_angle(theta),
        }
    }

    /// `self ⊕ delta`: applies the motion `delta`, expressed in this pose's frame.
    ///
    /// ```
    /// use spcoslam::math::Pose2;
    /// let facing_up = Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
    /// let moved = facing_up.compose(&Pose2::new(2.0, 0.0, 0.0));
    /// assert!((moved.x - 1.0).abs() < 1e-12 && (moved.y - 2.0).abs() < 1e-12);
    /// assert!((facing_up.between(&moved).x - 2.0).abs() < 1e-12);
    /// ```
    pub fn compose(&self, delta: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * delta.x - s * delta.y,
            self.y + s * delta.x + c * delta.y,
            self.theta + delta.theta,
        )
    }

    /// `self⁻¹`, so that `p.compose(&p.inverse())` is the identity.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// `self⁻¹ ⊕ other`: the motion from this pose to `other`, in this pose's frame.
    pub fn between(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// Maps a point given in this pose's frame into the world frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        self.transform().apply(p)
    }

    /// The map of [`Pose2::transform_point`] with its sine and cosine computed once,
    /// for many points.
    pub fn transform(&self) -> Transform2 {
        let (sin, cos) = self.theta.sin_cos();
        Transform2 {
            x: self.x,
            y: self.y,
            sin,
            cos,
        }
    }

    /// Euclidean length of the translational part.
    pub fn translation_norm(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// The quaternion `(qx, qy, qz, qw)` of a rotation by `theta` about z (TUM files).
    pub fn quaternion(&self) -> [f64; 4] {
        let (s, c) = (self.theta / 2.0).sin_cos();
        [0.0, 0.0, s, c]
    }
}

/// A pose's map from its frame into the world frame, `p ↦ R(θ) p + t`, its rotation
/// held as sine and cosine ([`Pose2::transform`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform2 {
    x: f64,
    y: f64,
    sin: f64,
    cos: f64,
}

impl Transform2 {
    /// Maps a point given in the pose's frame into the world frame.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = (self.sin, self.cos);
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-12
            && (a.y - b.y).abs() < 1e-12
            && normalize_angle(a.theta - b.theta).abs() < 1e-12
    }

    #[test]
    fn inverse_composes_to_identity() {
        let p = Pose2::new(1.5, -2.0, 2.4);
        assert!(close(&p.compose(&p.inverse()), &Pose2::default()));
        assert!(close(&p.inverse().compose(&p), &Pose2::default()));
    }

    #[test]
    fn between_recovers_the_applied_motion() {
        let a = Pose2::new(3.0, 1.0, -2.9);
        let d = Pose2::new(0.4, -0.1, 0.7);
        assert!(close(&a.between(&a.compose(&d)), &d));
    }

    #[test]
    fn quarter_turn_moves_forward_along_y() {
        let p = Pose2::new(0.0, 0.0, PI / 2.0).compose(&Pose2::new(1.0, 0.0, 0.0));
        assert!((p.x).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn angles_wrap_into_half_open_interval() {
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(0.25) - 0.25).abs() < 1e-15);
    }
}
