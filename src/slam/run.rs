//! Running the filter over a stream of scans (a CARMEN log or a simulated session).

use super::filter::{FilterStats, ParticleFilter, SlamError};
use super::map::OccupancyMap;
use super::matcher::Likelihood;
use super::scan::PreparedScan;
use crate::grid::{Grid, GridGeometry};
use crate::io::map_server::{FREE, OCCUPIED, UNKNOWN};
use crate::math::Pose2;
use crate::session::Observation;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;

/// One scan of the input stream.
#[derive(Debug, Clone, Copy)]
pub struct ScanInput<'a> {
    /// Time stamp (s).
    pub timestamp: f64,
    /// Odometry reading.
    pub odometry: Pose2,
    /// Ranges.
    pub ranges: &'a [f32],
    /// Update now whatever the travel (a teaching event).
    pub force: bool,
}

/// The scans of a session's observations; teaching events force an update.
pub fn session_scans(observations: &[Observation]) -> Vec<ScanInput<'_>> {
    observations
        .iter()
        .map(|o| ScanInput {
            timestamp: o.time,
            odometry: o.odometry,
            ranges: &o.ranges,
            force: o.teaching.is_some(),
        })
        .collect()
}

/// What a run produces.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The final best particle's path, one pose per input scan, each scan then
    /// localized in the final map with every beam (a smoothing step after the filter).
    pub scan_poses: Vec<(f64, Pose2)>,
    /// The final best particle's own path at the update scans: the poses its map was
    /// built from, not localized again.
    pub update_poses: Vec<(f64, Pose2)>,
    /// The online estimate: at each update, the then-best particle's pose.
    pub online: Vec<(f64, Pose2)>,
    /// Wall time of each filter update, resampling included (s).
    pub update_seconds: Vec<f64>,
    /// The final best particle's map.
    pub map: OccupancyMap,
    /// Filter counters.
    pub stats: FilterStats,
}

/// Runs `filter` over `scans`; `progress(done, total)` is called every 64 scans and
/// after the last, and stops the run ([`SlamError::Stopped`]) when it breaks.
pub fn run_scans<'a>(
    mut filter: ParticleFilter,
    scans: &[ScanInput<'a>],
    progress: &dyn Fn(usize, usize) -> ControlFlow<()>,
) -> Result<RunOutput, SlamError> {
    let mut last_update = Vec::with_capacity(scans.len());
    let mut update_stamps = Vec::new();
    let mut online = Vec::new();
    let mut update_seconds = Vec::new();
    for (k, s) in scans.iter().enumerate() {
        let update = s.force || filter.needs_update(&s.odometry);
        if update {
            let started = Instant::now();
            filter.update(s.odometry, s.ranges)?;
            filter.resample_if_needed();
            let search = filter.params().loop_closure;
            if search.enabled && filter.stats().updates % search.every == 0 {
                filter.close_loop();
            }
            update_seconds.push(started.elapsed().as_secs_f64());
            update_stamps.push(s.timestamp);
            let best = filter.best_index();
            online.push((s.timestamp, filter.particles()[best].pose));
        }
        last_update.push(update_stamps.len().saturating_sub(1));
        let reported = k % 64 == 0 || k + 1 == scans.len();
        if reported && progress(k + 1, scans.len()).is_break() {
            return Err(SlamError::Stopped {
                done: k + 1,
                total: scans.len(),
            });
        }
    }
    let best = filter.best_index();
    let path = filter.path(best);
    let map = filter
        .particles()
        .get(best)
        .map(|p| p.map.clone())
        .unwrap_or_else(|| {
            OccupancyMap::new(
                filter.params().resolution,
                filter.params().occupied_threshold,
            )
        });
    let scan_poses = scans
        .par_iter()
        .zip(&last_update)
        .map(|(s, &u)| {
            // The pose at the last update (this one, at an update) and the odometry since.
            let (_, pose, odom) = path[u];
            let start = pose.compose(&odom.between(&s.odometry));
            (s.timestamp, localized(&filter, &map, s.ranges, start))
        })
        .collect();
    let update_poses = path
        .iter()
        .zip(&update_stamps)
        .map(|((_, pose, _), &t)| (t, *pose))
        .collect();
    Ok(RunOutput {
        scan_poses,
        update_poses,
        online,
        update_seconds,
        map,
        stats: filter.stats().clone(),
    })
}

/// The map as map_server values: occupied where `hits / visits > threshold`, free where
/// visited otherwise, unknown elsewhere.
pub fn map_server_grid(map: &OccupancyMap, threshold: f64) -> Grid<u8> {
    let Some((lo, hi)) = map.bounds() else {
        let geometry = GridGeometry {
            origin: [0.0, 0.0],
            resolution: map.resolution(),
            width: 1,
            height: 1,
        };
        return Grid::filled(geometry, UNKNOWN);
    };
    let r = map.resolution();
    let geometry = GridGeometry {
        origin: [lo[0] as f64 * r, lo[1] as f64 * r],
        resolution: r,
        width: (hi[0] - lo[0] + 1) as usize,
        height: (hi[1] - lo[1] + 1) as usize,
    };
    let mut grid = Grid::filled(geometry, UNKNOWN);
    for j in 0..geometry.height {
        for i in 0..geometry.width {
            if let Some(occ) = map
                .cell([lo[0] + i as i64, lo[1] + j as i64])
                .and_then(|c| c.occupancy())
            {
                grid.cells[geometry.index(i, j)] = if occ > threshold { OCCUPIED } else { FREE };
            }
        }
    }
    grid
}

/// A smoothing step after the filter: the scan `ranges` localized in the final `map`
/// by hill climbing from `start` (the best particle's pose at an update scan, its pose
/// at the last update and the odometry since at any other), or `start` where too few
/// beams match.
///
/// Every beam is used, not every `beam_stride`-th: the stride keeps the filter's
/// weights from counting dependent beams as independent evidence, but here only the
/// optimum is taken, and more beams place it more precisely. An update scan is
/// localized too: its pose was drawn from the improved proposal, spread about the
/// match by the proposal's covariance, and the final map holds the scans after it as
/// well. Measured on seeds 1–5 (README, "SLAM"): MIT-CSAIL 0.0467 → 0.0453 m, Killian
/// 0.074 → 0.067 m, the ring and the office alike or a little better.
fn localized(filter: &ParticleFilter, map: &OccupancyMap, ranges: &[f32], start: Pose2) -> Pose2 {
    let params = filter.params();
    let every_beam = 1;
    let prepared = PreparedScan::new(
        ranges,
        filter.beam_table(),
        filter.laser(),
        params.usable_range,
        every_beam,
    );
    let m = Likelihood::new(map, &prepared, filter.beam_model()).scan_matching(start, params);
    if m.matched >= params.min_matched {
        m.pose
    } else {
        start
    }
}
