//! Regular square grids over the plane: their geometry, rasterisation of a world, and
//! the exact Euclidean distance transform used for path planning (and likelihood fields).

pub mod edt;

pub use edt::{distance, distance_transform, squared_distance_transform};

use serde::{Deserialize, Serialize};

/// Where a grid lies: cell `(0, 0)` has its lower-left corner at `origin`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridGeometry {
    /// World coordinates of the lower-left corner of cell (0, 0) (m).
    pub origin: [f64; 2],
    /// Side of a cell (m).
    pub resolution: f64,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
}

impl GridGeometry {
    /// Cells needed to cover the rectangle `min`–`max` at `resolution`.
    pub fn covering(min: [f64; 2], max: [f64; 2], resolution: f64) -> Self {
        let cells = |extent: f64| ((extent / resolution) - 1e-9).ceil().max(1.0) as usize;
        Self {
            origin: min,
            resolution,
            width: cells(max[0] - min[0]),
            height: cells(max[1] - min[1]),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row-major index of cell `(i, j)`.
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.width + i
    }

    /// The cell containing world point `p`, if inside the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let i = ((p[0] - self.origin[0]) / self.resolution).floor();
        let j = ((p[1] - self.origin[1]) / self.resolution).floor();
        let inside =
            i >= 0.0 && j >= 0.0 && (i as usize) < self.width && (j as usize) < self.height;
        inside.then_some((i as usize, j as usize))
    }

    /// World coordinates of the centre of cell `(i, j)`.
    pub fn center_of(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.origin[0] + (i as f64 + 0.5) * self.resolution,
            self.origin[1] + (j as f64 + 0.5) * self.resolution,
        ]
    }
}

/// A grid of values, row-major from the bottom row (`j = 0`) up.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<T> {
    /// Placement and size.
    pub geometry: GridGeometry,
    /// `geometry.len()` values.
    pub cells: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// A grid with every cell set to `value`.
    pub fn filled(geometry: GridGeometry, value: T) -> Self {
        Self {
            cells: vec![value; geometry.len()],
            geometry,
        }
    }

    /// The value of cell `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> &T {
        &self.cells[self.geometry.index(i, j)]
    }

    /// The value at world point `p`, if inside the grid.
    pub fn at(&self, p: [f64; 2]) -> Option<&T> {
        self.geometry.cell_of(p).map(|(i, j)| self.get(i, j))
    }
}
