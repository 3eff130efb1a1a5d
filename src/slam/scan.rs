//! A laser scan prepared once per update: the end point of every usable beam in the
//! robot's frame, from per-beam precomputed sin/cos.

use crate::math::Pose2;
use crate::sensors::LaserGeometry;

/// Per-beam cos/sin of a laser's ray angles (relative to the laser), computed once.
#[derive(Debug, Clone)]
pub struct BeamTable {
    geometry: LaserGeometry,
    cos_sin: Vec<[f64; 2]>,
}

impl BeamTable {
    /// The table for `beams` rays of `geometry`.
    pub fn new(geometry: LaserGeometry, beams: usize) -> Self {
        let cos_sin = (0..beams)
            .map(|k| {
                let a = geometry.start_angle + k as f64 * geometry.increment;
                [a.cos(), a.sin()]
            })
            .collect();
        Self { geometry, cos_sin }
    }

    /// Number of rays.
    pub fn beams(&self) -> usize {
        self.cos_sin.len()
    }

    /// The laser's geometry.
    pub fn geometry(&self) -> &LaserGeometry {
        &self.geometry
    }
}

/// The usable returns of one scan, as points in the robot frame.
#[derive(Debug, Clone, Default)]
pub struct PreparedScan {
    /// End points of every usable return (for the map update).
    pub points: Vec<[f64; 2]>,
    /// Direction (rad, robot frame, modulo π) of the surface at each point, from its
    /// neighbours in the scan, where they lie on one surface.
    pub directions: Vec<Option<f64>>,
    /// The points of the beams used in the likelihood (every `stride`-th), in single
    /// precision and contiguous for the matcher's inner loop.
    pub likelihood_points: Vec<[f32; 2]>,
    /// The laser's position in the robot frame.
    pub origin: [f64; 2],
}

impl PreparedScan {
    /// Keeps returns that are finite, positive, below the laser's maximum range and
    /// within `usable_range`; NaN, ∞, zero and max-range readings mean "no return".
    /// `laser` is the laser's pose in the robot frame.
    pub fn new(
        ranges: &[f32],
        table: &BeamTable,
        laser: &Pose2,
        usable_range: f64,
        stride: usize,
    ) -> Self {
        let mut points = Vec::with_capacity(ranges.len());
        let mut likelihood_points = Vec::with_capacity(ranges.len() / stride.max(1) + 1);
        for (k, p) in usable_returns(ranges, table, laser, usable_range) {
            if k % stride.max(1) == 0 {
                likelihood_points.push([p[0] as f32, p[1] as f32]);
            }
            points.push(p);
        }
        let directions = surface_directions(&points, table.geometry.increment.abs());
        Self {
            points,
            likelihood_points,
            directions,
            origin: [laser.x, laser.y],
        }
    }
}

/// The end points of a scan's usable returns in the robot frame, as
/// [`PreparedScan::new`] keeps them, without their surfaces.
pub fn end_points(
    ranges: &[f32],
    table: &BeamTable,
    laser: &Pose2,
    usable_range: f64,
) -> Vec<[f64; 2]> {
    usable_returns(ranges, table, laser, usable_range)
        .map(|(_, p)| p)
        .collect()
}

/// Each usable return's beam index and end point in the robot frame.
fn usable_returns<'a>(
    ranges: &'a [f32],
    table: &'a BeamTable,
    laser: &Pose2,
    usable_range: f64,
) -> impl Iterator<Item = (usize, [f64; 2])> + 'a {
    let max = table.geometry.max_range;
    let to_robot = laser.transform();
    ranges
        .iter()
        .zip(&table.cos_sin)
        .enumerate()
        .filter_map(move |(k, (&r, cs))| {
            let r = f64::from(r);
            let usable = r.is_finite() && r > 0.0 && r < max && r <= usable_range;
            usable.then(|| (k, to_robot.apply([r * cs[0], r * cs[1]])))
        })
}

/// The direction of the surface at each point: that of the chord between its two
/// neighbours, when both are close enough to lie on the same surface (closer than four
/// times the beam spacing at that range, at least 0.1 m) and the three are collinear
/// within a quarter of the chord.
fn surface_directions(points: &[[f64; 2]], increment: f64) -> Vec<Option<f64>> {
    (0..points.len())
        .map(|k| {
            let (a, p, b) = (
                points.get(k.checked_sub(1)?)?,
                points[k],
                points.get(k + 1)?,
            );
            let range = p[0].hypot(p[1]);
            let limit = (4.0 * range * increment).max(0.1);
            let near = |q: &[f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]) < limit;
            if !(near(a) && near(b)) {
                return None;
            }
            let chord = [b[0] - a[0], b[1] - a[1]];
            let length = chord[0].hypot(chord[1]);
            let off =
                ((p[0] - a[0]) * chord[1] - (p[1] - a[1]) * chord[0]).abs() / length.max(1e-12);
            (length > 0.0 && off < 0.25 * length).then(|| chord[1].atan2(chord[0]))
        })
        .collect()
}
