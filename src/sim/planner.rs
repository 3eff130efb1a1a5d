//! Collision-free paths on the free-space raster: A* over 8-connected cells, then
//! shortcutting by line of sight so the robot drives straight segments.

use super::raster::FreeSpace;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};

/// Extra cost per metre of driving with clearance below this much above the minimum
/// (keeps paths near corridor centres rather than grazing corners).
const COMFORT_MARGIN: f64 = 0.3;

/// An open node: estimated total cost `f`, cost so far `g`.
#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Smallest f first (a min-heap on a max-heap), ties by cell for determinism.
        other.f.total_cmp(&self.f).then(other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A* from the cell of `start` to the cell of `goal`; the path's way points, from
/// `start` to `goal`, joined by straight free segments. `None` if no path exists.
pub fn plan_path(free: &FreeSpace, start: [f64; 2], goal: [f64; 2]) -> Option<Vec<[f64; 2]>> {
    let g = free.clearance.geometry;
    let (si, sj) = g.cell_of(start)?;
    let (gi, gj) = g.cell_of(goal)?;
    if !free.is_free(gi, gj) {
        return None;
    }
    let (s, t) = (g.index(si, sj), g.index(gi, gj));
    let mut cost = vec![f64::INFINITY; g.len()];
    let mut parent = vec![usize::MAX; g.len()];
    let mut heap = BinaryHeap::new();
    // Octile distance: the exact cost of an 8-connected path in open space, so the
    // heuristic is admissible and tight.
    let heuristic = |c: usize| {
        let di = (c % g.width).abs_diff(gi) as f64;
        let dj = (c / g.width).abs_diff(gj) as f64;
        (di.max(dj) + (std::f64::consts::SQRT_2 - 1.0) * di.min(dj)) * g.resolution
    };
    cost[s] = 0.0;
    heap.push(Open {
        f: heuristic(s),
        g: 0.0,
        cell: s,
    });
    while let Some(Open {
        g: reached, cell, ..
    }) = heap.pop()
    {
        if cell == t {
            break;
        }
        if reached > cost[cell] {
            continue;
        }
        let (i, j) = (cell % g.width, cell / g.width);
        for (di, dj) in NEIGHBOURS {
            let (ni, nj) = (i as isize + di, j as isize + dj);
            if ni < 0 || nj < 0 || ni as usize >= g.width || nj as usize >= g.height {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            // The start cell may be tight (the robot is already there); others must be free.
            if !free.is_free(ni, nj) {
                continue;
            }
            let next = g.index(ni, nj);
            let step = (di as f64).hypot(dj as f64) * g.resolution;
            let tight = (free.min_clearance + COMFORT_MARGIN - free.clearance.cells[next]).max(0.0);
            let c = cost[cell] + step * (1.0 + 4.0 * tight / COMFORT_MARGIN);
            if c < cost[next] {
                cost[next] = c;
                parent[next] = cell;
                heap.push(Open {
                    f: c + heuristic(next),
                    g: c,
                    cell: next,
                });
            }
        }
    }
    if !cost[t].is_finite() {
        return None;
    }
    let mut cells = VecDeque::new();
    let mut c = t;
    while c != s {
        cells.push_front(c);
        c = parent[c];
    }
    let mut points: Vec<[f64; 2]> = vec![start];
    points.extend(cells.iter().map(|&c| g.center_of(c % g.width, c / g.width)));
    points.pop();
    points.push(goal);
    Some(shortcut(free, &points))
}

const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// Keeps only the way points needed for free straight segments between them.
fn shortcut(free: &FreeSpace, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = vec![points[0]];
    let mut from = 0;
    while from + 1 < points.len() {
        let mut to = from + 1;
        while to + 1 < points.len() && free.segment_is_free(points[from], points[to + 1]) {
            to += 1;
        }
        out.push(points[to]);
        from = to;
    }
    out
}

/// Cells reachable from the cell of `start` through free cells (flood fill).
pub fn reachable(free: &FreeSpace, start: [f64; 2]) -> Vec<bool> {
    let g = free.clearance.geometry;
    let mut seen = vec![false; g.len()];
    let Some((si, sj)) = g.cell_of(start) else {
        return seen;
    };
    let mut queue = VecDeque::from([(si, sj)]);
    seen[g.index(si, sj)] = true;
    while let Some((i, j)) = queue.pop_front() {
        for (di, dj) in NEIGHBOURS {
            let (ni, nj) = (i as isize + di, j as isize + dj);
            if ni < 0 || nj < 0 || ni as usize >= g.width || nj as usize >= g.height {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            let k = g.index(ni, nj);
            if !seen[k] && free.is_free(ni, nj) {
                seen[k] = true;
                queue.push_back((ni, nj));
            }
        }
    }
    seen
}
