//! The learner's map as the space its robot may drive in.

use crate::grid::Grid;
use crate::io::map_server::FREE;
use crate::sim::FreeSpace;
use crate::slam::{map_server_grid, OccupancyMap};

/// How far (m) a recognized goal may be moved to reach free space: a position
/// distribution's mean can lie by a wall the robot must keep clear of, but a goal
/// further than this from any free cell is not a place the map lets it go.
pub const GOAL_REACH: f64 = 1.0;

/// Where the robot may go on `map`: cells the map knows to be free (occupancy below
/// `occupied_threshold` and observed), at least `min_clearance` from every cell that is
/// occupied or unknown.
pub fn free_space(map: &OccupancyMap, occupied_threshold: f64, min_clearance: f64) -> FreeSpace {
    let grid = map_server_grid(map, occupied_threshold);
    let blocked = Grid {
        geometry: grid.geometry,
        cells: grid.cells.iter().map(|&v| v != FREE).collect(),
    };
    FreeSpace::new(&blocked, min_clearance)
}

/// The centre of the free cell nearest `goal` within `reach` (m), `goal` itself if its
/// cell is free; `None` if there is none.
pub fn nearest_free(free: &FreeSpace, goal: [f64; 2], reach: f64) -> Option<[f64; 2]> {
    let g = free.clearance.geometry;
    if g.cell_of(goal).is_some_and(|(i, j)| free.is_free(i, j)) {
        return Some(goal);
    }
    let cells = (reach / g.resolution).ceil() as i64;
    // The goal's cell, which may lie outside the grid.
    let origin = (
        ((goal[0] - g.origin[0]) / g.resolution).floor() as i64,
        ((goal[1] - g.origin[1]) / g.resolution).floor() as i64,
    );
    let mut best: Option<(f64, [f64; 2])> = None;
    for j in origin.1 - cells..=origin.1 + cells {
        for i in origin.0 - cells..=origin.0 + cells {
            if i < 0 || j < 0 || i as usize >= g.width || j as usize >= g.height {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let c = g.center_of(i, j);
            let d = (c[0] - goal[0]).hypot(c[1] - goal[1]);
            if d <= reach && free.is_free(i, j) && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, c));
            }
        }
    }
    best.map(|(_, c)| c)
}
