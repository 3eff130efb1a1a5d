//! Learning curves over teaching steps (the paper's Figs. 4–7): one panel per metric,
//! one line per method (the mean over trials) with a band of ± one standard deviation.

use super::canvas::{Canvas, Rgb};
use super::world::PALETTE;
use crate::report::{Curve, CurvePoint};

const PANEL: [i64; 2] = [320, 230];
/// Plot area inside a panel: left, top, right, bottom margins.
const INSET: [i64; 4] = [44, 28, 12, 30];
const AXIS: Rgb = [60, 60, 60];
const GRID: Rgb = [225, 225, 225];
const TEXT: Rgb = [0, 0, 0];

/// The panels: title, index into [`crate::report::CURVE_METRICS`], fixed y range (or
/// `None` to fit the data), and the metrics drawn as grey reference lines (the truth,
/// the same for every method: taken from the first curve).
type Panel = (&'static str, usize, Option<[f64; 2]>, &'static [usize]);
const PANELS: [Panel; 12] = [
    ("NMI(C)", 0, Some([0.0, 1.0]), &[]),
    ("NMI(i)", 1, Some([0.0, 1.0]), &[]),
    ("EAR(L)", 4, Some([0.0, 1.0]), &[]),
    ("EAR(K)", 5, Some([0.0, 1.0]), &[]),
    ("PRR", 8, Some([0.0, 1.0]), &[]),
    ("PRR of retired names", 9, Some([0.0, 1.0]), &[]),
    ("words (grey: morphemes, phrases)", 6, None, &[11, 12]),
    ("names discovered", 7, None, &[]),
    ("online ATE (m)", 10, None, &[]),
    ("naming accuracy", 13, Some([0.0, 1.0]), &[]),
    ("navigation SR", 14, Some([0.0, 1.0]), &[]),
    ("navigation SPL", 15, Some([0.0, 1.0]), &[]),
];
const REFERENCE: Rgb = [150, 150, 150];

/// The colour of the `i`-th method.
pub fn method_colour(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Draws the curves of every method, three panels per row.
pub fn render_curves(curves: &[Curve]) -> Canvas {
    let columns = 3;
    let rows = PANELS.len().div_ceil(columns) as i64;
    let mut c = Canvas::new(
        (PANEL[0] * columns as i64) as usize,
        (PANEL[1] * rows) as usize,
        [255, 255, 255],
    );
    let steps = curves
        .iter()
        .flat_map(|cu| cu.values.iter().map(|v| v.0))
        .max()
        .unwrap_or(1)
        .max(1);
    for (p, &(title, metric, range, references)) in PANELS.iter().enumerate() {
        let origin = [
            (p % columns) as i64 * PANEL[0],
            (p / columns) as i64 * PANEL[1],
        ];
        let y = range.unwrap_or_else(|| fitted_range(curves, metric, references));
        let plot = Plot::new(origin, steps, y);
        plot.draw_axes(&mut c, title);
        let defined_anywhere = curves
            .iter()
            .flat_map(|cu| cu.values.iter())
            .any(|v| v.2[metric].0.is_finite());
        if !defined_anywhere {
            plot.draw_note(&mut c, "(none in these trials)");
        }
        for &m in references {
            plot.draw_reference(&mut c, curves, m);
        }
        for (i, cu) in curves.iter().enumerate() {
            plot.draw_curve(&mut c, cu, metric, method_colour(i));
        }
        if p == 0 {
            plot.draw_legend(&mut c, curves);
        }
    }
    c
}

/// A y range from 0 to a round number of [`TICKS`] above every mean + sd of `metric`
/// and of the `references`.
fn fitted_range(curves: &[Curve], metric: usize, references: &[usize]) -> [f64; 2] {
    let top = curves
        .iter()
        .flat_map(|cu| cu.values.iter())
        .flat_map(|v| {
            std::iter::once(metric)
                .chain(references.iter().copied())
                .map(|m| v.2[m].0 + v.2[m].1)
        })
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    [0.0, TICKS as f64 * tick_step(top / TICKS as f64)]
}

/// One panel: its corner, its plot area (pixels) and the steps and values it spans.
struct Plot {
    origin: [i64; 2],
    area: [i64; 4],
    steps: usize,
    y: [f64; 2],
}

impl Plot {
    fn new(origin: [i64; 2], steps: usize, y: [f64; 2]) -> Self {
        let area = [
            origin[0] + INSET[0],
            origin[1] + INSET[1],
            origin[0] + PANEL[0] - INSET[2],
            origin[1] + PANEL[1] - INSET[3],
        ];
        Plot {
            origin,
            area,
            steps,
            y,
        }
    }

    /// The pixel of value `v` at `step` (values outside the range on its edge).
    fn at(&self, step: f64, v: f64) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.area.map(|a| a as f64);
        let [y_min, y_max] = self.y;
        [
            x0 + (step / self.steps as f64) * (x1 - x0),
            y1 - ((v - y_min) / (y_max - y_min)).clamp(0.0, 1.0) * (y1 - y0),
        ]
    }

    /// Grid lines with their labels, the axes, the step labels and the title.
    fn draw_axes(&self, c: &mut Canvas, title: &str) {
        let [x0, y0, x1, y1] = self.area;
        let tick = (self.y[1] - self.y[0]) / TICKS as f64;
        for k in 0..=TICKS {
            let v = self.y[0] + tick * k as f64;
            let a = self.at(0.0, v);
            c.line(a, self.at(self.steps as f64, v), GRID, 1.0);
            c.text(
                self.origin[0] + 2,
                a[1] as i64 - 4,
                &tick_label(v, tick),
                AXIS,
                1,
            );
        }
        c.line([x0 as f64, y1 as f64], [x1 as f64, y1 as f64], AXIS, 1.0);
        c.line([x0 as f64, y0 as f64], [x0 as f64, y1 as f64], AXIS, 1.0);
        for s in (0..=self.steps).step_by(10.max(self.steps / 5)) {
            let a = self.at(s as f64, self.y[0]);
            c.text(a[0] as i64 - 4, y1 + 6, &s.to_string(), AXIS, 1);
        }
        c.text(x0, self.origin[1] + 8, title, TEXT, 1);
    }

    /// A note centred in the plot area.
    fn draw_note(&self, c: &mut Canvas, note: &str) {
        let [x0, y0, x1, y1] = self.area;
        let x = (x0 + x1 - Canvas::text_width(note, 1)) / 2;
        c.text(x, (y0 + y1) / 2 - 4, note, AXIS, 1);
    }

    /// Reference metric `m` (the same for every method), from the first curve.
    fn draw_reference(&self, c: &mut Canvas, curves: &[Curve], m: usize) {
        let line = curves.first().map_or(&[][..], |cu| cu.values.as_slice());
        for w in line.windows(2) {
            c.line(
                self.at(w[0].0 as f64, w[0].2[m].0),
                self.at(w[1].0 as f64, w[1].2[m].0),
                REFERENCE,
                1.0,
            );
        }
    }

    /// One method's mean of `metric` as a line over a ± sd band; a method with one
    /// point (batch, at the end) as a disc. Steps where no trial defines the metric
    /// (NaN) are left out.
    fn draw_curve(&self, c: &mut Canvas, cu: &Curve, metric: usize, colour: Rgb) {
        let defined = |v: &&CurvePoint| v.2[metric].0.is_finite();
        for v in cu.values.iter().filter(defined) {
            let (mean, sd) = v.2[metric];
            let (lo, hi) = (
                self.at(v.0 as f64, mean - sd),
                self.at(v.0 as f64, mean + sd),
            );
            c.fill_rect(
                lo[0] as i64 - 1,
                hi[1] as i64,
                lo[0] as i64 + 1,
                lo[1] as i64,
                colour,
                0.15,
            );
        }
        for w in cu.values.windows(2) {
            if !(defined(&&w[0]) && defined(&&w[1])) {
                continue;
            }
            c.line(
                self.at(w[0].0 as f64, w[0].2[metric].0),
                self.at(w[1].0 as f64, w[1].2[metric].0),
                colour,
                2.0,
            );
        }
        if let [only] = cu.values.iter().filter(defined).collect::<Vec<_>>()[..] {
            c.disc(self.at(only.0 as f64, only.2[metric].0), 4.0, colour);
        }
    }

    /// The legend, on a white box in the lower right of the plot area.
    fn draw_legend(&self, c: &mut Canvas, curves: &[Curve]) {
        let [_, _, x1, y1] = self.area;
        let width = curves
            .iter()
            .map(|cu| Canvas::text_width(cu.method.name(), 1))
            .max()
            .unwrap_or(0);
        let top = y1 - 14 * curves.len() as i64 - 4;
        c.fill_rect(x1 - 22 - width, top, x1 - 2, y1 - 4, [255, 255, 255], 0.85);
        for (i, cu) in curves.iter().enumerate() {
            let y = y1 - 14 * (curves.len() - i) as i64;
            let x = x1 - 18 - width;
            c.fill_rect(x, y, x + 10, y + 6, method_colour(i), 1.0);
            c.text(x + 14, y - 1, cu.method.name(), TEXT, 1);
        }
    }
}

/// Intervals on the y axis.
const TICKS: usize = 4;

/// The smallest tick interval of 1, 2, 2.5 or 5 × 10^k at least `at_least` (a hundredth
/// for an empty or zero range).
fn tick_step(at_least: f64) -> f64 {
    if !(at_least.is_finite() && at_least > 0.0) {
        return 0.0025;
    }
    let power = 10f64.powf(at_least.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * power)
        .find(|&s| s >= at_least * (1.0 - 1e-9))
        .unwrap_or(10.0 * power)
}

/// `v` with as many decimals as ticks `step` apart need.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (0..4)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-6
        })
        .unwrap_or(4);
    format!("{v:.*}", decimals as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Method;
    use crate::report::CURVE_METRICS;

    #[test]
    fn each_method_is_drawn_in_its_colour_at_its_mean() {
        let flat = |v: f64| -> Vec<CurvePoint> {
            (1..=20)
                .map(|s| (s, 3, [(v, 0.0); CURVE_METRICS.len()]))
                .collect()
        };
        let curves = vec![
            Curve {
                method: Method::A,
                values: flat(0.8),
            },
            Curve {
                method: Method::B,
                values: flat(0.3),
            },
        ];
        let c = render_curves(&curves);
        assert_eq!(
            [c.width(), c.height()],
            [
                3 * PANEL[0] as usize,
                PANELS.len().div_ceil(3) * PANEL[1] as usize
            ]
        );
        // In the NMI(C) panel, at step 10 (left of the legend), the lines sit at 0.8 and
        // 0.3 of the plot height.
        let (x0, y0) = (INSET[0] as f64, INSET[1] as f64);
        let (x1, y1) = ((PANEL[0] - INSET[2]) as f64, (PANEL[1] - INSET[3]) as f64);
        let x = (x0 + 0.5 * (x1 - x0)) as usize;
        for (i, v) in [(0, 0.8), (1, 0.3)] {
            let y = (y1 - v * (y1 - y0)) as usize;
            assert_eq!(c.pixel(x, y), method_colour(i), "method {i}");
        }
    }

    #[test]
    fn ticks_are_round_and_labelled_with_the_decimals_they_need() {
        assert_eq!(tick_step(0.9 / 4.0), 0.25);
        assert_eq!(tick_step(314.0 / 4.0), 100.0);
        assert_eq!(tick_step(2.2 / 4.0), 1.0);
        assert_eq!(tick_step(0.094 / 4.0), 0.025);
        assert_eq!(tick_step(0.0), 0.0025);
        let labels: Vec<String> = (0..=4)
            .map(|k| tick_label(0.025 * f64::from(k), 0.025))
            .collect();
        assert_eq!(labels, ["0.000", "0.025", "0.050", "0.075", "0.100"]);
        assert_eq!(tick_label(300.0, 100.0), "300");
        assert_eq!(tick_label(0.5, 0.25), "0.50");
    }
}
