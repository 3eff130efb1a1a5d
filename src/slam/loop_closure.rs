//! Recognising a return to old ground: the best particle's recent scans matched against
//! a map of its old scans alone, over a window of metres (a correlative search, Olson
//! 2009, "Real-time correlative scan matching"). The filter's own scan matching climbs a
//! few centimetres from its prediction; after a big loop the drift is metres, so the
//! particles that would close it are gone before it is reached. A match found here
//! becomes an edge of the path's pose graph ([`super::pose_graph`]).
//!
//! The search, at the newest update, when an update at least `min_gap` older lies within
//! `window` of it:
//! 1. the query: the end points of the last `query_updates` updates within `range` of
//!    the newest pose, in its frame;
//! 2. the old map: the end points of the updates `min_gap` or more back, as likelihood
//!    fields `exp(−d²/2h²)` on coarse (0.25 m) and fine (0.05 m) cells, from the exact
//!    distance transform;
//! 3. no search if [`LoopSearch::consistent`] of the query already lies on old surfaces;
//! 4. every heading within `±angle` (steps of one coarse cell at `range`) and every
//!    translation within `±window` on coarse cells, then around the best on fine cells.
//!
//! A match is refused when it is ambiguous (another nearly as good far from it: a
//! corridor), on the window's edge, poorly overlapping, or larger than twice the drift
//! the path walked since could make; between once and twice that drift it counts only
//! when the next search finds the same ([`LoopOutcome::Unconfirmed`]).

use crate::config::{ParamCheck, ParamError};
use crate::grid::{distance, squared_distance_transform, Grid, GridGeometry};
use crate::math::{normalize_angle, Pose2};
use serde::{Deserialize, Serialize};

use super::pose_graph::Edge;

/// When and how widely to search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoopSearch {
    /// Search at all. On by default: without it Killian's big loops stay open (4.81 m
    /// of relation error on seed 1 against 0.068; `params/no-loop-closure.toml` turns it
    /// off with the odometry fits; README, "SLAM: big loops").
    pub enabled: bool,
    /// Search every this many filter updates.
    pub every: usize,
    /// Updates at least this many back are "old" (m of path are what a loop needs;
    /// 50 updates are 50 m at gmapping's 1 m update distance).
    pub min_gap: usize,
    /// The query: this many latest updates' scans (30 reach round a corridor's corners,
    /// where 10 matched as well 2–10 m along it on Killian).
    pub query_updates: usize,
    /// Query points within this distance (m) of the newest pose.
    pub range: f64,
    /// Translations searched: `±window` (m) around the newest pose.
    pub window: f64,
    /// Headings searched: `±angle` (rad) around the newest pose (Killian's return at
    /// scan 3421 is 0.2–0.4 rad off).
    pub angle: f64,
    /// A match must put this fraction of the query within two fine cells of an old
    /// surface.
    pub min_overlap: f64,
    /// No search when this fraction of the query already lies within two fine cells of
    /// an old surface at the uncorrected pose.
    pub consistent: f64,
}

impl Default for LoopSearch {
    fn default() -> Self {
        Self {
            enabled: true,
            every: 5,
            min_gap: 50,
            query_updates: 30,
            range: 15.0,
            window: 10.0,
            angle: 0.4,
            min_overlap: 0.6,
            consistent: 0.8,
        }
    }
}

impl LoopSearch {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = ParamCheck("slam");
        check.at_least_one("loop_closure.every", self.every, "must be at least 1")?;
        check.at_least_one(
            "loop_closure.query_updates",
            self.query_updates,
            "must be at least 1",
        )?;
        let gap = "must exceed loop_closure.query_updates (the query may not reach the old map)";
        check.require(
            self.min_gap > self.query_updates,
            "loop_closure.min_gap",
            self.min_gap as f64,
            gap,
        )?;
        check.positive("loop_closure.range", self.range)?;
        check.positive("loop_closure.window", self.window)?;
        let within = "must be in (0, 100] m (the search grows with the window's square)";
        check.require(
            self.window <= 100.0,
            "loop_closure.window",
            self.window,
            within,
        )?;
        let quarter = "must be in (0, π/2] rad";
        let angle = self.angle > 0.0 && self.angle <= std::f64::consts::FRAC_PI_2;
        check.require(angle, "loop_closure.angle", self.angle, quarter)?;
        check.fraction("loop_closure.min_overlap", self.min_overlap)?;
        check.fraction("loop_closure.consistent", self.consistent)
    }
}

/// Windows searched at most: a best match on the first window's translation edge is
/// searched again in a window centred on it, so drift up to twice `window` is found.
const WINDOWS: u8 = 2;
/// Coarse cells of the search (m).
const COARSE: f64 = 0.25;
/// Fine cells of the search and the second stage's translation step (m).
const FINE: f64 = 0.05;
/// A rival match this close to the best one's score …
const RIVAL_RATIO: f64 = 0.9;
/// … and farther than this from it (m) makes the match ambiguous.
const RIVAL_DISTANCE: f64 = 2.0;
/// A correction may be at most `SLACK + DRIFT · (path walked since the anchor)` (m)
/// unless the next search confirms it, and never twice that.
const SLACK: f64 = 0.5;
/// See [`SLACK`]: 5 % of the path, well above the drift of scan-matched odometry.
const DRIFT: f64 = 0.05;
/// A match must put this many more query points (per point) on old surfaces than the
/// uncorrected pose does.
const MIN_GAIN: f64 = 0.1;
/// Corrections smaller than this (m, rad) are not made: the path already agrees.
const MIN_CORRECTION: [f64; 2] = [0.2, 0.02];
/// Two matches confirm each other when they put the newest pose this close (m, rad).
const CONFIRMED: [f64; 2] = [0.5, 0.05];
/// Fewest query points for a search.
const MIN_POINTS: usize = 20;
/// Standard deviations (m, rad) of a loop's edge in the pose graph.
const LOOP_SIGMA: [f64; 2] = [0.05, 0.01];

/// A recognised return: the newest pose should be `corrected`, seen from `anchor`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMatch {
    /// The old update the loop is closed to: the newest old one within `range` of the
    /// corrected pose.
    pub anchor: usize,
    /// The update searched at.
    pub newest: usize,
    /// Where the match puts the newest pose.
    pub corrected: Pose2,
    /// The fraction of the query within two fine cells of an old surface there.
    pub overlap: f64,
}

impl LoopMatch {
    /// Whether `self`, found at a later search on `path`, confirms the `earlier` match:
    /// its correction, carried along the path since, puts the newest pose within
    /// 0.5 m and 0.05 rad of this one.
    pub fn confirms(&self, earlier: &LoopMatch, path: &[Pose2]) -> bool {
        let Some(then) = path.get(earlier.newest) else {
            return false;
        };
        let carried = earlier.corrected.compose(&then.between(&path[self.newest]));
        let apart = (carried.x - self.corrected.x).hypot(carried.y - self.corrected.y);
        let turn = normalize_angle(carried.theta - self.corrected.theta).abs();
        self.newest > earlier.newest && apart <= CONFIRMED[0] && turn <= CONFIRMED[1]
    }

    /// The match as a pose-graph edge from the anchor to the newest pose of `path`.
    pub fn edge(&self, path: &[Pose2]) -> Edge {
        Edge {
            from: self.anchor,
            to: self.newest,
            measured: path[self.anchor].between(&self.corrected),
            sigma: LOOP_SIGMA,
        }
    }
}

/// What a search found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopOutcome {
    /// No old update within the window, or too few points.
    NoOldGround,
    /// The path already agrees with the old map there.
    Consistent,
    /// A match was found and refused, for this reason.
    Refused(&'static str),
    /// A match larger than the drift bound but within twice it: a loop to close if the
    /// next search finds the same ([`LoopMatch::confirms`]).
    Unconfirmed(LoopMatch),
    /// A loop to close.
    Found(LoopMatch),
}

/// The scans along a path, as the search reads them.
pub struct ScanPoints<'a> {
    /// The end points of update `k`'s scan in the robot frame.
    pub of_update: &'a dyn Fn(usize) -> Vec<[f64; 2]>,
    /// No end point lies farther than this (m) from its robot pose: an update farther
    /// from the search's square has none in it.
    pub reach: f64,
}

/// The search at the last pose of `path` (one pose per update); `points` gives the
/// scans' end points, `walked[k]` the path's length up to update `k`.
pub fn find_loop(
    path: &[Pose2],
    points: &ScanPoints,
    walked: &[f64],
    search: &LoopSearch,
) -> LoopOutcome {
    let Some(newest) = path.len().checked_sub(1) else {
        return LoopOutcome::NoOldGround;
    };
    let Some(old_end) = newest.checked_sub(search.min_gap) else {
        return LoopOutcome::NoOldGround;
    };
    let here = path[newest];
    let reach = search.window * f64::from(WINDOWS);
    let near = |p: &Pose2| (p.x - here.x).hypot(p.y - here.y) <= reach;
    if !path[..=old_end].iter().any(near) {
        return LoopOutcome::NoOldGround;
    }
    let query = query_points(path, points, search);
    if query.len() < MIN_POINTS {
        return LoopOutcome::NoOldGround;
    }
    let extent = query.iter().fold(0.0f64, |m, q| m.max(q[0].hypot(q[1]))) + 1.0;
    let old = old_points(&path[..=old_end], points, &here, reach + extent);
    let before = Occupied::around(&old, &here, extent, FINE).overlap(&query, &here);
    if before >= search.consistent {
        return LoopOutcome::Consistent;
    }
    let coarse = Field::around(&old, &here, reach + extent, COARSE);
    let coarse_query = thinned(&query, COARSE);
    let mut best = coarse_search(&coarse, &coarse_query, &here, search);
    for _ in 1..WINDOWS {
        if let Err(Coarse::OnEdge(edge)) = best {
            best = coarse_search(&coarse, &coarse_query, &edge, search);
        }
    }
    let best = match best {
        Ok(best) => best,
        Err(Coarse::OnEdge(_)) => {
            return LoopOutcome::Refused("the best match lies on the search window's edge")
        }
        Err(Coarse::Refused(why)) => return LoopOutcome::Refused(why),
    };
    let fine = Field::around(&old, &best, extent + COARSE, FINE);
    let corrected = fine_search(&fine, &query, &best, search.range);
    let shift = (corrected.x - here.x).hypot(corrected.y - here.y);
    let turn = normalize_angle(corrected.theta - here.theta).abs();
    if shift < MIN_CORRECTION[0] && turn < MIN_CORRECTION[1] {
        return LoopOutcome::Consistent;
    }
    let overlap = fine.occupied.overlap(&query, &corrected);
    if overlap < search.min_overlap {
        return LoopOutcome::Refused("the match overlaps the old map too little");
    }
    if overlap - before < MIN_GAIN {
        return LoopOutcome::Refused("the match explains the query no better than the path");
    }
    let anchor = (0..=old_end).rev().find(|&k| {
        let p = path[k];
        (p.x - corrected.x).hypot(p.y - corrected.y) <= search.range
    });
    let Some(anchor) = anchor else {
        return LoopOutcome::Refused("no old update near the match");
    };
    let found = LoopMatch {
        anchor,
        newest,
        corrected,
        overlap,
    };
    let bound = SLACK + DRIFT * (walked[newest] - walked[anchor]);
    if shift > 2.0 * bound {
        return LoopOutcome::Refused("the correction is larger than the path's drift can be");
    }
    if shift > bound {
        return LoopOutcome::Unconfirmed(found);
    }
    LoopOutcome::Found(found)
}

/// The end points of the last `query_updates` updates within `range` of the newest
/// pose, in its frame, one per fine cell.
fn query_points(path: &[Pose2], points: &ScanPoints, search: &LoopSearch) -> Vec<[f64; 2]> {
    let newest = path.len() - 1;
    let to_local = path[newest].inverse();
    let first = (newest + 1).saturating_sub(search.query_updates);
    let mut query = Vec::new();
    for (k, at) in path.iter().enumerate().skip(first) {
        let to_newest = to_local.compose(at).transform();
        for p in (points.of_update)(k) {
            let q = to_newest.apply(p);
            if q[0].hypot(q[1]) <= search.range {
                query.push(q);
            }
        }
    }
    thinned(&query, FINE)
}

/// The end points of the updates of `old` (path poses, oldest first) within the square
/// of half side `reach` round `centre`, in the world frame.
fn old_points(old: &[Pose2], points: &ScanPoints, centre: &Pose2, reach: f64) -> Vec<[f64; 2]> {
    let within =
        |x: f64, y: f64, half: f64| (x - centre.x).abs() < half && (y - centre.y).abs() < half;
    let mut out = Vec::new();
    for (k, pose) in old.iter().enumerate() {
        if !within(pose.x, pose.y, reach + points.reach) {
            continue;
        }
        let to_world = pose.transform();
        out.extend(
            (points.of_update)(k)
                .into_iter()
                .map(|p| to_world.apply(p))
                .filter(|w| within(w[0], w[1], reach)),
        );
    }
    out
}

/// One point per `cell`-sized square (the first of each), in order of first appearance.
fn thinned(points: &[[f64; 2]], cell: f64) -> Vec<[f64; 2]> {
    let key = |p: &[f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    let mut keyed: Vec<((i64, i64), usize)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (key(p), i))
        .collect();
    keyed.sort_unstable();
    keyed.dedup_by_key(|(k, _)| *k);
    let mut kept: Vec<usize> = keyed.into_iter().map(|(_, i)| i).collect();
    kept.sort_unstable();
    kept.into_iter().map(|i| points[i]).collect()
}

/// The cells of one grid that hold an old end point.
struct Occupied(Grid<bool>);

/// The cell offsets within two cells of a cell, centre to centre: what "within two cells
/// of an old point" means for [`Occupied::overlap`].
const NEAR: [(i64, i64); 21] = {
    let mut near = [(0, 0); 21];
    let mut n = 0;
    let mut di = -2;
    while di <= 2 {
        let mut dj = -2;
        while dj <= 2 {
            if di * di + dj * dj <= 4 {
                near[n] = (di, dj);
                n += 1;
            }
            dj += 1;
        }
        di += 1;
    }
    near
};

impl Occupied {
    /// The cells of `points` over the square of half side `reach` round `centre`.
    fn around(points: &[[f64; 2]], centre: &Pose2, reach: f64, cell: f64) -> Self {
        let min = [centre.x - reach, centre.y - reach];
        let max = [centre.x + reach, centre.y + reach];
        let geometry = GridGeometry::covering(min, max, cell);
        let mut occupied = Grid::filled(geometry, false);
        for p in points {
            if let Some((i, j)) = geometry.cell_of(*p) {
                occupied.cells[geometry.index(i, j)] = true;
            }
        }
        Self(occupied)
    }

    /// Whether cell `(i, j)` lies within two cells of an occupied one.
    fn close(&self, (i, j): (usize, usize)) -> bool {
        let g = self.0.geometry;
        NEAR.iter().any(|&(di, dj)| {
            let (ci, cj) = (i as i64 + di, j as i64 + dj);
            (0..g.width as i64).contains(&ci)
                && (0..g.height as i64).contains(&cj)
                && self.0.cells[g.index(ci as usize, cj as usize)]
        })
    }

    /// The fraction of `query` at `pose` within two cells of an old point.
    fn overlap(&self, query: &[[f64; 2]], pose: &Pose2) -> f64 {
        let to_world = pose.transform();
        let close = query
            .iter()
            .filter_map(|&q| self.0.geometry.cell_of(to_world.apply(q)))
            .filter(|&cell| self.close(cell))
            .count();
        close as f64 / query.len() as f64
    }
}

/// A likelihood field of the old end points on one grid.
struct Field {
    occupied: Occupied,
    /// `exp(−d²/2h²)`, `d` the distance to the nearest old point, `h` the cell side.
    score: Vec<f32>,
}

/// Squared distances (cells²) below which the field's score is looked up: at 16 cells
/// and beyond, `exp(−d²/2h²) ≤ e^−128` lies below the least `f32` subnormal, so 0.
const SCORED: u64 = 256;

impl Field {
    /// The field of `points` over the square of half side `reach` round `centre`.
    fn around(points: &[[f64; 2]], centre: &Pose2, reach: f64, cell: f64) -> Self {
        let occupied = Occupied::around(points, centre, reach, cell);
        let h2 = 2.0 * cell * cell;
        let scores: Vec<f32> = (0..SCORED)
            .map(|k| {
                let d = distance(k, cell);
                (-(d * d) / h2).exp() as f32
            })
            .collect();
        let score = squared_distance_transform(&occupied.0)
            .cells
            .iter()
            .map(|&k| scores.get(k as usize).copied().unwrap_or(0.0))
            .collect();
        Self { occupied, score }
    }

    /// The grid's geometry.
    fn geometry(&self) -> GridGeometry {
        self.occupied.0.geometry
    }

    /// The mean score of `query` (robot frame) at `pose`.
    fn mean_score(&self, query: &[[f64; 2]], pose: &Pose2) -> f64 {
        let g = self.geometry();
        let to_world = pose.transform();
        let sum: f64 = query
            .iter()
            .filter_map(|&q| g.cell_of(to_world.apply(q)))
            .map(|(i, j)| f64::from(self.score[g.index(i, j)]))
            .sum();
        sum / query.len() as f64
    }
}

/// The coarse stage: the best pose over every heading and translation of the window,
/// or why there is none to trust.
fn coarse_search(
    field: &Field,
    query: &[[f64; 2]],
    here: &Pose2,
    search: &LoopSearch,
) -> Result<Pose2, Coarse> {
    let g = field.geometry();
    let half = (search.window / COARSE).round() as i64;
    let side = (2 * half + 1) as usize;
    let step = COARSE / search.range;
    let turns = (search.angle / step).round() as i64;
    // For every translation, the best score over the headings and that heading.
    let mut best = vec![(f32::NEG_INFINITY, 0i64); side * side];
    let mut sums = vec![0.0f32; side * side];
    for a in -turns..=turns {
        let to_world = Pose2::new(here.x, here.y, here.theta + a as f64 * step).transform();
        let cells: Vec<(i64, i64)> = query
            .iter()
            .map(|&q| {
                let w = to_world.apply(q);
                let ci = ((w[0] - g.origin[0]) / COARSE).floor() as i64;
                let cj = ((w[1] - g.origin[1]) / COARSE).floor() as i64;
                (ci, cj)
            })
            .collect();
        sums.fill(0.0);
        correlate(field, &cells, half, &mut sums);
        for (b, &s) in best.iter_mut().zip(&sums) {
            if s > b.0 {
                *b = (s, a);
            }
        }
    }
    let (top, &(score, turn)) = best
        .iter()
        .enumerate()
        .max_by(|x, y| x.1 .0.total_cmp(&y.1 .0).then(y.0.cmp(&x.0)))
        .ok_or(Coarse::Refused("no translation searched"))?;
    let (ti, tj) = ((top % side) as i64 - half, (top / side) as i64 - half);
    let at = Pose2::new(
        here.x + ti as f64 * COARSE,
        here.y + tj as f64 * COARSE,
        here.theta + turn as f64 * step,
    );
    if turn.abs() == turns {
        return Err(Coarse::Refused(
            "the best match lies on the search window's edge",
        ));
    }
    if ti.abs() == half || tj.abs() == half {
        return Err(Coarse::OnEdge(at));
    }
    let rival = best.iter().enumerate().any(|(k, &(s, _))| {
        let (i, j) = ((k % side) as i64 - half, (k / side) as i64 - half);
        let distance = COARSE * (((i - ti).pow(2) + (j - tj).pow(2)) as f64).sqrt();
        distance > RIVAL_DISTANCE && f64::from(s) >= RIVAL_RATIO * f64::from(score)
    });
    if rival {
        let why = "another match nearly as good lies far from the best (a corridor?)";
        return Err(Coarse::Refused(why));
    }
    Ok(at)
}

/// Adds to `sums[t]`, for every translation `t` (cells, within `±half` on each axis), the
/// field's score at each of `cells` moved by `t`, in the order of `cells`. Four cells
/// whose window lies inside the grid are added in one pass over the sums, each sum's
/// additions in the same order as one cell at a time, so the sums are the same to the bit.
fn correlate(field: &Field, cells: &[(i64, i64)], half: i64, sums: &mut [f32]) {
    let g = field.geometry();
    let side = (2 * half + 1) as usize;
    let inside = |&(ci, cj): &(i64, i64)| {
        ci >= half && ci + half < g.width as i64 && cj >= half && cj + half < g.height as i64
    };
    let mut rest = cells;
    while let Some(&first) = rest.first() {
        if let Some(four @ [_, _, _, _]) = rest.get(..4).filter(|b| b.iter().all(inside)) {
            for tj in -half..=half {
                let window = |&(ci, cj): &(i64, i64)| {
                    &field.score[g.index((ci - half) as usize, (cj + tj) as usize)..][..side]
                };
                let [r0, r1, r2, r3] = [&four[0], &four[1], &four[2], &four[3]].map(window);
                let row = &mut sums[(tj + half) as usize * side..][..side];
                for (i, s) in row.iter_mut().enumerate() {
                    *s = *s + r0[i] + r1[i] + r2[i] + r3[i];
                }
            }
            rest = &rest[4..];
        } else {
            add_cell(field, first, half, sums);
            rest = &rest[1..];
        }
    }
}

/// [`correlate`] for one cell, its window clipped to the grid.
fn add_cell(field: &Field, (ci, cj): (i64, i64), half: i64, sums: &mut [f32]) {
    let g = field.geometry();
    let side = (2 * half + 1) as usize;
    for tj in -half..=half {
        let j = cj + tj;
        if j < 0 || j >= g.height as i64 {
            continue;
        }
        let row = &mut sums[(tj + half) as usize * side..][..side];
        let lo = (-half).max(-ci);
        let hi = half.min(g.width as i64 - 1 - ci);
        if lo > hi {
            continue;
        }
        let cells =
            &field.score[g.index((ci + lo) as usize, j as usize)..][..(hi - lo + 1) as usize];
        for (s, c) in row[(lo + half) as usize..].iter_mut().zip(cells) {
            *s += c;
        }
    }
}

/// Why the coarse stage gives no pose.
#[derive(Debug, Clone, Copy)]
enum Coarse {
    /// The best match lies on the window's translation edge, at this pose: the drift
    /// may be larger than the window.
    OnEdge(Pose2),
    /// No match to trust, for this reason.
    Refused(&'static str),
}

/// The fine stage: the best pose within a coarse cell and a coarse heading step of
/// `start`.
fn fine_search(field: &Field, query: &[[f64; 2]], start: &Pose2, range: f64) -> Pose2 {
    let half = (COARSE / FINE).round() as i64;
    let coarse_step = COARSE / range;
    let turns = 5i64;
    let mut best = (f64::NEG_INFINITY, *start);
    for a in -turns..=turns {
        for tj in -half..=half {
            for ti in -half..=half {
                let pose = Pose2::new(
                    start.x + ti as f64 * FINE,
                    start.y + tj as f64 * FINE,
                    start.theta + a as f64 * coarse_step / turns as f64,
                );
                let s = field.mean_score(query, &pose);
                if s > best.0 {
                    best = (s, pose);
                }
            }
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::pose_graph::{optimize, path_edges};

    /// The walls of a 3 m wide corridor loop round a 14 × 14 m block, as points every
    /// 5 cm: the inner square's and the outer square's sides.
    fn corridor_walls() -> Vec<[f64; 2]> {
        let mut walls = Vec::new();
        for (lo, hi) in [(0.0, 14.0), (-3.0, 17.0)] {
            let n = ((hi - lo) / 0.05) as usize;
            for k in 0..=n {
                let t = lo + k as f64 * 0.05;
                walls.extend([[t, lo], [t, hi], [lo, t], [hi, t]]);
            }
        }
        // Doors and pillars, so that a stretch of corridor is not like every other.
        for k in 0..8 {
            let c = [-1.5 + 0.4 * (k % 3) as f64, 1.0 + 2.0 * k as f64];
            walls.extend((0..8).map(|i| [c[0] + 0.05 * i as f64, c[1]]));
            walls.extend((0..8).map(|i| [c[1], 15.5 - 0.3 * (k % 2) as f64 + 0.05 * i as f64]));
        }
        walls
    }

    /// What a robot at `pose` sees of `walls`: the points within 12 m with a clear
    /// line of sight (no wall point nearer along the same 1° bearing), robot frame.
    fn seen(walls: &[[f64; 2]], pose: &Pose2) -> Vec<[f64; 2]> {
        let local = pose.inverse();
        let mut nearest = vec![(f64::INFINITY, [0.0, 0.0]); 360];
        for w in walls {
            let q = local.transform_point(*w);
            let r = q[0].hypot(q[1]);
            if r > 12.0 {
                continue;
            }
            let bearing = (q[1].atan2(q[0]).to_degrees().rem_euclid(360.0)) as usize % 360;
            if r < nearest[bearing].0 {
                nearest[bearing] = (r, q);
            }
        }
        nearest
            .into_iter()
            .filter(|n| n.0.is_finite())
            .map(|n| n.1)
            .collect()
    }

    /// The corridor's centre line walked anticlockwise from (−1.5, 7) in 0.5 m steps,
    /// once round and 16 m further.
    fn walk() -> Vec<Pose2> {
        let mut poses = Vec::new();
        let (lo, hi): (f64, f64) = (-1.5, 15.5);
        let corners = [[lo, lo], [hi, lo], [hi, hi], [lo, hi]];
        let mut p = [lo, 7.0];
        let mut leg = 0; // heading down towards corner 0
        for _ in 0..((4.0 * 17.0 + 16.0) / 0.5) as usize {
            let target = corners[leg % 4];
            let d = [target[0] - p[0], target[1] - p[1]];
            let len = d[0].hypot(d[1]);
            poses.push(Pose2::new(p[0], p[1], d[1].atan2(d[0])));
            if len <= 0.5 + 1e-9 {
                p = target;
                leg += 1;
            } else {
                p = [p[0] + 0.5 * d[0] / len, p[1] + 0.5 * d[1] / len];
            }
        }
        poses
    }

    #[test]
    fn a_drifted_return_is_found_near_the_truth_and_the_graph_closes_it() {
        let walls = corridor_walls();
        let truth = walk();
        // The path as a filter drifted by one heading error: step 111 turned 0.06 rad
        // too far, so the old part (60 or more updates back) and the query are exact,
        // and the return is 1.7 m off.
        let mut drifted = vec![truth[0]];
        for k in 1..truth.len() {
            let step = truth[k - 1].between(&truth[k]);
            let bias = if k == 111 { 0.06 } else { 0.0 };
            let moved = Pose2::new(step.x, step.y, step.theta + bias);
            drifted.push(drifted[k - 1].compose(&moved));
        }
        let scans: Vec<Vec<[f64; 2]>> = truth.iter().map(|p| seen(&walls, p)).collect();
        let of_update = |k: usize| scans[k].clone();
        let points = ScanPoints {
            of_update: &of_update,
            reach: 12.0,
        };
        let mut walked = vec![0.0];
        for w in drifted.windows(2) {
            walked.push(walked.last().unwrap() + w[0].between(&w[1]).translation_norm());
        }
        let search = LoopSearch {
            enabled: true,
            min_gap: 60,
            ..LoopSearch::default()
        };
        let end = truth.len() - 1;
        let off = (drifted[end].x - truth[end].x).hypot(drifted[end].y - truth[end].y);
        assert!(off > 1.0, "the drift at the return is {off} m");
        let found = match find_loop(&drifted, &points, &walked, &search) {
            LoopOutcome::Found(m) => m,
            other => panic!("{other:?}"),
        };
        let want = truth[end];
        let shift = (found.corrected.x - want.x).hypot(found.corrected.y - want.y);
        assert!(shift < 0.15, "{:?} vs {want:?}", found.corrected);
        let turn = normalize_angle(found.corrected.theta - want.theta).abs();
        assert!(turn < 0.02, "{turn}");
        assert!(
            found.anchor <= end - 60 && found.overlap >= 0.6,
            "{found:?}"
        );
        // With a window smaller than the drift, the first window's best lies on its
        // edge, and the window centred there finds the same pose.
        let narrow = LoopSearch {
            window: 1.0,
            ..search
        };
        match find_loop(&drifted, &points, &walked, &narrow) {
            LoopOutcome::Found(m) => assert!(
                (m.corrected.x - want.x).hypot(m.corrected.y - want.y) < 0.15,
                "{m:?}"
            ),
            other => panic!("{other:?}"),
        }
        // The graph with the loop's edge brings the end there.
        let mut edges = path_edges(&drifted);
        edges.push(found.edge(&drifted));
        let solved = optimize(&drifted, &edges);
        let after = (solved[end].x - found.corrected.x).hypot(solved[end].y - found.corrected.y);
        assert!(after < 0.1, "{after}");
        let moved: Vec<f64> = drifted
            .iter()
            .zip(&solved)
            .map(|(a, b)| (a.x - b.x).hypot(a.y - b.y))
            .collect();
        assert!(moved[0] == 0.0 && moved[end] > 1.0);
        // Consistent now: searching the corrected path finds nothing to correct.
        let again = find_loop(&solved, &points, &walked, &search);
        assert!(matches!(again, LoopOutcome::Consistent), "{again:?}");
    }

    #[test]
    fn a_match_confirms_an_earlier_one_that_its_path_carries_to_it() {
        // A straight path in 1 m steps; a search at update 10 put the robot 3 m
        // further along and turned 0.1 rad.
        let path: Vec<Pose2> = (0..=15).map(|k| Pose2::new(k as f64, 0.0, 0.0)).collect();
        let earlier = LoopMatch {
            anchor: 2,
            newest: 10,
            corrected: Pose2::new(13.0, 0.0, 0.1),
            overlap: 0.7,
        };
        // Five updates on, the same correction carried: 5 m along the turned heading.
        let carried = earlier.corrected.compose(&Pose2::new(5.0, 0.0, 0.0));
        let later = |corrected: Pose2| LoopMatch {
            newest: 15,
            corrected,
            ..earlier
        };
        assert!(later(carried).confirms(&earlier, &path));
        let shifted = Pose2::new(carried.x + 0.8, carried.y, carried.theta);
        assert!(!later(shifted).confirms(&earlier, &path));
        let turned = Pose2::new(carried.x, carried.y, carried.theta + 0.1);
        assert!(!later(turned).confirms(&earlier, &path));
        // Carried along the turned heading, the earlier correction is 0.5 m to the
        // left of the uncorrected path's line; a match 0.2 m to its right is 0.7 m off.
        let across = Pose2::new(carried.x, carried.y - 0.7, carried.theta);
        assert!(!later(across).confirms(&earlier, &path));
        assert!(
            !earlier.confirms(&earlier, &path),
            "a match does not confirm itself"
        );
    }

    proptest::proptest! {
        /// The overlap's neighbourhood and the field's looked-up scores are what the
        /// exact distance transform gives: a cell is close where it lies within two
        /// cells of an old point, and scores `exp(−d²/2h²)` in single precision.
        #[test]
        fn occupied_cells_and_scores_agree_with_the_distance_transform(
            points in proptest::collection::vec((-2.0..2.0f64, -2.0..2.0f64), 0..12),
        ) {
            let points: Vec<[f64; 2]> = points.into_iter().map(|(x, y)| [x, y]).collect();
            let cell = 0.05;
            let field = Field::around(&points, &Pose2::default(), 1.0, cell);
            let distances = crate::grid::distance_transform(&field.occupied.0);
            let g = field.geometry();
            for j in 0..g.height {
                for i in 0..g.width {
                    let d = distances.cells[g.index(i, j)];
                    proptest::prop_assert_eq!(field.occupied.close((i, j)), d <= 2.0 * cell + 1e-9);
                    let score = (-(d * d) / (2.0 * cell * cell)).exp() as f32;
                    proptest::prop_assert_eq!(field.score[g.index(i, j)].to_bits(), score.to_bits());
                }
            }
        }
    }

    proptest::proptest! {
        /// The correlation's sums are those of adding one cell at a time, to the bit,
        /// for cells inside the grid, at its edges and beyond them.
        #[test]
        fn the_correlation_adds_four_cells_at_a_time_as_one_at_a_time(
            points in proptest::collection::vec((-3.0..3.0f64, -3.0..3.0f64), 1..40),
            cells in proptest::collection::vec((-5i64..45, -5i64..45), 0..40),
        ) {
            let points: Vec<[f64; 2]> = points.into_iter().map(|(x, y)| [x, y]).collect();
            let field = Field::around(&points, &Pose2::default(), 2.0, 0.1);
            let half = 4;
            let side = (2 * half + 1) as usize;
            let mut together = vec![0.0f32; side * side];
            correlate(&field, &cells, half, &mut together);
            let mut alone = vec![0.0f32; side * side];
            for &cell in &cells {
                add_cell(&field, cell, half, &mut alone);
            }
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            proptest::prop_assert_eq!(bits(&together), bits(&alone));
        }
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let gap = LoopSearch {
            min_gap: 10,
            ..LoopSearch::default()
        };
        assert_eq!(gap.validate().unwrap_err().name, "loop_closure.min_gap");
        let angle = LoopSearch {
            angle: 2.0,
            ..LoopSearch::default()
        };
        assert_eq!(angle.validate().unwrap_err().name, "loop_closure.angle");
        assert!(LoopSearch::default().validate().is_ok());
    }
}
