//! Collision-free paths on the free-space raster: A* over 8-connected cells, then
//! shortcutting by line of sight so the robot drives straight segments.

use super::raster::FreeSpace;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Extra cost per metre of driving with clearance below this much above the minimum
/// (keeps paths near corridor centres rather than grazing corners).
const COMFORT_MARGIN: f64 = 0.3;

/// An open node: the bits of its estimated total cost `f` and its cell. Costs are
/// non-negative, so their bits order as the numbers do, and the heap (a max-heap on the
/// reversed key) pops the smallest `f` first, ties by the smallest cell for determinism.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Open(Reverse<(u64, usize)>);

impl Open {
    fn new(f: f64, cell: usize) -> Self {
        Self(Reverse((f.to_bits(), cell)))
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
    let heuristic = |i: usize, j: usize| {
        let (di, dj) = (i.abs_diff(gi) as f64, j.abs_diff(gj) as f64);
        (di.max(dj) + (std::f64::consts::SQRT_2 - 1.0) * di.min(dj)) * g.resolution
    };
    cost[s] = 0.0;
    heap.push(Open::new(heuristic(si, sj), s));
    while let Some(Open(Reverse((f, cell)))) = heap.pop() {
        if cell == t {
            break;
        }
        let (i, j) = (cell % g.width, cell / g.width);
        // An entry left from before the cell's cost fell (its f is above the cost's; one
        // equal by rounding expands the cell as the current entry does, adding nothing).
        if f64::from_bits(f) > cost[cell] + heuristic(i, j) {
            continue;
        }
        for (ni, nj, step) in neighbours(&g, i, j) {
            // The start cell may be tight (the robot is already there); others must be free.
            if !free.is_free(ni, nj) {
                continue;
            }
            let next = g.index(ni, nj);
            let tight = (free.min_clearance + COMFORT_MARGIN - free.clearance.cells[next]).max(0.0);
            let c = cost[cell] + step * (1.0 + 4.0 * tight / COMFORT_MARGIN);
            if c < cost[next] {
                cost[next] = c;
                parent[next] = cell;
                heap.push(Open::new(c + heuristic(ni, nj), next));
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

/// The 8-connected neighbours of cell `(i, j)` inside `g`, each with the distance to it
/// (m).
fn neighbours(
    g: &crate::grid::GridGeometry,
    i: usize,
    j: usize,
) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
    NEIGHBOURS.into_iter().filter_map(move |(di, dj)| {
        let (ni, nj) = (i.checked_add_signed(di)?, j.checked_add_signed(dj)?);
        // A diagonal step is √2 cells (`hypot(1, 1)` is exactly `SQRT_2`), a straight one 1.
        let cells = if di != 0 && dj != 0 {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        let step = cells * g.resolution;
        (ni < g.width && nj < g.height).then_some((ni, nj, step))
    })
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

/// The length of the shortest 8-connected path through free cells from the cell of
/// `start` to any free cell whose centre `target` accepts (Dijkstra; cell centre to cell
/// centre, so within a cell's diagonal of the continuous geodesic); `None` if none is
/// reachable. The start cell may be tight, as in [`plan_path`].
pub fn geodesic_distance(
    free: &FreeSpace,
    start: [f64; 2],
    target: &dyn Fn([f64; 2]) -> bool,
) -> Option<f64> {
    let g = free.clearance.geometry;
    let (si, sj) = g.cell_of(start)?;
    let mut cost = vec![f64::INFINITY; g.len()];
    let s = g.index(si, sj);
    cost[s] = 0.0;
    let mut heap = BinaryHeap::from([Open::new(0.0, s)]);
    while let Some(Open(Reverse((reached, cell)))) = heap.pop() {
        let reached = f64::from_bits(reached);
        if reached > cost[cell] {
            continue;
        }
        let (i, j) = (cell % g.width, cell / g.width);
        if target(g.center_of(i, j)) && (cell == s || free.is_free(i, j)) {
            return Some(reached);
        }
        for (ni, nj, step) in neighbours(&g, i, j) {
            let next = g.index(ni, nj);
            let c = reached + step;
            if free.is_free(ni, nj) && c < cost[next] {
                cost[next] = c;
                heap.push(Open::new(c, next));
            }
        }
    }
    None
}

/// Cells reachable from the cell of `start` through free cells, 8-connected as the
/// planner moves (the cell of `start` itself counts even if it is not free). A scanline
/// fill: each run of free cells in a row is marked at once, and the rows above and below
/// it (one cell wider, for the diagonal steps) seed the runs next to it.
pub fn reachable(free: &FreeSpace, start: [f64; 2]) -> Vec<bool> {
    let g = free.clearance.geometry;
    let mut seen = vec![false; g.len()];
    let Some((si, sj)) = g.cell_of(start) else {
        return seen;
    };
    // A free start is filled from; a tight one (the robot is already there) counts itself
    // and seeds its neighbours.
    let mut seeds: Vec<(usize, usize)> = if free.is_free(si, sj) {
        vec![(si, sj)]
    } else {
        seen[g.index(si, sj)] = true;
        neighbours(&g, si, sj).map(|(i, j, _)| (i, j)).collect()
    };
    let open = |seen: &[bool], i: usize, j: usize| !seen[g.index(i, j)] && free.is_free(i, j);
    while let Some((i, j)) = seeds.pop() {
        if !open(&seen, i, j) {
            continue;
        }
        let mut first = i;
        while first > 0 && open(&seen, first - 1, j) {
            first -= 1;
        }
        let mut last = i;
        while last + 1 < g.width && open(&seen, last + 1, j) {
            last += 1;
        }
        seen[g.index(first, j)..=g.index(last, j)].fill(true);
        let columns = first.saturating_sub(1)..=(last + 1).min(g.width - 1);
        for row in [j.checked_sub(1), Some(j + 1).filter(|&r| r < g.height)] {
            let Some(row) = row else { continue };
            // The first open cell of each open run: the fill of that run reaches the rest.
            let mut in_run = false;
            for column in columns.clone() {
                let now = open(&seen, column, row);
                if now && !in_run {
                    seeds.push((column, row));
                }
                in_run = now;
            }
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::FreeSpace;

    #[test]
    fn a_diagonal_step_is_what_hypot_gives() {
        // The steps were `hypot(di, dj)`: the constants give the same paths to the bit.
        assert_eq!(1f64.hypot(1.0), std::f64::consts::SQRT_2);
        assert_eq!((-1f64).hypot(1.0), std::f64::consts::SQRT_2);
        assert_eq!(1f64.hypot(0.0), 1.0);
    }

    /// The flood fill the scanline fill replaced: breadth first, cell by cell.
    fn reachable_cell_by_cell(free: &FreeSpace, start: [f64; 2]) -> Vec<bool> {
        let g = free.clearance.geometry;
        let mut seen = vec![false; g.len()];
        let Some((si, sj)) = g.cell_of(start) else {
            return seen;
        };
        let mut queue = std::collections::VecDeque::from([(si, sj)]);
        seen[g.index(si, sj)] = true;
        while let Some((i, j)) = queue.pop_front() {
            for (ni, nj, _) in super::neighbours(&g, i, j) {
                let k = g.index(ni, nj);
                if !seen[k] && free.is_free(ni, nj) {
                    seen[k] = true;
                    queue.push_back((ni, nj));
                }
            }
        }
        seen
    }

    #[test]
    fn the_scanline_fill_reaches_what_a_cell_by_cell_fill_reaches() {
        use crate::grid::{Grid, GridGeometry};
        use rand::RngExt;
        let geometry = GridGeometry {
            origin: [0.0, 0.0],
            resolution: 1.0,
            width: 41,
            height: 29,
        };
        let mut rng = crate::rng::stream(5, crate::rng::Channel::Goals, 0);
        for density in [0.1, 0.3, 0.45, 0.55, 0.7] {
            for _ in 0..20 {
                let mut occupied = Grid::filled(geometry, false);
                occupied
                    .cells
                    .iter_mut()
                    .for_each(|c| *c = rng.random_bool(density));
                // Clearance 0.5: a cell is free unless it is occupied (or on the border).
                let free = FreeSpace::new(&occupied, 0.5);
                let start = [rng.random_range(-1.0..42.0), rng.random_range(-1.0..30.0)];
                assert_eq!(
                    super::reachable(&free, start),
                    reachable_cell_by_cell(&free, start),
                    "density {density}, start {start:?}"
                );
            }
        }
    }
}
