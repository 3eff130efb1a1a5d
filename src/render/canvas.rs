//! An RGB raster with the few primitives the figures need, text in an 8×8 bitmap font,
//! written as PNG.

use crate::io::{write_atomic, FileError};
use std::path::Path;

/// A colour.
pub type Rgb = [u8; 3];

/// An RGB image, row 0 at the top.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<Rgb>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: vec![background; width * height],
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The colour at `(x, y)`.
    pub fn pixel(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }

    /// Sets one pixel; coordinates outside the canvas are ignored.
    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = c;
        }
    }

    /// Blends `c` over one pixel with opacity `alpha` in [0, 1].
    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, alpha: f64) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let p = &mut self.pixels[y as usize * self.width + x as usize];
            for k in 0..3 {
                p[k] = (f64::from(p[k]) * (1.0 - alpha) + f64::from(c[k]) * alpha).round() as u8;
            }
        }
    }

    /// Fills the axis-aligned pixel rectangle with corners `(x0, y0)` and `(x1, y1)`.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb, alpha: f64) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.blend(x, y, c, alpha);
            }
        }
    }

    /// A line `width` pixels thick from `a` to `b`.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], c: Rgb, width: f64) {
        let r = (width / 2.0).max(0.5);
        // Only the part inside the canvas is stepped along (Liang–Barsky clipping), so a
        // segment reaching far off the canvas costs no more than one across it.
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let size = [self.width as f64, self.height as f64];
        for axis in 0..2 {
            let (p, d) = (a[axis], b[axis] - a[axis]);
            let (lo, hi) = (-r - 1.0, size[axis] + r + 1.0);
            if !(p.is_finite() && d.is_finite()) {
                return;
            }
            if d == 0.0 {
                if p < lo || p > hi {
                    return;
                }
                continue;
            }
            let (u, v) = ((lo - p) / d, (hi - p) / d);
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
        }
        if t0 > t1 {
            return;
        }
        let (a, b) = (at_between(a, b, t0), at_between(a, b, t1));
        let length = (b[0] - a[0]).hypot(b[1] - a[1]);
        let steps = (length * 2.0).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            self.disc(at_between(a, b, t), r, c);
        }
    }

    /// A filled disc (nothing if its centre is not finite).
    pub fn disc(&mut self, center: [f64; 2], radius: f64, c: Rgb) {
        if !(center[0].is_finite() && center[1].is_finite() && radius.is_finite()) {
            return;
        }
        let clip = |v: f64, n: usize| v.clamp(-1.0, n as f64) as i64;
        let (x0, x1) = (
            clip((center[0] - radius).floor(), self.width),
            clip((center[0] + radius).ceil(), self.width),
        );
        let (y0, y1) = (
            clip((center[1] - radius).floor(), self.height),
            clip((center[1] + radius).ceil(), self.height),
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - center[0], y as f64 + 0.5 - center[1]);
                if dx.hypot(dy) <= radius {
                    self.set(x, y, c);
                }
            }
        }
    }

    /// Text with its top-left corner at `(x, y)`, each glyph 8×8 pixels times `scale`.
    pub fn text(&mut self, x: i64, y: i64, text: &str, c: Rgb, scale: i64) {
        use font8x8::UnicodeFonts;
        for (k, ch) in text.chars().enumerate() {
            let glyph = font8x8::BASIC_FONTS.get(ch).unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        let gx = x + (k as i64 * 8 + col) * scale;
                        let gy = y + row as i64 * scale;
                        self.fill_rect(gx, gy, gx + scale - 1, gy + scale - 1, c, 1.0);
                    }
                }
            }
        }
    }

    /// Width in pixels of `text` at `scale`.
    pub fn text_width(text: &str, scale: i64) -> i64 {
        text.chars().count() as i64 * 8 * scale
    }

    /// The PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            let flat: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            writer.write_image_data(&flat)?;
        }
        Ok(out)
    }

    /// Writes the PNG to `path` atomically, creating its directory if need be.
    pub fn save_png(&self, path: &Path) -> Result<(), FileError> {
        let bytes = self
            .to_png()
            .map_err(|e| FileError::io(path, std::io::Error::other(e)))?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| FileError::io(dir, e))?;
        }
        write_atomic(path, &bytes)
    }
}

fn at_between(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_far_off_the_canvas_are_clipped_and_non_finite_ones_skipped() {
        let mut c = Canvas::new(20, 10, [255; 3]);
        // From inside to a point 10¹² pixels away: only the visible part is drawn.
        c.line([5.5, 5.5], [1e12, 5.5], [0; 3], 1.0);
        assert_eq!(c.pixel(15, 5), [0; 3]);
        assert_eq!(c.pixel(2, 5), [255; 3]);
        c.line([0.0, 0.0], [f64::INFINITY, 3.0], [9; 3], 1.0);
        c.line([f64::NAN, 0.0], [3.0, 3.0], [9; 3], 1.0);
        c.disc([f64::INFINITY, 1.0], 3.0, [9; 3]);
        assert!((0..20).all(|x| (0..10).all(|y| c.pixel(x, y) != [9; 3])));
    }
}
