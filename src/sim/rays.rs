//! The lidar's rays against the standing walls and boxes, cast as rapier casts them —
//! the same single-precision arithmetic, operation for operation, so the ranges are
//! rapier's to the bit — but only against the boxes a ray can meet: each box is tested
//! by the beams inside the angle it subtends from the sensor, and not at all when it
//! lies beyond the maximum range. (A scan of the default world: some 600 ray–box tests
//! instead of rapier's bounding-volume walk for each of 360 rays.)
//!
//! What rapier does for a ray against a fixed cuboid collider (parry's `Cuboid`, whose
//! pose is its body's, the identity, times its own): the ray is taken into the box's
//! frame, `o' = R⁻¹(o − t)` and `d' = R⁻¹d` with `R = (cos a, sin a)` of the box's angle
//! in `f32`, then clipped slab by slab (`Aabb::cast_local_ray`, solid): the time of
//! impact is the largest entry into a slab, if no exit comes before it.

use super::geometry::Obstacle;

/// The standing obstacles, prepared for rays.
#[derive(Debug, Clone, Default)]
pub struct RayBoxes {
    boxes: Vec<RayBox>,
}

/// One box: rapier's single-precision pose and half extents, and its corners in `f64`
/// for the culling.
#[derive(Debug, Clone)]
struct RayBox {
    translation: [f32; 2],
    /// `(re, im)` = `(cos, sin)` of the box's angle, as `f32::sin_cos` gives them.
    rotation: [f32; 2],
    half: [f32; 2],
    corners: [[f64; 2]; 4],
}

/// The fan of rays of one scan: from `origin`, ray `k` at angle `first + k · step`
/// (radians, world frame), `count` of them; `wraps` if they go all the way round (ray
/// indices are then taken modulo `count`).
#[derive(Debug, Clone, Copy)]
pub struct Fan {
    /// Where the rays start.
    pub origin: [f64; 2],
    /// Angle of ray 0.
    pub first: f64,
    /// Angle between rays.
    pub step: f64,
    /// Number of rays.
    pub count: usize,
    /// Whether the rays cover the full circle.
    pub wraps: bool,
}

impl RayBoxes {
    /// The obstacles with `layout[i]`.
    pub fn new(obstacles: &[Obstacle], layout: &[bool]) -> Self {
        let boxes = obstacles
            .iter()
            .zip(layout)
            .filter(|(_, &stands)| stands)
            .map(|(o, _)| {
                let (im, re) = (o.angle as f32).sin_cos();
                RayBox {
                    translation: [o.center[0] as f32, o.center[1] as f32],
                    rotation: [re, im],
                    half: [o.half[0] as f32, o.half[1] as f32],
                    corners: o.corners(),
                }
            })
            .collect();
        Self { boxes }
    }

    /// The distance along each ray of `fan` to the first box it meets within
    /// `max_range`, as rapier's `cast_ray(ray, max_range, solid = true)` gives it.
    pub fn cast(&self, fan: &Fan, max_range: f64) -> Vec<Option<f64>> {
        let origin = [fan.origin[0] as f32, fan.origin[1] as f32];
        let directions: Vec<[f32; 2]> = (0..fan.count)
            .map(|k| {
                let (s, c) = (fan.first + k as f64 * fan.step).sin_cos();
                [c as f32, s as f32]
            })
            .collect();
        let mut hits: Vec<Option<f32>> = vec![None; fan.count];
        let reach = max_range as f32;
        for b in &self.boxes {
            let Some(rays) = b.rays_meeting(fan, max_range) else {
                continue;
            };
            let local_origin = b.to_local(origin);
            let count = fan.count as i64;
            let wrapped = |k: i64| {
                if fan.wraps {
                    Some(k.rem_euclid(count) as usize)
                } else {
                    (0..count).contains(&k).then_some(k as usize)
                }
            };
            for k in rays.filter_map(wrapped) {
                let local_direction = b.to_local_direction(directions[k]);
                let best = hits[k].unwrap_or(reach);
                if let Some(t) = b.clip(local_origin, local_direction, best) {
                    hits[k] = Some(t);
                }
            }
        }
        hits.into_iter().map(|h| h.map(f64::from)).collect()
    }
}

impl RayBox {
    /// `p − t` turned by `R⁻¹` (glamx's `Pose2::inverse_transform_point`).
    fn to_local(&self, p: [f32; 2]) -> [f32; 2] {
        let [re, im] = self.rotation;
        let (x, y) = (p[0] - self.translation[0], p[1] - self.translation[1]);
        [re * x + im * y, -im * x + re * y]
    }

    /// `d` turned by `R⁻¹` (glamx's `Rot2::inverse() * d`: the conjugate's rotation,
    /// which rounds as this does, `a − (−b) = a + b` and `(−a)b = −(ab)` being exact).
    fn to_local_direction(&self, d: [f32; 2]) -> [f32; 2] {
        let [re, im] = self.rotation;
        [re * d[0] + im * d[1], -im * d[0] + re * d[1]]
    }

    /// parry's `Aabb::cast_local_ray` (solid) of the box `[−half, half]`, the time of
    /// impact limited to `reach`.
    fn clip(&self, origin: [f32; 2], direction: [f32; 2], reach: f32) -> Option<f32> {
        let (mut tmin, mut tmax) = (0.0f32, reach);
        for i in 0..2 {
            let (lo, hi) = (-self.half[i], self.half[i]);
            if direction[i] == 0.0 {
                if origin[i] < lo || origin[i] > hi {
                    return None;
                }
            } else {
                let denom = 1.0 / direction[i];
                let mut near = (lo - origin[i]) * denom;
                let mut far = (hi - origin[i]) * denom;
                if near > far {
                    std::mem::swap(&mut near, &mut far);
                }
                tmin = tmin.max(near);
                tmax = tmax.min(far);
                if tmin > tmax {
                    return None;
                }
            }
        }
        Some(tmin)
    }

    /// The rays of `fan` that can meet this box within `max_range`: those whose angle
    /// lies in the angle the box subtends from the origin (widened by a margin far above
    /// single precision's rounding of the directions), as ray indices (taken modulo the
    /// count for a fan that wraps; else only those in `0..count` are rays); `None` if the
    /// box is out of reach.
    fn rays_meeting(&self, fan: &Fan, max_range: f64) -> Option<impl Iterator<Item = i64>> {
        const MARGIN: f64 = 1e-4;
        let [ox, oy] = fan.origin;
        let relative = self.corners.map(|[x, y]| [x - ox, y - oy]);
        if nearest_distance(&relative) > max_range + MARGIN {
            return None;
        }
        let [cx, cy] = relative
            .iter()
            .fold([0.0, 0.0], |s, c| [s[0] + c[0] / 4.0, s[1] + c[1] / 4.0]);
        let middle = cy.atan2(cx);
        let offsets = relative.map(|[x, y]| wrap(y.atan2(x) - middle));
        let low = offsets.iter().copied().fold(f64::INFINITY, f64::min) - MARGIN;
        let high = offsets.iter().copied().fold(f64::NEG_INFINITY, f64::max) + MARGIN;
        let tau = std::f64::consts::TAU;
        // Ray indices k with first + k·step in [middle + low, middle + high] (mod 2π):
        // from `from` = that window's start past `first`, or a turn before it.
        let from = (middle + low - fan.first).rem_euclid(tau);
        let width = high - low;
        let indices = move |start: f64| {
            let first = (start / fan.step).ceil() as i64;
            let last = ((start + width) / fan.step).floor() as i64;
            first..=last
        };
        // A fan that wraps takes its indices modulo the count: one run is all of them.
        let turn_before = (!fan.wraps).then(|| indices(from - tau));
        Some(indices(from).chain(turn_before.into_iter().flatten()))
    }
}

/// The angle `a` in (−π, π].
fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a.rem_euclid(tau);
    if w > std::f64::consts::PI {
        w - tau
    } else {
        w
    }
}

/// The distance from the origin to the convex quadrilateral with corners `c` (the
/// origin lies outside it).
fn nearest_distance(c: &[[f64; 2]; 4]) -> f64 {
    (0..4)
        .map(|i| {
            let (a, b) = (c[i], c[(i + 1) % 4]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let length = dx * dx + dy * dy;
            let t = if length > 0.0 {
                (-(a[0] * dx + a[1] * dy) / length).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a[0] + t * dx).hypot(a[1] + t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}
