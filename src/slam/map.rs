//! The occupancy map of one particle, in gmapping's cell model: each cell counts the
//! beams that ended in it (`hits`) and that crossed or ended in it (`visits`), and sums
//! the end points that hit it, so its occupancy is `hits / visits` and its mean hit point
//! locates the surface to sub-cell accuracy.
//!
//! Cells live in 32 × 32 patches behind `Arc`: cloning a map (at resampling) copies only
//! pointers, and a patch is copied the first time a particle writes to it while shared
//! (copy-on-write). The map grows as needed in every direction.

use std::sync::Arc;

/// Cells per patch side (a power of two).
pub const PATCH_BITS: u32 = 5;
const PATCH: usize = 1 << PATCH_BITS;
const MASK: i64 = PATCH as i64 - 1;

/// One cell.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cell {
    /// Beams that ended in this cell.
    pub hits: u32,
    /// Beams that crossed or ended in this cell.
    pub visits: u32,
    /// Sum of the end points of the beams that ended here (m).
    pub sum: [f32; 2],
}

impl Cell {
    /// `hits / visits`, or `None` if never visited.
    pub fn occupancy(&self) -> Option<f64> {
        (self.visits > 0).then(|| f64::from(self.hits) / f64::from(self.visits))
    }

    /// The mean end point of the beams that hit this cell.
    pub fn mean_hit(&self) -> [f64; 2] {
        let n = f64::from(self.hits.max(1));
        [f64::from(self.sum[0]) / n, f64::from(self.sum[1]) / n]
    }
}

#[derive(Debug, Clone)]
struct Patch {
    cells: [Cell; PATCH * PATCH],
}

/// A growable occupancy map made of shared patches.
#[derive(Debug, Clone)]
pub struct OccupancyMap {
    resolution: f64,
    /// Patch coordinates of `patches[0]`.
    origin: [i64; 2],
    /// Patches along x and y.
    size: [usize; 2],
    patches: Vec<Option<Arc<Patch>>>,
}

impl OccupancyMap {
    /// An empty map with square cells of side `resolution` (m).
    pub fn new(resolution: f64) -> Self {
        Self {
            resolution,
            origin: [0, 0],
            size: [0, 0],
            patches: Vec::new(),
        }
    }

    /// Side of a cell (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The cell containing world point `p`.
    #[inline]
    pub fn cell_of(&self, p: [f64; 2]) -> [i64; 2] {
        [
            (p[0] / self.resolution).floor() as i64,
            (p[1] / self.resolution).floor() as i64,
        ]
    }

    /// World coordinates of the centre of cell `c`.
    pub fn center_of(&self, c: [i64; 2]) -> [f64; 2] {
        [
            (c[0] as f64 + 0.5) * self.resolution,
            (c[1] as f64 + 0.5) * self.resolution,
        ]
    }

    #[inline]
    fn patch_index(&self, c: [i64; 2]) -> Option<usize> {
        let px = (c[0] >> PATCH_BITS) - self.origin[0];
        let py = (c[1] >> PATCH_BITS) - self.origin[1];
        (px >= 0 && py >= 0 && (px as usize) < self.size[0] && (py as usize) < self.size[1])
            .then(|| py as usize * self.size[0] + px as usize)
    }

    #[inline]
    fn offset(c: [i64; 2]) -> usize {
        ((c[1] & MASK) as usize) * PATCH + (c[0] & MASK) as usize
    }

    /// The cell at `c`, if it was ever written.
    #[inline]
    pub fn cell(&self, c: [i64; 2]) -> Option<&Cell> {
        let patch = self.patches[self.patch_index(c)?].as_ref()?;
        Some(&patch.cells[Self::offset(c)])
    }

    /// Grows the patch array to cover patch coordinates `lo..=hi`.
    fn cover(&mut self, lo: [i64; 2], hi: [i64; 2]) {
        let (old_lo, old_hi) = if self.patches.is_empty() {
            (lo, hi)
        } else {
            (
                self.origin,
                [
                    self.origin[0] + self.size[0] as i64 - 1,
                    self.origin[1] + self.size[1] as i64 - 1,
                ],
            )
        };
        let new_lo = [old_lo[0].min(lo[0]), old_lo[1].min(lo[1])];
        let new_hi = [old_hi[0].max(hi[0]), old_hi[1].max(hi[1])];
        if !self.patches.is_empty() && new_lo == self.origin && new_hi == old_hi {
            return;
        }
        // Grow with slack so that a robot exploring steadily does not reallocate often.
        let slack = 2;
        let new_lo = if self.patches.is_empty() {
            new_lo
        } else {
            [
                new_lo[0] - slack * i64::from(new_lo[0] < self.origin[0]),
                new_lo[1] - slack * i64::from(new_lo[1] < self.origin[1]),
            ]
        };
        let new_hi = if self.patches.is_empty() {
            new_hi
        } else {
            [
                new_hi[0] + slack * i64::from(new_hi[0] > old_hi[0]),
                new_hi[1] + slack * i64::from(new_hi[1] > old_hi[1]),
            ]
        };
        let size = [
            (new_hi[0] - new_lo[0] + 1) as usize,
            (new_hi[1] - new_lo[1] + 1) as usize,
        ];
        let mut patches = vec![None; size[0] * size[1]];
        for y in 0..self.size[1] {
            for x in 0..self.size[0] {
                let (gx, gy) = (self.origin[0] + x as i64, self.origin[1] + y as i64);
                let k = (gy - new_lo[1]) as usize * size[0] + (gx - new_lo[0]) as usize;
                patches[k] = self.patches[y * self.size[0] + x].take();
            }
        }
        self.origin = new_lo;
        self.size = size;
        self.patches = patches;
    }

    /// Makes sure cells `lo..=hi` exist (growing the map) before writing them.
    pub fn reserve(&mut self, lo: [i64; 2], hi: [i64; 2]) {
        self.cover(
            [lo[0] >> PATCH_BITS, lo[1] >> PATCH_BITS],
            [hi[0] >> PATCH_BITS, hi[1] >> PATCH_BITS],
        );
    }

    /// The cell at `c` for writing: grows the map and copies a shared patch if needed.
    #[inline]
    pub fn cell_mut(&mut self, c: [i64; 2]) -> &mut Cell {
        let k = match self.patch_index(c) {
            Some(k) => k,
            None => {
                self.reserve(c, c);
                self.patch_index(c).unwrap_or(0)
            }
        };
        let patch = self.patches[k].get_or_insert_with(|| {
            Arc::new(Patch {
                cells: [Cell::default(); PATCH * PATCH],
            })
        });
        &mut Arc::make_mut(patch).cells[Self::offset(c)]
    }

    /// Updates the map with one beam from `from` to `to` (world coordinates): every cell
    /// the segment crosses is visited, and if `hit`, the end cell counts a hit at `to`.
    /// Cells are traced with Bresenham's line between the two end cells.
    pub fn integrate_beam(&mut self, from: [f64; 2], to: [f64; 2], hit: bool) {
        let (a, b) = (self.cell_of(from), self.cell_of(to));
        self.reserve(
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        );
        let (dx, dy) = ((b[0] - a[0]).abs(), -(b[1] - a[1]).abs());
        let (sx, sy) = ((b[0] - a[0]).signum(), (b[1] - a[1]).signum());
        let mut err = dx + dy;
        let mut c = a;
        while c != b {
            self.cell_mut(c).visits += 1;
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                c[0] += sx;
            }
            if e2 <= dx {
                err += dx;
                c[1] += sy;
            }
        }
        let end = self.cell_mut(b);
        if hit {
            end.hits += 1;
            end.sum[0] += to[0] as f32;
            end.sum[1] += to[1] as f32;
            end.visits += 1;
        } else {
            end.visits += 1;
        }
    }

    /// Cell bounds `(lo, hi)` of everything written, if anything was.
    pub fn bounds(&self) -> Option<([i64; 2], [i64; 2])> {
        let mut lo = [i64::MAX; 2];
        let mut hi = [i64::MIN; 2];
        for y in 0..self.size[1] {
            for x in 0..self.size[0] {
                if self.patches[y * self.size[0] + x].is_some() {
                    let (px, py) = (self.origin[0] + x as i64, self.origin[1] + y as i64);
                    lo = [lo[0].min(px << PATCH_BITS), lo[1].min(py << PATCH_BITS)];
                    hi = [
                        hi[0].max(((px + 1) << PATCH_BITS) - 1),
                        hi[1].max(((py + 1) << PATCH_BITS) - 1),
                    ];
                }
            }
        }
        (lo[0] <= hi[0]).then_some((lo, hi))
    }

    /// Number of patches this map and `other` share (the same allocation).
    pub fn shared_patches(&self, other: &OccupancyMap) -> usize {
        let mine: std::collections::HashSet<*const Patch> =
            self.patches.iter().flatten().map(Arc::as_ptr).collect();
        other
            .patches
            .iter()
            .flatten()
            .filter(|p| mine.contains(&Arc::as_ptr(p)))
            .count()
    }

    /// Number of allocated patches.
    pub fn patch_count(&self) -> usize {
        self.patches.iter().flatten().count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_beam_marks_free_cells_and_one_hit() {
        let mut m = OccupancyMap::new(0.1);
        m.integrate_beam([0.05, 0.05], [1.05, 0.05], true);
        for i in 0..10 {
            let c = m.cell([i, 0]).unwrap();
            assert_eq!((c.hits, c.visits), (0, 1), "cell {i}");
        }
        let end = m.cell([10, 0]).unwrap();
        assert_eq!((end.hits, end.visits), (1, 1));
        assert!((end.mean_hit()[0] - 1.05).abs() < 1e-6);
        assert!(m.cell([5, 1]).is_none_or(|c| c.visits == 0));
    }

    #[test]
    fn grows_in_every_direction_and_keeps_cells() {
        let mut m = OccupancyMap::new(0.05);
        m.cell_mut([0, 0]).hits = 7;
        m.cell_mut([-500, 3]).hits = 1;
        m.cell_mut([40, -900]).hits = 2;
        m.cell_mut([1000, 1000]).hits = 3;
        assert_eq!(m.cell([0, 0]).unwrap().hits, 7);
        assert_eq!(m.cell([-500, 3]).unwrap().hits, 1);
        assert_eq!(m.cell([40, -900]).unwrap().hits, 2);
        assert_eq!(m.cell([1000, 1000]).unwrap().hits, 3);
    }

    #[test]
    fn clones_share_patches_until_written() {
        let mut a = OccupancyMap::new(0.05);
        for i in 0..200 {
            a.cell_mut([i, i]).visits = 1;
        }
        let mut b = a.clone();
        assert_eq!(a.shared_patches(&b), a.patch_count());
        b.cell_mut([0, 0]).hits = 1;
        assert_eq!(a.shared_patches(&b), a.patch_count() - 1);
        assert_eq!(a.cell([0, 0]).unwrap().hits, 0);
    }
}
