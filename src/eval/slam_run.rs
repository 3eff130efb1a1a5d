//! A SLAM run's outputs (`spcoslam slam --session`: `scans.tum`, `online.tum`,
//! `trajectory.tum`, `map.pgm` + `map.yaml`) scored against its session's truth.

use super::ate::ate_rmse;
use super::map_quality::{map_quality, MapQuality};
use crate::io::{map_server, read_text, tum, FileError};
use crate::math::Pose2;
use crate::session::Session;
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Why a SLAM run could not be scored on a session.
#[derive(Debug, thiserror::Error)]
pub enum SlamRunError {
    /// A file of the run could not be read or parsed.
    #[error(transparent)]
    File(#[from] FileError),
    /// A pose's time is not a frame time of the session.
    #[error("{}: time stamp {time} is not a frame of {}", path.display(), session.display())]
    NotAFrame {
        /// The trajectory file.
        path: PathBuf,
        /// The pose's time.
        time: f64,
        /// The session directory.
        session: PathBuf,
    },
    /// The final path does not hold every frame of the session.
    #[error("{}: {poses} poses, but {} has {frames} frames: a run of another session?", path.display(), session.display())]
    OtherSession {
        /// `scans.tum`.
        path: PathBuf,
        /// Its poses.
        poses: usize,
        /// The session directory.
        session: PathBuf,
        /// The session's frames.
        frames: usize,
    },
}

/// The scores of a SLAM run on a session.
#[derive(Debug, Clone, Serialize)]
pub struct SlamScores {
    /// ATE of the final max-weight path, every frame (`scans.tum`).
    pub ate_final_m: f64,
    /// ATE of the final max-weight path at the filter updates (`trajectory.tum`).
    pub ate_updates_m: f64,
    /// ATE of the online estimate (`online.tum`).
    pub ate_online_m: f64,
    /// ATE of the odometry.
    pub ate_odometry_m: f64,
    /// The map against the true map.
    pub map: MapQuality,
}

/// The scores as `eval slam` prints them, each ATE named by its file.
impl std::fmt::Display for SlamScores {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let m = &self.map;
        writeln!(
            f,
            "ATE RMSE: final best path (scans.tum, every frame) {:.4} m, at the updates (trajectory.tum) {:.4} m, online estimate (online.tum) {:.4} m, odometry {:.4} m",
            self.ate_final_m, self.ate_updates_m, self.ate_online_m, self.ate_odometry_m
        )?;
        write!(
            f,
            "map: surface match {:.3} (P·R/(P+R−P·R); precision {:.3}, recall {:.3}, one-cell tolerance), occupied IoU {:.3} (cell-exact), free-space coverage {:.3}",
            m.surface_match, m.precision, m.recall, m.occupied_iou, m.coverage
        )
    }
}

/// Scores the SLAM run in `run` on `session` (read from `session_dir`, which errors
/// name). Every pose must be at a frame time of the session, and `scans.tum` must hold
/// every frame: a run of another session is refused.
pub fn score_slam_run(
    session: &Session,
    session_dir: &Path,
    run: &Path,
) -> Result<SlamScores, SlamRunError> {
    let truth_at: HashMap<u64, Pose2> = session
        .observations
        .iter()
        .zip(&session.truth.poses)
        .map(|(o, p)| (o.time.to_bits(), *p))
        .collect();
    let paired = |file: &str| -> Result<(Vec<Pose2>, Vec<Pose2>), SlamRunError> {
        let path = run.join(file);
        let poses = tum::parse_trajectory(&path, &read_text(&path)?)?;
        let mut pairs = (Vec::new(), Vec::new());
        for (time, p) in poses {
            let Some(q) = truth_at.get(&time.to_bits()) else {
                let session = session_dir.to_path_buf();
                return Err(SlamRunError::NotAFrame {
                    path,
                    time,
                    session,
                });
            };
            pairs.0.push(p);
            pairs.1.push(*q);
        }
        Ok(pairs)
    };
    let (final_est, final_truth) = paired("scans.tum")?;
    // A run of another session can share a prefix of frame times with this one.
    if final_est.len() != session.observations.len() {
        return Err(SlamRunError::OtherSession {
            path: run.join("scans.tum"),
            poses: final_est.len(),
            session: session_dir.to_path_buf(),
            frames: session.observations.len(),
        });
    }
    let (online_est, online_truth) = paired("online.tum")?;
    let (update_est, update_truth) = paired("trajectory.tum")?;
    let odometry: Vec<Pose2> = session.observations.iter().map(|o| o.odometry).collect();
    let map_path = run.join("map.pgm");
    let pgm = crate::io::read_bytes(&map_path)?;
    let estimate = map_server::parse(&map_path, &pgm, &read_text(&run.join("map.yaml"))?)?;
    let truth = map_server::from_occupancy(&session.truth.map);
    Ok(SlamScores {
        ate_final_m: ate_rmse(&final_est, &final_truth),
        ate_updates_m: ate_rmse(&update_est, &update_truth),
        ate_online_m: ate_rmse(&online_est, &online_truth),
        ate_odometry_m: ate_rmse(&odometry, &session.truth.poses),
        map: map_quality(&estimate, &truth),
    })
}
