//! A world rasterised for one robot: where it may go and which places it can reach.

use super::planner::reachable;
use super::raster::{occupancy, FreeSpace, GOAL_INSET, RASTER_RESOLUTION};
use super::world::World;
use crate::grid::Grid;

/// A world rasterised for one robot: what the planner and the goal sampler need.
#[derive(Debug, Clone)]
pub struct Terrain {
    /// Ground-truth occupancy at [`RASTER_RESOLUTION`].
    pub occupancy: Grid<bool>,
    /// Where the robot's centre may go.
    pub free: FreeSpace,
    /// Per place, the centres of the free cells inside its rectangle (inset by
    /// [`GOAL_INSET`]) that are reachable from `from`; empty if it cannot be reached.
    pub goals: Vec<Vec<[f64; 2]>>,
}

/// Bytes a simulation holds per raster cell of one [`Terrain`]: the occupancy (1), the
/// clearance (8) and the distance transform's working copy of it (8), the reachability
/// mask (1), a path search's cost and parent (16), the session's truth map (1) and what
/// the heap's growth adds: 40 measured (peak RSS 2.39 GiB simulating a 400 m × 400 m
/// world of 6.4·10⁷ cells).
pub const BYTES_PER_CELL: usize = 40;

/// The bytes of one [`Terrain`] of `world`: its cells at [`RASTER_RESOLUTION`] times
/// [`BYTES_PER_CELL`].
pub fn terrain_bytes(world: &World) -> (f64, f64) {
    let size = world.bounds.size();
    let cells = (size[0] / RASTER_RESOLUTION).ceil() * (size[1] / RASTER_RESOLUTION).ceil();
    (cells, cells * BYTES_PER_CELL as f64)
}

impl Terrain {
    /// Rasterises `world` with the obstacles standing in `layout` for `robot`, whose
    /// centre is at `from`; `None` if the robot does not fit there.
    pub fn new(
        world: &World,
        layout: &[bool],
        robot: &crate::sensors::RobotConfig,
        from: [f64; 2],
    ) -> Option<Self> {
        let occupancy = occupancy(world, layout, RASTER_RESOLUTION);
        let free = FreeSpace::new(&occupancy, robot.radius + robot.margin);
        let g = free.clearance.geometry;
        if !g.cell_of(from).is_some_and(|(i, j)| free.is_free(i, j)) {
            return None;
        }
        let reachable = reachable(&free, from);
        let goals = world
            .places
            .iter()
            .map(|place| {
                let inner = place.rect.inflated(-GOAL_INSET);
                // Only the cells under the rectangle, in the grid's row order.
                let span = |lo: f64, hi: f64, origin: f64, cells: usize| {
                    let first = ((lo - origin) / g.resolution).floor().max(0.0) as usize;
                    let last = ((hi - origin) / g.resolution).ceil().max(0.0) as usize;
                    first.min(cells)..last.min(cells)
                };
                let columns = span(inner.min[0], inner.max[0], g.origin[0], g.width);
                span(inner.min[1], inner.max[1], g.origin[1], g.height)
                    .flat_map(|j| columns.clone().map(move |i| (i, j)))
                    .filter(|&(i, j)| reachable[g.index(i, j)] && inner.contains(g.center_of(i, j)))
                    .map(|(i, j)| g.center_of(i, j))
                    .collect()
            })
            .collect();
        Some(Self {
            occupancy,
            free,
            goals,
        })
    }
}
