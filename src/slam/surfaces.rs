//! What the likelihood reads of a map patch: the mean hit point and surface direction of
//! each cell a beam ended in, stored for those cells only (a wall crossing a 32 × 32
//! patch is hit in a few dozen of its 1024 cells), with a bit mask of the surfaces. A
//! patch's surfaces copied for a particle (copy-on-write) are then 2 KB of slots and
//! 28 bytes per cell hit, not 28 KB.

use std::sync::atomic::{AtomicUsize, Ordering};

/// A patch is `2^PATCH_BITS` cells on a side.
pub const PATCH_BITS: u32 = 5;
/// Cells per patch side.
pub(super) const PATCH: usize = 1 << PATCH_BITS;

/// Directions summed in a cell must agree this much (length of the mean unit vector of
/// doubled angles) for the cell to have a surface direction.
const DIRECTION_AGREEMENT: f32 = 0.7;

/// The surfaces of every patch alive in the process, and the bytes they hold: what the
/// memory budget counts of them.
static LIVE_SURFACES: AtomicUsize = AtomicUsize::new(0);
static LIVE_SURFACE_BYTES: AtomicUsize = AtomicUsize::new(0);

/// The surfaces of every patch alive in the process, and the bytes they hold.
pub(super) fn live_surfaces() -> (usize, usize) {
    (
        LIVE_SURFACES.load(Ordering::Relaxed),
        LIVE_SURFACE_BYTES.load(Ordering::Relaxed),
    )
}

/// What the likelihood reads of a cell: 16 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Surface {
    /// Mean of the end points of the beams that ended here (m), updated incrementally.
    pub mean: [f32; 2],
    /// The unit doubled-angle direction of the surface, or zero if the directions seen
    /// disagree (a corner) or none was seen.
    pub direction: [f32; 2],
}

impl Surface {
    /// Moves the mean hit point towards `p`, the cell's `hits`-th hit.
    #[inline]
    pub(super) fn add_hit(&mut self, p: [f64; 2], hits: u32) {
        let n = hits as f32;
        self.mean[0] += (p[0] as f32 - self.mean[0]) / n;
        self.mean[1] += (p[1] as f32 - self.mean[1]) / n;
    }

    /// Squared distance from `e` to the surface: to the line through the mean hit point
    /// along the surface direction if known, else to the mean hit point.
    #[inline]
    pub(super) fn distance2(&self, e: [f32; 2]) -> f32 {
        let v = [e[0] - self.mean[0], e[1] - self.mean[1]];
        let r2 = v[0] * v[0] + v[1] * v[1];
        let [c, s] = self.direction;
        // With t = (cos φ, sin φ): (t·v)² = (|v|² + cos 2φ (vx² − vy²) + 2 sin 2φ vx vy) / 2.
        let along2 = 0.5 * (r2 + c * (v[0] * v[0] - v[1] * v[1]) + 2.0 * s * v[0] * v[1]);
        (r2 - along2).max(0.0)
    }
}

/// The surface directions seen in one cell, summed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Headings {
    /// Sum of the directions as unit vectors of twice the angle (`cos 2φ, sin 2φ`), so
    /// that φ and φ + π add up.
    sum: [f32; 2],
    /// Number of directions summed.
    count: u16,
}

impl Headings {
    /// Adds the direction `φ` of a surface seen in the cell; returns the cell's surface
    /// direction: the unit mean of the doubled angles, or zero where they disagree.
    #[inline]
    pub(super) fn add(&mut self, phi: f64) -> [f32; 2] {
        let (s, c) = (2.0 * phi).sin_cos();
        self.sum[0] += c as f32;
        self.sum[1] += s as f32;
        self.count = self.count.saturating_add(1);
        let norm = self.sum[0].hypot(self.sum[1]);
        // Directions that agree give a long sum; a corner's cancel out.
        if norm >= DIRECTION_AGREEMENT * f32::from(self.count) {
            [self.sum[0] / norm, self.sum[1] / norm]
        } else {
            [0.0, 0.0]
        }
    }
}

/// The surfaces of one patch's cells (cell `k` is at row `k / PATCH`, column
/// `k % PATCH`), stored only for the cells a beam ended in (or marked a surface), in the
/// order they were first hit: per cell, its place among them, 0 (an empty surface) if
/// not stored.
#[derive(Debug)]
pub(super) struct Surfaces {
    /// Per row, bit x set iff cell x of the row is a surface.
    marks: [u32; PATCH],
    /// Per cell, its place in `surfaces` and `headings`; 0 if not stored.
    slots: [u16; PATCH * PATCH],
    /// An empty surface, then the stored cells' mean hit points and directions.
    surfaces: Vec<Surface>,
    /// No directions, then the stored cells' directions summed.
    headings: Vec<Headings>,
}

impl Surfaces {
    pub(super) fn new() -> Self {
        let empty = Self {
            marks: [0; PATCH],
            slots: [0; PATCH * PATCH],
            surfaces: vec![Surface::default()],
            headings: vec![Headings::default()],
        };
        LIVE_SURFACES.fetch_add(1, Ordering::Relaxed);
        LIVE_SURFACE_BYTES.fetch_add(empty.heap(), Ordering::Relaxed);
        empty
    }

    /// Bytes on the heap.
    fn heap(&self) -> usize {
        self.surfaces.capacity() * size_of::<Surface>()
            + self.headings.capacity() * size_of::<Headings>()
    }

    /// The surface of cell `k`, if stored.
    #[inline]
    pub(super) fn get(&self, k: usize) -> Option<&Surface> {
        let slot = usize::from(self.slots[k]);
        (slot != 0).then(|| &self.surfaces[slot])
    }

    /// The surface and directions of cell `k`, stored (empty) first if they were not.
    pub(super) fn entry(&mut self, k: usize) -> (&mut Surface, &mut Headings) {
        if self.slots[k] == 0 {
            let heap = self.heap();
            // At most 1 + PATCH² entries: every slot fits a u16.
            self.slots[k] = self.surfaces.len() as u16;
            self.surfaces.push(Surface::default());
            self.headings.push(Headings::default());
            LIVE_SURFACE_BYTES.fetch_add(self.heap() - heap, Ordering::Relaxed);
        }
        let slot = usize::from(self.slots[k]);
        (&mut self.surfaces[slot], &mut self.headings[slot])
    }

    /// Whether cell `k` is marked a surface.
    #[inline]
    pub(super) fn is_marked(&self, k: usize) -> bool {
        self.marks[k / PATCH] & (1 << (k % PATCH)) != 0
    }

    /// Marks cell `k` a surface or not (a surface is stored).
    pub(super) fn mark(&mut self, k: usize, surface: bool) {
        if surface {
            self.entry(k);
            self.marks[k / PATCH] |= 1 << (k % PATCH);
        } else {
            self.marks[k / PATCH] &= !(1 << (k % PATCH));
        }
    }

    /// Squared distance from `e` to the nearest surface among the 3 × 3 cells around
    /// cell (x, y), which are all inside this patch (infinite if none). All nine
    /// distances are computed and the non-surface ones masked out (a cell not stored
    /// reads the empty surface): no data-dependent branch for the processor to
    /// mispredict.
    #[inline]
    pub(super) fn nearest_surface(&self, x: usize, y: usize, e: [f32; 2]) -> f32 {
        let mut best = f32::INFINITY;
        for row in y - 1..=y + 1 {
            let marks = self.marks[row] >> (x - 1);
            for (b, &slot) in self.slots[row * PATCH + x - 1..][..3].iter().enumerate() {
                let d = self.surfaces[usize::from(slot)].distance2(e);
                best = if marks & (1 << b) != 0 {
                    best.min(d)
                } else {
                    best
                };
            }
        }
        best
    }
}

impl Clone for Surfaces {
    fn clone(&self) -> Self {
        let copy = Self {
            marks: self.marks,
            slots: self.slots,
            surfaces: self.surfaces.clone(),
            headings: self.headings.clone(),
        };
        LIVE_SURFACES.fetch_add(1, Ordering::Relaxed);
        LIVE_SURFACE_BYTES.fetch_add(copy.heap(), Ordering::Relaxed);
        copy
    }
}

impl Drop for Surfaces {
    fn drop(&mut self) {
        LIVE_SURFACES.fetch_sub(1, Ordering::Relaxed);
        LIVE_SURFACE_BYTES.fetch_sub(self.heap(), Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense layout these replace: every cell's surface, and the marks.
    fn dense(cells: &[(usize, Surface, bool)]) -> (Vec<Surface>, Vec<bool>) {
        let mut surfaces = vec![Surface::default(); PATCH * PATCH];
        let mut marks = vec![false; PATCH * PATCH];
        for &(k, s, m) in cells {
            surfaces[k] = s;
            marks[k] = m;
        }
        (surfaces, marks)
    }

    #[test]
    fn the_stored_cells_read_back_as_a_dense_patch_would_in_any_order_of_storing() {
        // Cells stored in a scrambled order, some marked, across rows and row edges.
        let cells: Vec<(usize, Surface, bool)> = (0..300)
            .map(|n| {
                let k = (n * 7919 + 13) % (PATCH * PATCH);
                let s = Surface {
                    mean: [n as f32 * 0.01, k as f32 * 0.002],
                    direction: if n % 3 == 0 { [0.6, 0.8] } else { [0.0, 0.0] },
                };
                (k, s, n % 4 != 1)
            })
            .collect();
        let mut sparse = Surfaces::new();
        for &(k, s, m) in &cells {
            *sparse.entry(k).0 = s;
            sparse.mark(k, m);
        }
        let (surfaces, marks) = dense(&cells);
        for k in 0..PATCH * PATCH {
            let stored = cells.iter().any(|c| c.0 == k);
            assert_eq!(
                sparse.get(k).copied(),
                stored.then_some(surfaces[k]),
                "cell {k}"
            );
            assert_eq!(sparse.is_marked(k), marks[k], "cell {k}");
        }
        for y in 1..PATCH - 1 {
            for x in 1..PATCH - 1 {
                let e = [x as f32 * 0.05 + 0.013, y as f32 * 0.05 - 0.007];
                let mut best = f32::INFINITY;
                for row in y - 1..=y + 1 {
                    for column in x - 1..=x + 1 {
                        let k = row * PATCH + column;
                        if marks[k] {
                            best = best.min(surfaces[k].distance2(e));
                        }
                    }
                }
                assert_eq!(sparse.nearest_surface(x, y, e).to_bits(), best.to_bits());
            }
        }
        let copy = sparse.clone();
        assert_eq!(copy.surfaces, sparse.surfaces);
        assert_eq!(copy.slots, sparse.slots);
    }
}
