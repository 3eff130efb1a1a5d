//! The world rasterised: the ground-truth occupancy grid and the robot's free space.

use super::geometry::Rect;
use super::world::World;
use crate::grid::{distance_transform, Grid, GridGeometry};

/// Resolution of the ground-truth raster and of path planning (m).
pub const RASTER_RESOLUTION: f64 = 0.05;

/// Cells of `world.bounds` at `resolution`; a cell is occupied iff its square shares
/// interior points with a wall or box standing in `layout` (per obstacle, whether it
/// stands).
pub fn occupancy(world: &World, layout: &[bool], resolution: f64) -> Grid<bool> {
    let geometry = GridGeometry::covering(world.bounds.min, world.bounds.max, resolution);
    let mut grid = Grid::filled(geometry, false);
    let standing = world.obstacles.iter().zip(layout).filter(|(_, &on)| on);
    for (obstacle, _) in standing {
        let corners = obstacle.corners();
        let lo = corners
            .iter()
            .fold([f64::INFINITY; 2], |a, c| [a[0].min(c[0]), a[1].min(c[1])]);
        let hi = corners.iter().fold([f64::NEG_INFINITY; 2], |a, c| {
            [a[0].max(c[0]), a[1].max(c[1])]
        });
        let to_cell = |v: f64, o: f64, n: usize| {
            (((v - o) / resolution).floor().max(0.0) as usize).min(n - 1)
        };
        let (i0, i1) = (
            to_cell(lo[0], geometry.origin[0], geometry.width),
            to_cell(hi[0], geometry.origin[0], geometry.width),
        );
        let (j0, j1) = (
            to_cell(lo[1], geometry.origin[1], geometry.height),
            to_cell(hi[1], geometry.origin[1], geometry.height),
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                let cell = Rect::from_center_size(geometry.center_of(i, j), [resolution; 2]);
                if obstacle.overlaps_rect(&cell) {
                    grid.cells[geometry.index(i, j)] = true;
                }
            }
        }
    }
    grid
}

/// Where the robot's centre may go: cells whose clearance, the distance to the nearest
/// occupied cell or to the world's bounds, is at least `min_clearance`.
#[derive(Debug, Clone)]
pub struct FreeSpace {
    /// Clearance of every cell (m).
    pub clearance: Grid<f64>,
    /// The least clearance the robot's centre keeps (m): its radius plus a safety margin.
    pub min_clearance: f64,
}

impl FreeSpace {
    /// Free space of a robot keeping `min_clearance` from obstacles and bounds.
    pub fn new(occupied: &Grid<bool>, min_clearance: f64) -> Self {
        let mut clearance = distance_transform(occupied);
        let g = clearance.geometry;
        // A cell's distance to the bounds: to the nearer side along x, and along y.
        let to_sides = |origin: f64, cells: usize, k: usize| {
            let centre = origin + (k as f64 + 0.5) * g.resolution;
            (centre - origin).min(origin + cells as f64 * g.resolution - centre)
        };
        let along_x: Vec<f64> = (0..g.width)
            .map(|i| to_sides(g.origin[0], g.width, i))
            .collect();
        for (j, row) in clearance.cells.chunks_exact_mut(g.width.max(1)).enumerate() {
            let along_y = to_sides(g.origin[1], g.height, j);
            for (c, &x) in row.iter_mut().zip(&along_x) {
                *c = c.min(x.min(along_y));
            }
        }
        Self {
            clearance,
            min_clearance,
        }
    }

    /// Whether cell `(i, j)` is free.
    pub fn is_free(&self, i: usize, j: usize) -> bool {
        *self.clearance.get(i, j) >= self.min_clearance
    }

    /// Whether the straight segment `a`–`b` stays in free cells (sampled every half cell).
    pub fn segment_is_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let g = self.clearance.geometry;
        let length = (b[0] - a[0]).hypot(b[1] - a[1]);
        let samples = (length / (g.resolution / 2.0)).ceil() as usize + 1;
        (0..=samples).all(|k| {
            let t = k as f64 / samples as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            g.cell_of(p).is_some_and(|(i, j)| self.is_free(i, j))
        })
    }
}

/// How far inside its place rectangle the robot's centre stops (m), so that the small
/// arrival tolerance of the controller keeps it inside.
pub const GOAL_INSET: f64 = 0.05;
