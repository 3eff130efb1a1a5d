//! Plain shapes of a world: oriented boxes (walls, furniture) and axis-aligned rectangles
//! (places, bounds), with the exact distances the tests check the simulator against.

use serde::{Deserialize, Serialize};

/// An axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Lower-left corner (m).
    pub min: [f64; 2],
    /// Upper-right corner (m).
    pub max: [f64; 2],
}

impl Rect {
    /// The rectangle with the given centre and full size.
    pub fn from_center_size(center: [f64; 2], size: [f64; 2]) -> Self {
        Self {
            min: [center[0] - size[0] / 2.0, center[1] - size[1] / 2.0],
            max: [center[0] + size[0] / 2.0, center[1] + size[1] / 2.0],
        }
    }

    /// The centre point.
    pub fn center(&self) -> [f64; 2] {
        [
            (self.min[0] + self.max[0]) / 2.0,
            (self.min[1] + self.max[1]) / 2.0,
        ]
    }

    /// Width and height.
    pub fn size(&self) -> [f64; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }

    /// Whether `p` lies inside or on the border.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }

    /// Whether `other` lies entirely inside this rectangle.
    pub fn contains_rect(&self, other: &Rect) -> bool {
        self.contains(other.min) && self.contains(other.max)
    }

    /// Whether the interiors of the two rectangles overlap.
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.min[0] < other.max[0]
            && other.min[0] < self.max[0]
            && self.min[1] < other.max[1]
            && other.min[1] < self.max[1]
    }

    /// The rectangle grown by `margin` on every side (shrunk if negative).
    pub fn inflated(&self, margin: f64) -> Rect {
        Rect {
            min: [self.min[0] - margin, self.min[1] - margin],
            max: [self.max[0] + margin, self.max[1] + margin],
        }
    }
}

/// A solid oriented box: a wall or a piece of furniture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half extents along the box's own axes (m).
    pub half: [f64; 2],
    /// Rotation of the box's x axis from the world's (rad).
    pub angle: f64,
}

impl Obstacle {
    /// A wall of the given thickness along the segment `from`–`to`. Its ends extend
    /// `thickness / 2` past the end points, so walls meeting at a corner leave no gap.
    pub fn wall(from: [f64; 2], to: [f64; 2], thickness: f64) -> Self {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        Self {
            center: [(from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0],
            half: [dx.hypot(dy) / 2.0 + thickness / 2.0, thickness / 2.0],
            angle: dy.atan2(dx),
        }
    }

    /// `p` in the box's own frame.
    fn local(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// Signed distance from `p` to the box surface: negative inside.
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let q = self.local(p);
        let d = [q[0].abs() - self.half[0], q[1].abs() - self.half[1]];
        let outside = d[0].max(0.0).hypot(d[1].max(0.0));
        outside + d[0].max(d[1]).min(0.0)
    }

    /// Whether the box and the rectangle share interior points (separating-axis test).
    pub fn overlaps_rect(&self, rect: &Rect) -> bool {
        let corners = self.corners();
        let (s, c) = self.angle.sin_cos();
        let rect_corners = [
            rect.min,
            [rect.max[0], rect.min[1]],
            rect.max,
            [rect.min[0], rect.max[1]],
        ];
        let axes = [[1.0, 0.0], [0.0, 1.0], [c, s], [-s, c]];
        axes.iter().all(|axis| {
            let project = |ps: &[[f64; 2]; 4]| {
                ps.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        let d = p[0] * axis[0] + p[1] * axis[1];
                        (lo.min(d), hi.max(d))
                    })
            };
            let (a0, a1) = project(&corners);
            let (b0, b1) = project(&rect_corners);
            a0 < b1 && b0 < a1
        })
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.angle.sin_cos();
        let [hx, hy] = self.half;
        [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(|[x, y]| {
            [
                self.center[0] + c * x - s * y,
                self.center[1] + s * x + c * y,
            ]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_distance_is_exact() {
        let w = Obstacle::wall([0.0, 0.0], [4.0, 0.0], 0.2);
        assert!((w.signed_distance([2.0, 1.0]) - 0.9).abs() < 1e-12);
        assert!((w.signed_distance([2.0, 0.0]) + 0.1).abs() < 1e-12);
        // Past the end cap: 4.1 is the cap, so the corner is at (4.1, 0.1).
        assert!((w.signed_distance([5.1, 1.1]) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn rotated_box_corners_lie_on_its_surface() {
        let b = Obstacle {
            center: [1.0, 2.0],
            half: [0.5, 0.25],
            angle: 0.7,
        };
        for c in b.corners() {
            assert!(b.signed_distance(c).abs() < 1e-12);
        }
    }

    #[test]
    fn rotated_box_overlap_matches_corner_geometry() {
        let b = Obstacle {
            center: [0.0, 0.0],
            half: [1.0, 0.1],
            angle: std::f64::consts::FRAC_PI_4,
        };
        // The box's tip reaches (0.78, 0.78) along the diagonal; a small square there overlaps.
        assert!(b.overlaps_rect(&Rect::from_center_size([0.7, 0.7], [0.1, 0.1])));
        // A square off the diagonal, inside the box's AABB but beside the box, does not.
        assert!(!b.overlaps_rect(&Rect::from_center_size([0.6, -0.6], [0.2, 0.2])));
    }

    #[test]
    fn rect_overlap_excludes_touching() {
        let a = Rect::from_center_size([0.0, 0.0], [2.0, 2.0]);
        let b = Rect::from_center_size([2.0, 0.0], [2.0, 2.0]);
        assert!(!a.overlaps(&b));
        assert!(a.overlaps(&b.inflated(0.01)));
    }
}
