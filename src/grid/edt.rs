//! Exact Euclidean distance transform in integer arithmetic (Meijster, Roerdink &
//! Hesselink, "A General Algorithm for Computing Distance Transforms in Linear Time",
//! Mathematical Morphology and its Applications to Image and Signal Processing, 2000):
//! a pass down the columns finds each cell's distance g to its column's nearest occupied
//! cell, then a pass along each row takes the lower envelope of the parabolas
//! (x − i)² + g(i)² rooted at the row's cells. O(cells), and every squared distance is an
//! exact integer until the one square root per cell.

use super::Grid;

/// For every cell, the distance (m) from its centre to the centre of the nearest cell
/// where `occupied` is true; `f64::INFINITY` everywhere if no cell is occupied.
pub fn distance_transform(occupied: &Grid<bool>) -> Grid<f64> {
    let squared = squared_distance_transform(occupied);
    Grid {
        geometry: squared.geometry,
        cells: squared
            .cells
            .into_iter()
            .map(|d| distance(d, squared.geometry.resolution))
            .collect(),
    }
}

/// The distance (m) of a cell whose squared distance is `squared` cells², on cells of
/// side `resolution`, as [`distance_transform`] gives it.
pub fn distance(squared: u64, resolution: f64) -> f64 {
    if squared == u64::MAX {
        f64::INFINITY
    } else {
        (squared as f64).sqrt() * resolution
    }
}

/// For every cell, the squared distance (cells², exact) from its centre to the centre of
/// the nearest cell where `occupied` is true; `u64::MAX` everywhere if no cell is
/// occupied.
pub fn squared_distance_transform(occupied: &Grid<bool>) -> Grid<u64> {
    let g = occupied.geometry;
    let far = (g.width + g.height) as u64;
    Grid {
        geometry: g,
        cells: squared_distances(occupied, far)
            .into_iter()
            .map(|d| if d < far * far { d } else { u64::MAX })
            .collect(),
    }
}

/// Every cell's squared distance (cells²) to the nearest occupied cell; `far²` or more
/// if none is occupied. `far`, width + height, is a column distance beyond every real
/// one, given to the cells of a column without an occupied cell: their parabolas then
/// lie above every finite one. Its square fits a `u64` for any grid in memory.
fn squared_distances(occupied: &Grid<bool>, far: u64) -> Vec<u64> {
    let w = occupied.geometry.width.max(1);
    let mut distances = column_distances(occupied, far);
    let mut envelope = Envelope::default();
    for row in distances.chunks_exact_mut(w) {
        envelope.apply(row);
    }
    distances
}

/// The first pass: each cell's distance (cells) to the nearest occupied cell of its
/// column, `far` if there is none; one sweep down the rows and one up.
fn column_distances(occupied: &Grid<bool>, far: u64) -> Vec<u64> {
    let w = occupied.geometry.width.max(1);
    let mut g: Vec<u64> = occupied
        .cells
        .iter()
        .map(|&o| if o { 0 } else { far })
        .collect();
    let rows = g.len() / w;
    // Each row from its neighbour's: `far + 1` is never kept, as every cell starts at
    // `far` or below.
    for j in 1..rows {
        let (before, row) = g.split_at_mut(j * w);
        let previous = &before[(j - 1) * w..];
        for (d, &p) in row[..w].iter_mut().zip(previous) {
            *d = (*d).min(p + 1);
        }
    }
    for j in (0..rows.saturating_sub(1)).rev() {
        let (upto, after) = g.split_at_mut((j + 1) * w);
        for (d, &n) in upto[j * w..].iter_mut().zip(&after[..w]) {
            *d = (*d).min(n + 1);
        }
    }
    g
}

/// The second pass's working arrays, kept from row to row: a copy of the row's column
/// distances, the lower envelope's parabolas (the cells they are rooted at) and where
/// each begins to be the lowest.
#[derive(Default)]
struct Envelope {
    column_distances: Vec<u64>,
    roots: Vec<usize>,
    starts: Vec<usize>,
}

impl Envelope {
    /// Replaces the column distances of one row by the row's squared distances,
    /// `min_i (x − i)² + g(i)²` at every x: the lowest parabolas found left to right,
    /// then read right to left.
    fn apply(&mut self, row: &mut [u64]) {
        let Self {
            column_distances: g,
            roots,
            starts,
        } = self;
        g.clear();
        g.extend_from_slice(row);
        let f = |x: usize, i: usize| (x.abs_diff(i) as u64).pow(2) + g[i] * g[i];
        roots.clear();
        starts.clear();
        roots.push(0);
        starts.push(0);
        for u in 1..row.len() {
            // Drop the parabolas that u's lies below where they begin to be lowest.
            while let (Some(&root), Some(&start)) = (roots.last(), starts.last()) {
                if f(start, root) <= f(start, u) {
                    break;
                }
                roots.pop();
                starts.pop();
            }
            match roots.last() {
                None => {
                    roots.push(u);
                    starts.push(0);
                }
                Some(&root) => {
                    let start = 1 + separation(g, root, u);
                    if start < row.len() {
                        roots.push(u);
                        starts.push(start);
                    }
                }
            }
        }
        let mut q = roots.len() - 1;
        for (x, d) in row.iter_mut().enumerate().rev() {
            *d = f(x, roots[q]);
            if x == starts[q] {
                q = q.saturating_sub(1);
            }
        }
    }
}

/// The last x at which the parabola rooted at `i` is at most the one rooted at `u > i`:
/// `⌊(u² − i² + g(u)² − g(i)²) / 2(u − i)⌋`. Where it is used, the parabola at `i` is the
/// lower one at the x where it begins to be lowest, so the numerator is at least
/// 2(u − i) times that x: never negative.
fn separation(g: &[u64], i: usize, u: usize) -> usize {
    let (i2, u2) = ((i * i) as u64, (u * u) as u64);
    ((u2 + g[u] * g[u]) - (i2 + g[i] * g[i])) as usize / (2 * (u - i))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;

    /// The distance transform by trying every occupied cell, in the same arithmetic: the
    /// exact squared distance in cells, one square root, times the resolution.
    fn brute_force(occupied: &Grid<bool>) -> Vec<f64> {
        let g = occupied.geometry;
        let mut out = Vec::new();
        for j in 0..g.height {
            for i in 0..g.width {
                let mut best = u64::MAX;
                for jj in 0..g.height {
                    for ii in 0..g.width {
                        if *occupied.get(ii, jj) {
                            let d2 = (i.abs_diff(ii).pow(2) + j.abs_diff(jj).pow(2)) as u64;
                            best = best.min(d2);
                        }
                    }
                }
                out.push(match best {
                    u64::MAX => f64::INFINITY,
                    d2 => (d2 as f64).sqrt() * g.resolution,
                });
            }
        }
        out
    }

    #[test]
    fn equals_the_brute_force_to_the_bit_on_every_shape_and_density() {
        for (width, height) in [(23, 17), (1, 40), (40, 1), (1, 1), (64, 3), (5, 31)] {
            let geometry = GridGeometry {
                origin: [0.0, 0.0],
                resolution: 0.05,
                width,
                height,
            };
            // Scattered cells, sparse enough to leave rows and columns empty; one corner.
            let patterns: [&dyn Fn(usize) -> bool; 5] = [
                &|k| (k * 7919) % 3 == 0,
                &|k| (k * 7919) % 17 == 0 && k % 5 != 1,
                &|k| (k * 7919) % 61 == 0,
                &|k| k == width * height - 1,
                &|_| true,
            ];
            for (p, pattern) in patterns.iter().enumerate() {
                let mut occupied = Grid::filled(geometry, false);
                for (k, c) in occupied.cells.iter_mut().enumerate() {
                    *c = pattern(k);
                }
                let fast = distance_transform(&occupied);
                let slow = brute_force(&occupied);
                for (k, (a, b)) in fast.cells.iter().zip(&slow).enumerate() {
                    assert_eq!(
                        a.to_bits(),
                        b.to_bits(),
                        "{width}×{height}, pattern {p}, cell {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn empty_grid_is_infinitely_far() {
        let geometry = GridGeometry::covering([0.0, 0.0], [1.0, 1.0], 0.25);
        let d = distance_transform(&Grid::filled(geometry, false));
        assert!(d.cells.iter().all(|v| v.is_infinite()));
    }
}
