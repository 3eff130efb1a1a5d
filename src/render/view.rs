//! World-to-pixel mapping shared by the drawings: `scale` pixels per metre, a margin,
//! y up in the world and down in the image.

/// Pixels around the drawn area.
pub const MARGIN: f64 = 24.0;

/// The mapping of a world rectangle `[min, max]`.
#[derive(Debug, Clone, Copy)]
pub struct View {
    scale: f64,
    min: [f64; 2],
    max: [f64; 2],
}

impl View {
    /// The view of `[min, max]` at `scale` pixels per metre.
    pub fn new(min: [f64; 2], max: [f64; 2], scale: f64) -> Self {
        Self { scale, min, max }
    }

    /// Pixels per metre.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Image size `[width, height]` in pixels.
    pub fn size(&self) -> [usize; 2] {
        [
            ((self.max[0] - self.min[0]) * self.scale + 2.0 * MARGIN).ceil() as usize,
            ((self.max[1] - self.min[1]) * self.scale + 2.0 * MARGIN).ceil() as usize,
        ]
    }

    /// The pixel of world point `p`.
    pub fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            MARGIN + (p[0] - self.min[0]) * self.scale,
            MARGIN + (self.max[1] - p[1]) * self.scale,
        ]
    }

    /// The world point of pixel `(x, y)`.
    pub fn world(&self, x: f64, y: f64) -> [f64; 2] {
        [
            self.min[0] + (x - MARGIN) / self.scale,
            self.max[1] - (y - MARGIN) / self.scale,
        ]
    }
}
