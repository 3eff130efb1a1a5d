//! The learned map with the learned concepts on it (the paper's Fig. 3): the occupancy
//! grid of the max-weight particle, the true tour faint underneath, and each position
//! distribution's 2σ ellipse in its concept's colour, labelled with its index, its
//! concept and the concept's name: its most informative word (`ConceptState::names`).

use super::canvas::{Canvas, Rgb};
use super::view::View;
use super::world::PALETTE;
use crate::grid::Grid;
use crate::io::map_server::{FREE, OCCUPIED};
use crate::math::Cholesky2;
use crate::report::Estimates;

const UNKNOWN_COLOUR: Rgb = [205, 205, 205];
const FREE_COLOUR: Rgb = [255, 255, 255];
const OCCUPIED_COLOUR: Rgb = [30, 30, 30];
const TOUR: Rgb = [120, 160, 230];
const ARRIVED: Rgb = [40, 160, 60];
const MISSED: Rgb = [210, 40, 40];
const TEXT: Rgb = [0, 0, 0];
const LABEL_BOX: Rgb = [255, 255, 255];

/// The concept colour of concept `l`.
pub fn concept_colour(l: usize) -> Rgb {
    PALETTE[l % PALETTE.len()]
}

/// The points of the 2σ ellipse of covariance `cov` around `mean`.
pub fn ellipse(mean: [f64; 2], cov: [[f64; 2]; 2], points: usize) -> Vec<[f64; 2]> {
    // Σ = L Lᵀ; the 2σ contour is mean + 2 L (cos t, sin t).
    let l = Cholesky2::semidefinite(cov);
    (0..=points)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / points as f64;
            let (s, c) = t.sin_cos();
            let [d0, d1] = l.scale([c, s]);
            [mean[0] + 2.0 * d0, mean[1] + 2.0 * d1]
        })
        .collect()
}

/// Draws `map` (map_server values) at `scale` pixels per metre, the `tour` (true
/// positions) faint, the `drives` after learning (true paths; green if the drive
/// arrived, red if not) and the position distributions of `estimates`.
pub fn render_concepts(
    map: &Grid<u8>,
    estimates: &Estimates,
    tour: &[[f64; 2]],
    drives: &[(Vec<[f64; 2]>, bool)],
    scale: f64,
) -> Canvas {
    let g = map.geometry;
    let min = g.origin;
    let max = [
        g.origin[0] + g.width as f64 * g.resolution,
        g.origin[1] + g.height as f64 * g.resolution,
    ];
    let view = View::new(min, max, scale);
    let [width, height] = view.size();
    let mut c = Canvas::new(width, height, UNKNOWN_COLOUR);
    for y in 0..height {
        for x in 0..width {
            let p = view.world(x as f64 + 0.5, y as f64 + 0.5);
            let i = ((p[0] - min[0]) / g.resolution).floor();
            let j = ((p[1] - min[1]) / g.resolution).floor();
            if i < 0.0 || j < 0.0 || i as usize >= g.width || j as usize >= g.height {
                continue;
            }
            let colour = match map.cells[g.index(i as usize, j as usize)] {
                OCCUPIED => OCCUPIED_COLOUR,
                FREE => FREE_COLOUR,
                _ => continue,
            };
            c.set(x as i64, y as i64, colour);
        }
    }
    for w in tour.windows(2) {
        c.line(view.px(w[0]), view.px(w[1]), TOUR, 1.0);
    }
    for (path, arrived) in drives {
        let colour = if *arrived { ARRIVED } else { MISSED };
        for w in path.windows(2) {
            c.line(view.px(w[0]), view.px(w[1]), colour, 2.0);
        }
        if let Some(&end) = path.last() {
            c.disc(view.px(end), 3.0, colour);
        }
    }
    // Each position distribution in the colour of the concept that uses it most.
    let owner = |k: usize| {
        estimates
            .concepts
            .iter()
            .enumerate()
            .filter_map(|(l, e)| e.positions.iter().find(|p| p.0 == k).map(|p| (l, p.1)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(l, _)| l)
    };
    let mut labels = Vec::new();
    for (k, p) in estimates.positions.iter().enumerate() {
        // A distribution no concept uses any more (its events were moved) is not drawn.
        let (Some(l), Some(covariance)) = (owner(k), p.covariance) else {
            continue;
        };
        let l = Some(l);
        let colour = l.map_or(TEXT, concept_colour);
        let points: Vec<[f64; 2]> = ellipse(p.mean, covariance, 72)
            .into_iter()
            .map(|q| view.px(q))
            .collect();
        for w in points.windows(2) {
            c.line(w[0], w[1], colour, 2.0);
        }
        c.disc(view.px(p.mean), 3.0, colour);
        // The concept's name (what naming accuracy scores).
        let words = l.map_or_else(String::new, |l| {
            let name = estimates.concepts[l].name.as_deref();
            format!(" C{l}: {}", name.unwrap_or(""))
        });
        labels.push((view.px(p.mean), format!("{k}{words}"), colour));
    }
    // Labels over every ellipse, on a light box, inside the picture and clear of each
    // other where they can be: right of their mean, else left, else a line above or
    // below on either side (the first of these that fits).
    let mut placed: Vec<[i64; 4]> = Vec::new();
    for (at, text, colour) in labels {
        let [x, y] = [at[0] as i64, at[1] as i64];
        let width = Canvas::text_width(&text, 1);
        let (right, left) = (x + 6, x - 6 - width);
        let candidates = [
            [right, y - 4],
            [left, y - 4],
            [right, y - 14],
            [left, y - 14],
            [right, y + 6],
            [left, y + 6],
        ];
        let fits = |&[x, y]: &[i64; 2]| {
            x >= 0 && y >= 0 && x + width < c.width() as i64 && y + 8 < c.height() as i64
        };
        let clear = |&[x, y]: &[i64; 2]| {
            placed
                .iter()
                .all(|b| x + width < b[0] || b[2] < x || y + 9 < b[1] || b[3] < y - 1)
        };
        let [x, y] = candidates
            .iter()
            .find(|p| fits(p) && clear(p))
            .or_else(|| candidates.iter().find(|p| fits(p)))
            .copied()
            .unwrap_or([right.max(0), (y - 4).max(0)]);
        c.fill_rect(x - 1, y - 1, x + width, y + 8, LABEL_BOX, 0.75);
        c.text(x, y, &text, colour, 1);
        placed.push([x - 1, y - 1, x + width, y + 8]);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;
    use crate::report::{ConceptEstimate, PositionEstimate};

    #[test]
    fn an_ellipse_is_drawn_in_its_concept_colour_around_its_mean() {
        let geometry = GridGeometry {
            origin: [0.0, 0.0],
            resolution: 0.1,
            width: 100,
            height: 60,
        };
        let mut map = Grid::filled(geometry, FREE);
        map.cells[geometry.index(80, 50)] = OCCUPIED;
        let estimates = Estimates {
            positions: vec![PositionEstimate {
                events: 3,
                mean: [5.0, 3.0],
                covariance: Some([[0.25, 0.0], [0.0, 0.09]]),
            }],
            concepts: vec![
                ConceptEstimate {
                    pi: 0.1,
                    name: None,
                    words: vec![],
                    image: vec![],
                    positions: vec![],
                },
                ConceptEstimate {
                    pi: 0.5,
                    name: Some("toire".into()),
                    words: vec![("desu".into(), 0.5), ("toire".into(), 0.4)],
                    image: vec![],
                    positions: vec![(0, 0.9)],
                },
            ],
        };
        let scale = 20.0;
        let c = render_concepts(&map, &estimates, &[[1.0, 1.0], [9.0, 5.0]], &[], scale);
        let view = View::new([0.0, 0.0], [10.0, 6.0], scale);
        assert_eq!([c.width(), c.height()], view.size());
        // 2σ along x is 1 m, along y 0.6 m: the ellipse passes through (4, 3) (left of
        // its mean: its label is to the right) and (5, 3 ± 0.6).
        for q in [[4.0, 3.0], [5.0, 3.6], [5.0, 2.4]] {
            let p = view.px(q);
            assert_eq!(
                c.pixel(p[0] as usize, p[1] as usize),
                concept_colour(1),
                "{q:?}"
            );
        }
        // Its label "0 C1: toire" starts 6 pixels right of the mean.
        let label = |c: &Canvas, x0: i64, y0: i64| {
            (x0..x0 + Canvas::text_width("0 C1: toire", 1))
                .flat_map(|x| (y0..y0 + 8).map(move |y| (x, y)))
                .filter(|&(x, y)| c.pixel(x as usize, y as usize) == concept_colour(1))
                .count()
        };
        let mean = view.px([5.0, 3.0]);
        assert!(label(&c, mean[0] as i64 + 6, mean[1] as i64 - 4) > 20);
        let inside = view.px([5.0, 3.5]);
        assert_eq!(c.pixel(inside[0] as usize, inside[1] as usize), FREE_COLOUR);
        let wall = view.px([8.05, 5.05]);
        assert_eq!(c.pixel(wall[0] as usize, wall[1] as usize), OCCUPIED_COLOUR);
        // Near the right edge the label goes left of the mean, inside the picture.
        let mut near_edge = estimates.clone();
        near_edge.positions[0].mean = [9.5, 3.0];
        let e = render_concepts(&map, &near_edge, &[], &[], scale);
        let mean = view.px([9.5, 3.0]);
        let width = Canvas::text_width("0 C1: toire", 1);
        assert!(mean[0] as i64 + 6 + width > e.width() as i64);
        assert!(label(&e, mean[0] as i64 - 6 - width, mean[1] as i64 - 4) > 20);
        // The PNG encodes and decodes to the same size.
        let png = c.to_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().unwrap();
        assert_eq!(reader.info().width as usize, c.width());
    }
}
