//! Collision-free paths on the free-space raster: A* over 8-connected cells, then
//! shortcutting by line of sight so the robot drives straight segments.

use super::raster::FreeSpace;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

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
    PathPlanner::default().plan(free, start, goal)
}

/// The arrays of A* searches over a raster, kept from one search to the next: every
/// cell's cost so far and parent, the open nodes, and the cells reached. A search resets
/// only the cells the one before reached, instead of allocating and filling a raster's
/// worth (a tour plans dozens of legs on one raster).
#[derive(Default)]
pub(super) struct PathPlanner {
    cost: Vec<f64>,
    parent: Vec<usize>,
    reached: Vec<usize>,
    open: BinaryHeap<Open>,
}

impl PathPlanner {
    /// [`plan_path`], with these arrays.
    pub(super) fn plan(
        &mut self,
        free: &FreeSpace,
        start: [f64; 2],
        goal: [f64; 2],
    ) -> Option<Vec<[f64; 2]>> {
        let g = free.clearance.geometry;
        let (si, sj) = g.cell_of(start)?;
        let (gi, gj) = g.cell_of(goal)?;
        if !free.is_free(gi, gj) {
            return None;
        }
        let cells = self.search(free, g.index(si, sj), g.index(gi, gj))?;
        let mut points: Vec<[f64; 2]> = vec![start];
        points.extend(cells.iter().map(|&c| g.center_of(c % g.width, c / g.width)));
        points.pop();
        points.push(goal);
        Some(shortcut(free, &points))
    }

    /// The cells of the cheapest 8-connected path from cell `s` (excluded) to cell `t`
    /// (included) through free cells, each step's length weighted up where the clearance
    /// is below [`COMFORT_MARGIN`] above the minimum; `None` if `t` cannot be reached.
    fn search(&mut self, free: &FreeSpace, s: usize, t: usize) -> Option<Vec<usize>> {
        let g = free.clearance.geometry;
        self.reset(g.len());
        let clearance = &free.clearance.cells;
        let (gi, gj) = (t % g.width, t / g.width);
        // Octile distance: the exact cost of an 8-connected path in open space, so the
        // heuristic is admissible and tight.
        let heuristic = |i: usize, j: usize| {
            let (di, dj) = (i.abs_diff(gi) as f64, j.abs_diff(gj) as f64);
            (di.max(dj) + (std::f64::consts::SQRT_2 - 1.0) * di.min(dj)) * g.resolution
        };
        self.reach(s, 0.0, usize::MAX);
        self.open
            .push(Open::new(heuristic(s % g.width, s / g.width), s));
        while let Some(Open(Reverse((f, cell)))) = self.open.pop() {
            if cell == t {
                break;
            }
            let (i, j) = (cell % g.width, cell / g.width);
            // An entry left from before the cell's cost fell (its f is above the cost's;
            // one equal by rounding expands the cell as the current entry does, adding
            // nothing).
            let here = self.cost[cell];
            if f64::from_bits(f) > here + heuristic(i, j) {
                continue;
            }
            for (ni, nj, step) in neighbours(&g, i, j) {
                let next = g.index(ni, nj);
                // The start cell may be tight (the robot is already there); others must
                // be free (clearances are never NaN).
                let room = clearance[next];
                if room < free.min_clearance {
                    continue;
                }
                let tight = (free.min_clearance + COMFORT_MARGIN - room).max(0.0);
                let c = here + step * (1.0 + 4.0 * tight / COMFORT_MARGIN);
                if c < self.cost[next] {
                    self.reach(next, c, cell);
                    self.open.push(Open::new(c + heuristic(ni, nj), next));
                }
            }
        }
        if !self.cost[t].is_finite() {
            return None;
        }
        let mut path = Vec::new();
        let mut c = t;
        while c != s {
            path.push(c);
            c = self.parent[c];
        }
        path.reverse();
        Some(path)
    }

    /// Cell `cell` reached at cost `cost` from `parent`.
    fn reach(&mut self, cell: usize, cost: f64, parent: usize) {
        if self.cost[cell] == f64::INFINITY {
            self.reached.push(cell);
        }
        self.cost[cell] = cost;
        self.parent[cell] = parent;
    }

    /// Every cell unreached, for a raster of `len` cells.
    fn reset(&mut self, len: usize) {
        if self.cost.len() != len {
            self.cost = vec![f64::INFINITY; len];
            self.parent = vec![usize::MAX; len];
        } else {
            for &cell in &self.reached {
                self.cost[cell] = f64::INFINITY;
                self.parent[cell] = usize::MAX;
            }
        }
        self.reached.clear();
        self.open.clear();
    }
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
        (ni < g.width && nj < g.height).then_some((ni, nj, step_length(g, di, dj)))
    })
}

/// The length (m) of the step `(di, dj)` to a neighbour: a diagonal step is √2 cells
/// (`hypot(1, 1)` is exactly `SQRT_2`), a straight one 1.
fn step_length(g: &crate::grid::GridGeometry, di: isize, dj: isize) -> f64 {
    let cells = if di != 0 && dj != 0 {
        std::f64::consts::SQRT_2
    } else {
        1.0
    };
    cells * g.resolution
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

    /// Cells of `geometry` occupied each with probability `density`.
    fn random_raster(
        geometry: crate::grid::GridGeometry,
        density: f64,
        rng: &mut impl rand::Rng,
    ) -> crate::grid::Grid<bool> {
        use rand::RngExt;
        let mut occupied = crate::grid::Grid::filled(geometry, false);
        occupied
            .cells
            .iter_mut()
            .for_each(|c| *c = rng.random_bool(density));
        occupied
    }

    #[test]
    fn the_scanline_fill_reaches_what_a_cell_by_cell_fill_reaches() {
        use crate::grid::GridGeometry;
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
                // Clearance 0.5: a cell is free unless it is occupied (or on the border).
                let free = FreeSpace::new(&random_raster(geometry, density, &mut rng), 0.5);
                let start = [rng.random_range(-1.0..42.0), rng.random_range(-1.0..30.0)];
                assert_eq!(
                    super::reachable(&free, start),
                    reachable_cell_by_cell(&free, start),
                    "density {density}, start {start:?}"
                );
            }
        }
    }

    #[test]
    fn a_planner_that_searched_other_rasters_finds_what_a_new_one_finds() {
        use crate::grid::GridGeometry;
        use rand::RngExt;
        let mut rng = crate::rng::stream(6, crate::rng::Channel::Goals, 0);
        let mut planner = super::PathPlanner::default();
        let (mut paths, mut found) = (0, 0);
        for k in 0..60 {
            // Rasters of three sizes in turn: the planner's arrays are reset or remade.
            let geometry = GridGeometry {
                origin: [0.0, 0.0],
                resolution: 0.5,
                width: [23, 41, 17][k % 3],
                height: [19, 29, 31][k % 3],
            };
            // Densities about where the free cells stop connecting.
            let density = [0.35, 0.5, 0.6][k % 4 % 3];
            let free = FreeSpace::new(&random_raster(geometry, density, &mut rng), 0.3);
            let size = [geometry.width as f64 * 0.5, geometry.height as f64 * 0.5];
            let mut point = || {
                [
                    rng.random_range(0.0..size[0]),
                    rng.random_range(0.0..size[1]),
                ]
            };
            let (start, goal) = (point(), point());
            let here = planner.plan(&free, start, goal);
            assert_eq!(here, super::plan_path(&free, start, goal), "raster {k}");
            // A free goal is found exactly when the fill reaches it.
            let (gi, gj) = geometry.cell_of(goal).unwrap();
            if free.is_free(gi, gj) {
                paths += 1;
                let reached = super::reachable(&free, start)[geometry.index(gi, gj)];
                assert_eq!(here.is_some(), reached, "raster {k}");
                found += usize::from(reached);
            }
        }
        // Both outcomes were tried.
        assert!(
            found >= 3 && paths - found >= 3,
            "{found} of {paths} goals reached"
        );
    }
}
