//! Exact Euclidean distance transform (Felzenszwalb & Huttenlocher, "Distance Transforms
//! of Sampled Functions", Theory of Computing 8, 2012): two passes of the 1-D lower
//! envelope of parabolas, O(cells). On a binary image the first pass is a plain
//! distance along each column, swept without parabolas.

use super::Grid;

/// For every cell, the distance (m) from its centre to the centre of the nearest cell
/// where `occupied` is true; `f64::INFINITY` everywhere if no cell is occupied.
pub fn distance_transform(occupied: &Grid<bool>) -> Grid<f64> {
    let g = occupied.geometry;
    let w = g.width;
    let mut sq = column_pass(occupied);
    let mut line = Vec::new();
    let mut out = Vec::new();
    for j in 0..g.height {
        let row = &mut sq[j * w..(j + 1) * w];
        line.clear();
        line.extend_from_slice(row);
        lower_envelope(&line, &mut out);
        row.copy_from_slice(&out);
    }
    Grid {
        geometry: g,
        cells: sq.into_iter().map(|d| d.sqrt() * g.resolution).collect(),
    }
}

/// The first pass, down the columns: for the function that is 0 on occupied cells and
/// ∞ elsewhere, the lower envelope is the squared distance (cells²) to the nearest
/// occupied cell of the column, found here by one sweep down and one up, row by row.
fn column_pass(occupied: &Grid<bool>) -> Vec<f64> {
    let w = occupied.geometry.width;
    let mut sq = vec![f64::INFINITY; occupied.cells.len()];
    let rows = occupied.cells.chunks_exact(w.max(1)).enumerate();
    sweep(rows.clone(), &mut sq);
    sweep(rows.rev(), &mut sq);
    sq
}

/// One sweep of [`column_pass`] over `rows` (index, cells) in the order given: each cell's
/// squared distance to the nearest occupied cell of its column met so far, if nearer.
fn sweep<'a>(rows: impl Iterator<Item = (usize, &'a [bool])>, sq: &mut [f64]) {
    let mut nearest: Vec<Option<usize>> = Vec::new();
    for (j, row) in rows {
        nearest.resize(row.len(), None);
        for (i, &o) in row.iter().enumerate() {
            if o {
                nearest[i] = Some(j);
            }
            if let Some(p) = nearest[i] {
                let d = j.abs_diff(p) as f64;
                let cell = &mut sq[j * row.len() + i];
                *cell = cell.min(d * d);
            }
        }
    }
}

/// `out[q] = min_p (q − p)² + f[p]` over the sampled function `f` (cells as unit steps).
fn lower_envelope(f: &[f64], out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, f64::INFINITY);
    let mut vertices: Vec<usize> = Vec::with_capacity(n);
    let mut bounds: Vec<f64> = Vec::with_capacity(n + 1);
    for q in (0..n).filter(|&q| f[q].is_finite()) {
        while let Some(&v) = vertices.last() {
            let s = intersection(f, v, q);
            if s <= *bounds.last().unwrap_or(&f64::NEG_INFINITY) {
                vertices.pop();
                bounds.pop();
            } else {
                bounds.push(s);
                break;
            }
        }
        if vertices.is_empty() {
            bounds.clear();
            bounds.push(f64::NEG_INFINITY);
        }
        vertices.push(q);
    }
    if vertices.is_empty() {
        return;
    }
    bounds.push(f64::INFINITY);
    let mut k = 0;
    for (q, slot) in out.iter_mut().enumerate() {
        while bounds[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - vertices[k] as f64;
        *slot = d * d + f[vertices[k]];
    }
}

/// Abscissa where the parabolas rooted at `p` and `q` (p < q) meet.
fn intersection(f: &[f64], p: usize, q: usize) -> f64 {
    let (p2, q2) = ((p * p) as f64, (q * q) as f64);
    ((f[q] + q2) - (f[p] + p2)) / (2.0 * (q as f64 - p as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;

    #[test]
    fn matches_brute_force() {
        let geometry = GridGeometry {
            origin: [0.0, 0.0],
            resolution: 0.5,
            width: 23,
            height: 17,
        };
        let mut occ = Grid::filled(geometry, false);
        for (k, c) in occ.cells.iter_mut().enumerate() {
            *c = (k * 7919) % 31 == 0;
        }
        let d = distance_transform(&occ);
        for j in 0..geometry.height {
            for i in 0..geometry.width {
                let mut best = f64::INFINITY;
                for jj in 0..geometry.height {
                    for ii in 0..geometry.width {
                        if *occ.get(ii, jj) {
                            let (dx, dy) = (ii as f64 - i as f64, jj as f64 - j as f64);
                            best = best.min(dx.hypot(dy) * 0.5);
                        }
                    }
                }
                assert!((d.get(i, j) - best).abs() < 1e-9, "cell {i},{j}");
            }
        }
    }

    #[test]
    fn the_column_sweeps_give_the_lower_envelope_of_each_column_to_the_bit() {
        let geometry = GridGeometry {
            origin: [0.0, 0.0],
            resolution: 1.0,
            width: 19,
            height: 37,
        };
        for density in [0, 3, 17, 61] {
            let mut occ = Grid::filled(geometry, false);
            for (k, c) in occ.cells.iter_mut().enumerate() {
                *c = density > 0 && (k * 7919) % density == 0 && k % 5 != 1;
            }
            let sq = column_pass(&occ);
            let mut out = Vec::new();
            for i in 0..geometry.width {
                let column: Vec<f64> = (0..geometry.height)
                    .map(|j| if *occ.get(i, j) { 0.0 } else { f64::INFINITY })
                    .collect();
                lower_envelope(&column, &mut out);
                for (j, value) in out.iter().enumerate() {
                    let swept = sq[geometry.index(i, j)];
                    assert_eq!(
                        swept.to_bits(),
                        value.to_bits(),
                        "density {density}, {i},{j}"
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
