//! `slam`: the SLAM filter alone over a CARMEN log or a simulated session, and its
//! outputs (`trajectory.tum`, `scans.tum`, `online.tum`, `map.pgm` + `map.yaml`,
//! `map.png`, `summary.json`).

use super::ExperimentError;
use crate::io::carmen::{read_log, read_log_lenient, Record};
use crate::io::{check_inputs_survive, map_server, tum, FileError, StagedDir};
use crate::math::{quantile, Pose2};
use crate::render::Canvas;
use crate::sensors::LaserGeometry;
use crate::session::Session;
use crate::slam::{map_server_grid, run_scans, ParticleFilter, RunOutput, ScanInput, SlamParams};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// The scans a filter runs over, with the laser they came from.
#[derive(Debug, Clone)]
pub struct ScanLog {
    /// The laser's angles and range.
    pub geometry: LaserGeometry,
    /// Beams per scan.
    pub beams: usize,
    /// The laser's pose in the robot's frame.
    pub laser: Pose2,
    /// Per scan: time (s), odometry, ranges, and whether it forces an update.
    pub scans: Vec<(f64, Pose2, Vec<f32>, bool)>,
}

/// How to read the laser of FLASER messages, which do not carry their geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlaserLaser {
    /// Field of view (degrees, in (0, 360]).
    pub fov_deg: f64,
    /// Maximum range (m): readings at or above it are "no return".
    pub max_range: f64,
}

impl ScanLog {
    /// The laser scans of the CARMEN log at `path` ([`ScanLog::from_log`]): read
    /// strictly, or, `lenient`, skipping the malformed lines, which are returned.
    pub fn read_log(
        path: &Path,
        flaser: FlaserLaser,
        lenient: bool,
    ) -> Result<(Self, Vec<FileError>), ExperimentError> {
        let (records, skipped) = if lenient {
            let log = read_log_lenient(path)?;
            (log.records, log.skipped)
        } else {
            (read_log(path)?, Vec::new())
        };
        Ok((Self::from_log(records, path, flaser)?, skipped))
    }

    /// The laser scans of a log's `records` (read from `path`, which errors name); a
    /// FLASER log's geometry from `flaser`.
    pub fn from_log(
        records: Vec<Record>,
        path: &Path,
        flaser: FlaserLaser,
    ) -> Result<Self, ExperimentError> {
        if !(flaser.fov_deg > 0.0 && flaser.fov_deg <= 360.0) {
            return Err(ExperimentError::Invalid(format!(
                "--fov-deg must be in (0, 360], got {}",
                flaser.fov_deg
            )));
        }
        let lasers: Vec<_> = records
            .into_iter()
            .filter_map(|r| match r {
                Record::Laser(l) => Some(l),
                Record::Odometry(_) => None,
            })
            .collect();
        let Some(first) = lasers.first() else {
            let message = format!("{}: no laser messages", path.display());
            return Err(ExperimentError::Invalid(message));
        };
        let beams = first.ranges.len();
        let geometry = first.geometry.unwrap_or_else(|| {
            let fov = flaser.fov_deg.to_radians();
            let increment = if flaser.fov_deg >= 360.0 {
                fov / beams as f64
            } else {
                fov / (beams.max(2) - 1) as f64
            };
            LaserGeometry {
                start_angle: -fov / 2.0,
                increment,
                max_range: flaser.max_range,
            }
        });
        let laser = first.odometry.between(&first.laser_pose);
        let mut scans = Vec::with_capacity(lasers.len());
        for l in lasers {
            if l.ranges.len() != beams {
                let message = format!("{} beams where the first scan has {beams}", l.ranges.len());
                return Err(FileError::parse(path, l.line, "num_readings", message).into());
            }
            scans.push((l.timestamp, l.odometry, l.ranges, false));
        }
        Ok(ScanLog {
            geometry,
            beams,
            laser,
            scans,
        })
    }

    /// The scans of a simulated session; teaching events force an update.
    pub fn from_session(session: Session) -> Self {
        let l = &session.meta.lidar;
        let (geometry, beams) = (l.geometry(), l.beams);
        let scans = session
            .observations
            .into_iter()
            .map(|o| (o.time, o.odometry, o.ranges, o.teaching.is_some()))
            .collect();
        ScanLog {
            geometry,
            beams,
            laser: Pose2::default(),
            scans,
        }
    }

    /// The scans as the filter takes them.
    pub fn inputs(&self) -> Vec<ScanInput<'_>> {
        let scans = self.scans.iter();
        scans
            .map(|(t, odometry, ranges, force)| ScanInput {
                timestamp: *t,
                odometry: *odometry,
                ranges,
                force: *force,
            })
            .collect()
    }
}

/// Update times (s) in milliseconds, ascending.
fn sorted_ms(seconds: &[f64]) -> Vec<f64> {
    let mut ms: Vec<f64> = seconds.iter().map(|t| t * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    ms
}

/// What `slam` prints of a run over `scans` scans with `particles` particles: its
/// updates, fallbacks and resamplings (and loops closed, if searched for), and the median and 95th percentile update times.
fn slam_summary(r: &RunOutput, scans: usize, particles: usize) -> String {
    let times = sorted_ms(&r.update_seconds);
    let pick = |q: f64| quantile(&times, q).unwrap_or(0.0);
    let s = &r.stats;
    let loops = match s.loop_searches {
        0 => String::new(),
        n => format!(", {} loops closed in {n} searches", s.loop_closures),
    };
    format!(
        "{scans} scans, {} updates ({} fallbacks, {} resamplings{loops}), {particles} particles; update median {:.1} ms, p95 {:.1} ms",
        s.updates,
        s.fallbacks,
        s.resamplings,
        pick(0.5),
        pick(0.95)
    )
}

/// `slam`: the filter with `params` and `seed` over `log`, its outputs written into
/// `out` (refused if it is, holds or lies inside one of `inputs`; `force` replaces a
/// non-empty one), `progress` told of each scan. Returns the directory written and
/// its summary: updates, fallbacks, resamplings, median and 95th-percentile update times.
pub fn slam_into(
    log: &ScanLog,
    (params, seed): (&SlamParams, u64),
    (out, force): (&Path, bool),
    inputs: &[&Path],
    progress: &dyn Fn(usize, usize),
) -> Result<(PathBuf, String), ExperimentError> {
    check_inputs_survive(out, inputs)?;
    let staged = StagedDir::new(out, force)?;
    let filter = ParticleFilter::new(*params, log.geometry, log.beams, log.laser, seed)?;
    let scans = log.inputs();
    let told = |done: usize, total: usize| {
        progress(done, total);
        ControlFlow::Continue(())
    };
    let result = run_scans(filter, &scans, &told)?;
    write_slam_outputs(&result, params, &staged)?;
    let dir = staged.commit()?;
    Ok((dir, slam_summary(&result, scans.len(), params.particles)))
}

/// Writes a filter run's outputs into the staged directory `out`.
fn write_slam_outputs(
    r: &RunOutput,
    params: &SlamParams,
    out: &StagedDir,
) -> Result<(), ExperimentError> {
    let write = |name: &str, bytes: &[u8]| out.write(name, bytes);
    for (name, poses) in [
        ("trajectory.tum", &r.update_poses),
        ("scans.tum", &r.scan_poses),
        ("online.tum", &r.online),
    ] {
        write(
            name,
            tum::format_trajectory(poses.iter().copied()).as_bytes(),
        )?;
    }
    let grid = map_server_grid(&r.map, params.occupied_threshold);
    write("map.pgm", &map_server::pgm(&grid))?;
    write("map.yaml", map_server::yaml(&grid, "map.pgm").as_bytes())?;
    let g = grid.geometry;
    let mut canvas = Canvas::new(g.width, g.height, [205, 205, 205]);
    for j in 0..g.height {
        for i in 0..g.width {
            let v = grid.cells[g.index(i, j)];
            canvas.set(i as i64, (g.height - 1 - j) as i64, [v, v, v]);
        }
    }
    let png = canvas
        .to_png()
        .map_err(|e| ExperimentError::encode("map.png", e))?;
    write("map.png", &png)?;
    let times = sorted_ms(&r.update_seconds);
    let summary = serde_json::json!({
        "params": params,
        "stats": r.stats,
        "update_ms_median": quantile(&times, 0.5),
        "update_ms_p95": quantile(&times, 0.95),
    });
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| ExperimentError::encode("summary.json", e))?;
    write("summary.json", json.as_bytes())?;
    Ok(())
}
