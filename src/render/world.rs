//! A drawing of a world for its author: walls, boxes, place rectangles with id and name
//! (coloured by scene category), the start, and optionally the planned tour.

use super::canvas::{Canvas, Rgb};
use super::view::{View, MARGIN};
use crate::sim::{Leg, World};

const WALL: Rgb = [40, 40, 40];
/// Walls and boxes that appear or disappear during a scenario.
const CHANGING: Rgb = [230, 120, 0];
const PATH: Rgb = [30, 90, 200];
const TEXT: Rgb = [0, 0, 0];
/// Distinct colours for scene categories (cycled).
pub const PALETTE: [Rgb; 10] = [
    [228, 26, 28],
    [55, 126, 184],
    [77, 175, 74],
    [152, 78, 163],
    [255, 127, 0],
    [166, 86, 40],
    [247, 129, 191],
    [153, 153, 153],
    [23, 190, 207],
    [188, 189, 34],
];

/// Draws `world` at `scale` pixels per metre, with the legs of a planned tour if given.
/// Obstacles flagged in `changing` (a scenario's walls and boxes that appear or
/// disappear as it goes on) are drawn in orange, and the title says so.
pub fn render_world(world: &World, legs: &[Leg], changing: &[bool], scale: f64) -> Canvas {
    let b = world.bounds;
    let view = View::new(b.min, b.max, scale);
    let [width, height] = view.size();
    let mut c = Canvas::new(width, height, [255, 255, 255]);
    let (lo, hi) = (view.px([b.min[0], b.max[1]]), view.px([b.max[0], b.min[1]]));
    c.fill_rect(
        lo[0] as i64,
        lo[1] as i64,
        hi[0] as i64,
        hi[1] as i64,
        [246, 246, 246],
        1.0,
    );

    let mut categories: Vec<&str> = Vec::new();
    for p in &world.places {
        if !categories.contains(&p.category.as_str()) {
            categories.push(&p.category);
        }
        let colour = PALETTE[categories
            .iter()
            .position(|c| *c == p.category)
            .unwrap_or(0)
            % PALETTE.len()];
        let (a, z) = (
            view.px([p.rect.min[0], p.rect.max[1]]),
            view.px([p.rect.max[0], p.rect.min[1]]),
        );
        c.fill_rect(
            a[0] as i64,
            a[1] as i64,
            z[0] as i64,
            z[1] as i64,
            colour,
            0.3,
        );
        for (u, v) in [
            (a, [z[0], a[1]]),
            ([z[0], a[1]], z),
            (z, [a[0], z[1]]),
            ([a[0], z[1]], a),
        ] {
            c.line(u, v, colour, 2.0);
        }
    }
    for (i, o) in world.obstacles.iter().enumerate() {
        let colour = if changing.get(i) == Some(&true) {
            CHANGING
        } else {
            WALL
        };
        let corners = o.corners().map(|p| view.px(p));
        let (x0, x1) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[0]), h.max(p[0]))
            });
        let (y0, y1) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[1]), h.max(p[1]))
            });
        for y in y0.floor() as i64..=y1.ceil() as i64 {
            for x in x0.floor() as i64..=x1.ceil() as i64 {
                if o.signed_distance(view.world(x as f64 + 0.5, y as f64 + 0.5)) <= 0.5 / scale {
                    c.set(x, y, colour);
                }
            }
        }
    }
    for leg in legs {
        for w in leg.waypoints.windows(2) {
            c.line(view.px(w[0]), view.px(w[1]), PATH, 1.5);
        }
    }
    let s = view.px([world.start.x, world.start.y]);
    c.disc(s, 6.0, PATH);
    c.text(s[0] as i64 + 8, s[1] as i64 - 4, "start", PATH, 1);
    for p in &world.places {
        let a = view.px([p.rect.min[0], p.rect.max[1]]);
        let w = Canvas::text_width(&p.id, 1).max(Canvas::text_width(&p.name, 1));
        let (x, y) = ((a[0] as i64 + 3).min(width as i64 - w - 2), a[1] as i64 + 3);
        c.fill_rect(x - 1, y - 1, x + w, y + 18, [255, 255, 255], 0.75);
        c.text(x, y, &p.id, TEXT, 1);
        c.text(x, y + 10, &p.name, TEXT, 1);
    }
    c.text(
        MARGIN as i64,
        6,
        &format!(
            "{}  (ticks: 1 m){}",
            world.name,
            if changing.contains(&true) {
                "  orange: walls and boxes that change during the scenario"
            } else {
                ""
            }
        ),
        TEXT,
        1,
    );
    for m in 0..=((b.max[0] - b.min[0]).floor() as i64) {
        let p = view.px([b.min[0] + m as f64, b.min[1]]);
        c.line([p[0], p[1]], [p[0], p[1] + 4.0], TEXT, 1.0);
    }
    c
}
