//! Writing a session directory (atomically) and reading it back.

use super::{GroundTruth, Observation, Session, SessionMeta, Sources, TruthEvent};
use crate::grid::Grid;
use crate::io::{carmen, map_server, read_text, tum, FileError, StagedDir};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Errors of session files.
pub type SessionFileError = FileError;

/// Host name written into CARMEN lines.
const CARMEN_HOST: &str = "spcoslam";

/// Writes `session` to `dir` (see the [module docs](super) for the layout). The
/// directory appears complete or not at all; a non-empty `dir` is refused unless `force`.
pub fn write_session(session: &Session, dir: &Path, force: bool) -> Result<PathBuf, FileError> {
    let out = StagedDir::new(dir, force)?;
    out.write(
        "session.json",
        &pretty_json(&session.meta, dir, "session.json")?,
    )?;
    out.write(
        "observations.jsonl",
        &jsonl(&session.observations, dir, "observations.jsonl")?,
    )?;
    out.write(
        "truth/teaching.jsonl",
        &jsonl(&session.truth.events, dir, "truth/teaching.jsonl")?,
    )?;
    let times = session.observations.iter().map(|o| o.time);
    let poses = times.zip(session.truth.poses.iter().copied());
    out.write("truth/poses.tum", tum::format_trajectory(poses).as_bytes())?;
    let map = map_server::from_occupancy(&session.truth.map);
    out.write("truth/map.pgm", &map_server::pgm(&map))?;
    out.write(
        "truth/map.yaml",
        map_server::yaml(&map, "map.pgm").as_bytes(),
    )?;
    out.write("session.clf", carmen_log(session).as_bytes())?;
    out.write("world.toml", session.sources.world.as_bytes())?;
    out.write("scenario.toml", session.sources.scenario.as_bytes())?;
    out.commit()
}

fn serialization_error(dir: &Path, file: &str, e: serde_json::Error) -> FileError {
    FileError::io(
        &dir.join(file),
        std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    )
}

fn pretty_json<T: Serialize>(value: &T, dir: &Path, file: &str) -> Result<Vec<u8>, FileError> {
    let mut bytes =
        serde_json::to_vec_pretty(value).map_err(|e| serialization_error(dir, file, e))?;
    bytes.push(b'\n');
    Ok(bytes)
}

fn jsonl<T: Serialize>(items: &[T], dir: &Path, file: &str) -> Result<Vec<u8>, FileError> {
    let mut out = Vec::new();
    for item in items {
        serde_json::to_writer(&mut out, item).map_err(|e| serialization_error(dir, file, e))?;
        out.push(b'\n');
    }
    Ok(out)
}

/// The session's observations as a CARMEN log (old-style FLASER lines).
fn carmen_log(session: &Session) -> String {
    let l = &session.meta.lidar;
    let mut out = format!(
        "# spcoslam session {} seed {}\n# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp\n\
         # laser: {} beams over {} deg, first ray at {} rad, {} rad apart, max range {} m (max range = no return)\n",
        session.meta.scenario,
        session.meta.seed,
        l.beams,
        l.fov_deg,
        l.min_angle(),
        l.increment(),
        l.max_range
    );
    for o in &session.observations {
        carmen::write_flaser(&mut out, &o.ranges, &o.odometry, o.time, CARMEN_HOST);
    }
    out
}

/// Reads a session directory written by [`write_session`].
pub fn load_session(dir: &Path) -> Result<Session, FileError> {
    let meta_path = dir.join("session.json");
    let meta: SessionMeta = serde_json::from_str(&read_text(&meta_path)?)
        .map_err(|e| FileError::parse(&meta_path, e.line(), "session", e.to_string()))?;
    let observations: Vec<Observation> = read_jsonl(&dir.join("observations.jsonl"))?;
    let events: Vec<TruthEvent> = read_jsonl(&dir.join("truth/teaching.jsonl"))?;
    let poses_path = dir.join("truth/poses.tum");
    let poses = tum::parse_trajectory(&poses_path, &read_text(&poses_path)?)?
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    let pgm_path = dir.join("truth/map.pgm");
    let pgm = std::fs::read(&pgm_path).map_err(|e| FileError::io(&pgm_path, e))?;
    let raster = map_server::parse(&pgm_path, &pgm, &read_text(&dir.join("truth/map.yaml"))?)?;
    let map = Grid {
        geometry: raster.geometry,
        cells: raster
            .cells
            .iter()
            .map(|&v| v == map_server::OCCUPIED)
            .collect(),
    };
    let sources = Sources {
        world: read_text(&dir.join("world.toml"))?,
        scenario: read_text(&dir.join("scenario.toml"))?,
    };
    Ok(Session {
        meta,
        observations,
        truth: GroundTruth { poses, events, map },
        sources,
    })
}

fn read_jsonl<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>, FileError> {
    read_text(path)?
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l)
                .map_err(|e| FileError::parse(path, k + 1, "record", e.to_string()))
        })
        .collect()
}
