//! The occupancy map of one particle, in gmapping's cell model: each cell counts the
//! beams that ended in it (`hits`) and that crossed or ended in it (`visits`), and sums
//! the end points that hit it, so its occupancy is `hits / visits` and its mean hit point
//! locates the surface to sub-cell accuracy.
//!
//! Cells live in 32 × 32 patches of two parts behind `Arc`, the counts and the surfaces
//! (of the cells hit): cloning a map (at resampling) copies only pointers, and a part
//! is copied the first time a particle writes to it while shared (copy-on-write). The
//! map grows as needed in every direction.

pub use super::surfaces::PATCH_BITS;
use super::surfaces::{live_surfaces, Surface, Surfaces, PATCH};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

const MASK: i64 = PATCH as i64 - 1;

/// One cell's counts (8 bytes: the Bresenham trace of every beam reads and writes only
/// these; the mean hit point and surface direction, which the likelihood reads, and the
/// directions summed, which only a hit changes, are kept apart, for the cells hit).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cell {
    /// Beams that ended in this cell.
    pub hits: u32,
    /// Beams that crossed or ended in this cell.
    pub visits: u32,
}

impl Cell {
    /// `hits / visits`, or `None` if never visited.
    pub fn occupancy(&self) -> Option<f64> {
        (self.visits > 0).then(|| f64::from(self.hits) / f64::from(self.visits))
    }

    /// Whether this cell is a surface: hit, and `hits / visits > threshold`.
    #[inline]
    pub fn is_surface(&self, threshold: f32) -> bool {
        self.hits > 0 && self.hits as f32 > threshold * self.visits as f32
    }
}

/// `⌊v⌋` of a single-precision value, clamped to about the range of `i32` beyond it (no
/// map reaches it; the subtraction is in i64, so it cannot overflow there). `t as f32`
/// is exact: below 2^24 every integer is a float, above it every float is an integer.
#[inline]
fn floor_f32(v: f32) -> i64 {
    let t = v as i32;
    i64::from(t) - i64::from(t as f32 > v)
}

/// `⌊v⌋` without a libm call (the baseline x86-64 target has no SSE4.1 `roundsd`).
#[inline]
fn floor(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

/// Patch counts alive in the process, in every map (a clone shares them; a write to a
/// shared one copies it): with [`live_surfaces`], what the memory budget counts of the
/// filters' maps.
static LIVE_COUNTS: AtomicUsize = AtomicUsize::new(0);

/// The patches of every map alive in the process, and the bytes their parts hold.
pub fn live_patches() -> (usize, usize) {
    let counts = LIVE_COUNTS.load(Ordering::Relaxed);
    let (surfaces, heap) = live_surfaces();
    let bytes = counts * size_of::<Counts>() + surfaces * size_of::<Surfaces>() + heap;
    (counts, bytes)
}

/// A square of `PATCH × PATCH` cells in two parts, each shared between maps until one
/// writes it: the counts, which every beam crossing the patch writes, and the surfaces,
/// which only a beam ending in a hit writes (or one that makes a cell stop being a
/// surface), absent until the first hit. So a particle's map that a scan only crosses
/// copies 8 KB of a patch, and one that a scan hits copies besides 2 KB and 28 bytes
/// per cell ever hit (a few dozen), not 28 KB.
#[derive(Debug, Clone)]
struct Patch {
    counts: Arc<Counts>,
    surfaces: Option<Arc<Surfaces>>,
}

/// Every cell's hits and visits.
#[derive(Debug)]
struct Counts([Cell; PATCH * PATCH]);

impl Counts {
    fn new() -> Self {
        LIVE_COUNTS.fetch_add(1, Ordering::Relaxed);
        Self([Cell::default(); PATCH * PATCH])
    }
}

impl Clone for Counts {
    fn clone(&self) -> Self {
        LIVE_COUNTS.fetch_add(1, Ordering::Relaxed);
        Self(self.0)
    }
}

impl Drop for Counts {
    fn drop(&mut self) {
        LIVE_COUNTS.fetch_sub(1, Ordering::Relaxed);
    }
}

impl Patch {
    fn new() -> Self {
        Self {
            counts: Arc::new(Counts::new()),
            surfaces: None,
        }
    }

    /// The patch opened for writing: its counts unshared, its surfaces unshared (or
    /// made) only when written.
    #[inline]
    fn writing(&mut self) -> Writing<'_> {
        Writing {
            cells: &mut Arc::make_mut(&mut self.counts).0,
            surfaces: &mut self.surfaces,
        }
    }
}

/// A patch being written: its own counts, and its surfaces to unshare when written.
struct Writing<'a> {
    cells: &'a mut [Cell; PATCH * PATCH],
    surfaces: &'a mut Option<Arc<Surfaces>>,
}

impl Writing<'_> {
    /// The surfaces, unshared (made at the first hit).
    #[inline]
    fn surfaces(&mut self) -> &mut Surfaces {
        Arc::make_mut(
            self.surfaces
                .get_or_insert_with(|| Arc::new(Surfaces::new())),
        )
    }

    /// Recomputes the surface flag of cell `k`, writing the surfaces only if it changes.
    #[inline]
    fn refresh(&mut self, k: usize, threshold: f32) {
        let surface = self.cells[k].is_surface(threshold);
        let marked = self.surfaces.as_ref().is_some_and(|s| s.is_marked(k));
        if surface != marked {
            self.surfaces().mark(k, surface);
        }
    }
}

/// A growable occupancy map made of shared patches.
#[derive(Debug, Clone)]
pub struct OccupancyMap {
    resolution: f64,
    inv_resolution: f64,
    threshold: f32,
    /// Patch coordinates of `patches[0]`.
    origin: [i64; 2],
    /// Patches along x and y.
    size: [usize; 2],
    patches: Vec<Option<Patch>>,
}

impl OccupancyMap {
    /// An empty map with square cells of side `resolution` (m), where a cell is a
    /// surface when `hits / visits > threshold`.
    pub fn new(resolution: f64, threshold: f64) -> Self {
        Self {
            resolution,
            inv_resolution: 1.0 / resolution,
            threshold: threshold as f32,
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
            floor(p[0] * self.inv_resolution),
            floor(p[1] * self.inv_resolution),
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
        Some(&patch.counts.0[Self::offset(c)])
    }

    /// The mean hit point and surface direction of cell `c`, if a beam ever ended in it.
    pub fn surface(&self, c: [i64; 2]) -> Option<&Surface> {
        let patch = self.patches[self.patch_index(c)?].as_ref()?;
        patch.surfaces.as_ref()?.get(Self::offset(c))
    }

    /// The surfaces of the patch holding cell `c`, if any.
    #[inline]
    fn surfaces_at(&self, c: [i64; 2]) -> Option<&Surfaces> {
        let patch = self.patches[self.patch_index(c)?].as_ref()?;
        patch.surfaces.as_deref()
    }

    /// Squared distance from `e` to the nearest surface among the 3 × 3 cells around the
    /// cell of `e` (gmapping's windowed likelihood field, evaluated where needed, with
    /// point-to-line distances); infinite if no surface is there.
    #[inline]
    pub fn nearest_surface(&self, ef: [f32; 2]) -> f32 {
        let inv = self.inv_resolution as f32;
        let c = [floor_f32(ef[0] * inv), floor_f32(ef[1] * inv)];
        let (lx, ly) = ((c[0] & MASK) as usize, (c[1] & MASK) as usize);
        if lx > 0 && lx < PATCH - 1 && ly > 0 && ly < PATCH - 1 {
            // The window lies inside one patch: one look-up.
            return match self.surfaces_at(c) {
                Some(surfaces) => surfaces.nearest_surface(lx, ly, ef),
                None => f32::INFINITY,
            };
        }
        let mut best = f32::INFINITY;
        for dy in -1..=1 {
            for dx in -1..=1 {
                let n = [c[0] + dx, c[1] + dy];
                if let Some(surfaces) = self.surfaces_at(n) {
                    let o = Self::offset(n);
                    // A cell marked a surface is stored.
                    if let Some(surface) = surfaces.get(o).filter(|_| surfaces.is_marked(o)) {
                        best = best.min(surface.distance2(ef));
                    }
                }
            }
        }
        best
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

    /// Changes the cell at `c` with `f`: grows the map and copies a shared patch if
    /// needed.
    pub fn modify(&mut self, c: [i64; 2], f: impl FnOnce(&mut Cell)) {
        self.reserve(c, c);
        let threshold = self.threshold;
        let mut patch = self.patch_mut(c);
        let o = Self::offset(c);
        f(&mut patch.cells[o]);
        patch.refresh(o, threshold);
    }

    /// Updates the map with one beam from `from` to `to` (world coordinates): every cell
    /// the segment crosses is visited, and if `hit`, the end cell counts a hit at `to` on
    /// a surface of world direction `direction` (rad, modulo π) if known.
    /// Cells are traced with Bresenham's line between the two end cells, in one pass that
    /// unshares a patch once per run of cells inside it, not once per cell.
    pub fn integrate_beam(
        &mut self,
        from: [f64; 2],
        to: [f64; 2],
        hit: bool,
        direction: Option<f64>,
    ) {
        let (a, b) = (self.cell_of(from), self.cell_of(to));
        self.reserve(
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        );
        let (dx, dy) = ((b[0] - a[0]).abs(), -(b[1] - a[1]).abs());
        let (sx, sy) = ((b[0] - a[0]).signum(), (b[1] - a[1]).signum());
        let threshold = self.threshold;
        let mut err = dx + dy;
        let mut c = a;
        let mut run = [c[0] >> PATCH_BITS, c[1] >> PATCH_BITS];
        let mut patch = self.patch_mut(c);
        loop {
            let o = Self::offset(c);
            patch.cells[o].visits += 1;
            let end = c == b;
            if end && hit {
                patch.cells[o].hits += 1;
                let hits = patch.cells[o].hits;
                let (surface, headings) = patch.surfaces().entry(o);
                surface.add_hit(to, hits);
                if let Some(phi) = direction {
                    surface.direction = headings.add(phi);
                }
            }
            // A cell never hit is no surface before or after: nothing to refresh.
            if patch.cells[o].hits > 0 {
                patch.refresh(o, threshold);
            }
            if end {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                c[0] += sx;
            }
            if e2 <= dx {
                err += dx;
                c[1] += sy;
            }
            let here = [c[0] >> PATCH_BITS, c[1] >> PATCH_BITS];
            if here != run {
                run = here;
                patch = self.patch_mut(c);
            }
        }
    }

    /// The patch holding cell `c` (which [`OccupancyMap::reserve`] has covered), created
    /// or opened for writing.
    #[inline]
    fn patch_mut(&mut self, c: [i64; 2]) -> Writing<'_> {
        let k = self.patch_index(c).unwrap_or(0);
        self.patches[k].get_or_insert_with(Patch::new).writing()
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

    /// Number of patches whose counts this map and `other` share (the same allocation).
    pub fn shared_patches(&self, other: &OccupancyMap) -> usize {
        let mine: std::collections::HashSet<*const Counts> = self
            .patches
            .iter()
            .flatten()
            .map(|p| Arc::as_ptr(&p.counts))
            .collect();
        other
            .patches
            .iter()
            .flatten()
            .filter(|p| mine.contains(&Arc::as_ptr(&p.counts)))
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
        let mut m = OccupancyMap::new(0.1, 0.25);
        m.integrate_beam([0.05, 0.05], [1.05, 0.05], true, None);
        for i in 0..10 {
            let c = m.cell([i, 0]).unwrap();
            assert_eq!((c.hits, c.visits), (0, 1), "cell {i}");
        }
        let end = m.cell([10, 0]).unwrap();
        assert_eq!((end.hits, end.visits), (1, 1));
        assert!((m.surface([10, 0]).unwrap().mean[0] - 1.05).abs() < 1e-6);
        assert!(m.cell([5, 1]).is_none_or(|c| c.visits == 0));
    }

    #[test]
    fn the_single_precision_floor_is_the_floor() {
        let mut values = vec![
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            16_777_216.0,
            -16_777_217.0,
        ];
        for k in -2000..2000 {
            let v = k as f32 * 0.37;
            values.extend([v, v.next_up(), v.next_down()]);
        }
        for v in values {
            assert_eq!(floor_f32(v), f64::from(v).floor() as i64, "{v}");
        }
    }

    #[test]
    fn grows_in_every_direction_and_keeps_cells() {
        let mut m = OccupancyMap::new(0.05, 0.25);
        m.modify([0, 0], |c| c.hits = 7);
        m.modify([-500, 3], |c| c.hits = 1);
        m.modify([40, -900], |c| c.hits = 2);
        m.modify([1000, 1000], |c| c.hits = 3);
        assert_eq!(m.cell([0, 0]).unwrap().hits, 7);
        assert_eq!(m.cell([-500, 3]).unwrap().hits, 1);
        assert_eq!(m.cell([40, -900]).unwrap().hits, 2);
        assert_eq!(m.cell([1000, 1000]).unwrap().hits, 3);
    }

    #[test]
    fn clones_share_patches_until_written() {
        let mut a = OccupancyMap::new(0.05, 0.25);
        for i in 0..200 {
            a.modify([i, i], |c| c.visits = 1);
        }
        let mut b = a.clone();
        assert_eq!(a.shared_patches(&b), a.patch_count());
        b.modify([0, 0], |c| c.hits = 1);
        assert_eq!(a.shared_patches(&b), a.patch_count() - 1);
        assert_eq!(a.cell([0, 0]).unwrap().hits, 0);
    }

    #[test]
    fn a_beam_that_only_crosses_a_shared_patch_copies_its_counts_not_its_surfaces() {
        let mut a = OccupancyMap::new(0.05, 0.25);
        // A hit at cell (20, 0), in the patch of cells 0..32 × 0..32.
        a.integrate_beam([0.01, 0.01], [1.01, 0.01], true, None);
        let mut b = a.clone();
        // Up through cell column 5 of that patch, ending beyond it, without a hit.
        b.integrate_beam([0.26, -2.0], [0.26, 3.0], false, None);
        let parts = |m: &OccupancyMap| {
            let p = m.patches[m.patch_index([0, 0]).unwrap()].as_ref().unwrap();
            (p.counts.clone(), p.surfaces.clone().unwrap())
        };
        let ((counts_a, surfaces_a), (counts_b, surfaces_b)) = (parts(&a), parts(&b));
        assert!(!Arc::ptr_eq(&counts_a, &counts_b));
        assert!(Arc::ptr_eq(&surfaces_a, &surfaces_b));
        assert_eq!(a.cell([5, 0]).unwrap().visits, 1);
        assert_eq!(b.cell([5, 0]).unwrap().visits, 2);
        // A hit in the patch copies its surfaces too, and leaves the other map's alone.
        b.integrate_beam([0.26, -2.0], [0.26, 0.51], true, None);
        let (_, surfaces_b) = parts(&b);
        assert!(!Arc::ptr_eq(&surfaces_a, &surfaces_b));
        assert!(b.surface([5, 10]).unwrap().mean[1] > 0.5);
        assert!(a.surface([5, 10]).is_none());
        assert_eq!(a.nearest_surface([0.26, 0.51]), f32::INFINITY);
        assert!(b.nearest_surface([0.26, 0.51]) < 1e-6);
    }
}
