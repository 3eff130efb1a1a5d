//! Writing a session directory (atomically) and reading it back.

use super::{
    GroundTruth, Observation, Session, SessionMeta, Sources, Teaching, TruthEvent, UtteranceTruth,
    FORMAT_VERSION,
};
use crate::grid::Grid;
use crate::io::{carmen, map_server, npy, read_text, tum, FileError, StagedDir};
use crate::math::Pose2;
use crate::speech::{read_fst, to_fst_text, Lattice, Script, MAX_UTTERANCE_SYLLABLES};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Errors of session files.
pub type SessionFileError = FileError;

/// Host name written into CARMEN lines.
const CARMEN_HOST: &str = "spcoslam";

/// Writes `session` to `dir` (see the [module docs](super) for the layout), without the
/// CARMEN copy of the observations. The directory appears complete or not at all; a
/// non-empty `dir` is refused unless `force`.
pub fn write_session(session: &Session, dir: &Path, force: bool) -> Result<PathBuf, FileError> {
    write_with(session, dir, force, false)
}

/// [`write_session`] with `session.clf`, the observations as a CARMEN log for other SLAM
/// tools (46 MB for the default session, twice the rest of it).
pub fn write_session_with_carmen(
    session: &Session,
    dir: &Path,
    force: bool,
) -> Result<PathBuf, FileError> {
    write_with(session, dir, force, true)
}

fn write_with(
    session: &Session,
    dir: &Path,
    force: bool,
    carmen: bool,
) -> Result<PathBuf, FileError> {
    let out = StagedDir::new(dir, force)?;
    out.write(
        "session.json",
        &pretty_json(&session.meta, dir, "session.json")?,
    )?;
    // The big files are formatted in parallel.
    let ((observations, log), (scans, odometry)) = rayon::join(
        || {
            rayon::join(
                || {
                    let records: Vec<ObservationRecord> = session
                        .observations
                        .iter()
                        .map(ObservationRecord::from)
                        .collect();
                    jsonl(&records, dir, "observations.jsonl")
                },
                || carmen.then(|| carmen_log(session)),
            )
        },
        || {
            let odometry = session.observations.iter().map(|o| o.odometry);
            let rows = odometry.flat_map(|p| [p.x, p.y, p.theta]);
            let odometry = npy::to_npy(session.observations.len(), 3, rows);
            (scans_npy(session, dir), odometry)
        },
    );
    out.write("observations.jsonl", &observations?)?;
    out.write("scans.npy", &scans?)?;
    out.write("odometry.npy", &odometry)?;
    if let Some(log) = log {
        out.write("session.clf", log.as_bytes())?;
    }
    for o in &session.observations {
        if let Some(t) = &o.teaching {
            let text = to_fst_text(&t.lattice, Script::Romaji);
            out.write(&lattice_file(t.step, session.meta.steps), text.as_bytes())?;
        }
    }
    for (k, q) in session.queries.iter().enumerate() {
        let text = to_fst_text(q, Script::Romaji);
        out.write(&query_file(k, session.queries.len()), text.as_bytes())?;
    }
    out.write(
        "truth/utterances.jsonl",
        &jsonl(&session.truth.utterances, dir, "truth/utterances.jsonl")?,
    )?;
    out.write(
        "truth/queries.jsonl",
        &jsonl(&session.truth.queries, dir, "truth/queries.jsonl")?,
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
    out.write("world.toml", session.sources.world.as_bytes())?;
    out.write("scenario.toml", session.sources.scenario.as_bytes())?;
    out.commit()
}

/// The session's scans as a `frames × beams` float32 array; a session that holds none (as
/// learning in the loop keeps none unless asked) cannot be written.
fn scans_npy(session: &Session, dir: &Path) -> Result<Vec<u8>, FileError> {
    let beams = session.meta.lidar.beams;
    let observations = &session.observations;
    if let Some(o) = observations.iter().find(|o| o.ranges.len() != beams) {
        return Err(FileError::parse(
            &dir.join("scans.npy"),
            1,
            "scans",
            format!(
                "frame {} holds {} ranges of the lidar's {beams}: a session without its scans cannot be written",
                o.frame,
                o.ranges.len()
            ),
        ));
    }
    let ranges = observations.iter().flat_map(|o| o.ranges.iter().copied());
    Ok(npy::to_npy(observations.len(), beams, ranges))
}

/// Path (inside a session directory) of the lattice heard at teaching `step` of `steps`.
pub fn lattice_file(step: usize, steps: usize) -> String {
    format!(
        "lattices/step-{step:0width$}.fst",
        width = digits(steps).max(3)
    )
}

/// Path (inside a session directory) of test utterance `index` of `count`.
pub fn query_file(index: usize, count: usize) -> String {
    format!(
        "lattices/query-{index:0width$}.fst",
        width = digits(count).max(2)
    )
}

fn digits(n: usize) -> usize {
    n.max(1).ilog10() as usize + 1
}

/// An observation as one JSON line: its lattice goes to its own file.
#[derive(Serialize, Deserialize)]
struct ObservationRecord {
    frame: usize,
    time: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    teaching: Option<TeachingRecord>,
}

#[derive(Serialize, Deserialize)]
struct TeachingRecord {
    step: usize,
    image: Vec<u32>,
}

impl From<&Observation> for ObservationRecord {
    fn from(o: &Observation) -> Self {
        Self {
            frame: o.frame,
            time: o.time,
            teaching: o.teaching.as_ref().map(|t| TeachingRecord {
                step: t.step,
                image: t.image.clone(),
            }),
        }
    }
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

/// Fails unless `text` (a `session.json`) declares this build's [`FORMAT_VERSION`].
fn check_version(path: &Path, text: &str) -> Result<(), FileError> {
    #[derive(Deserialize)]
    struct Version {
        format_version: Option<u32>,
    }
    let v: Version = serde_json::from_str(text)
        .map_err(|e| FileError::parse(path, e.line(), "session", e.to_string()))?;
    match v.format_version {
        Some(FORMAT_VERSION) => Ok(()),
        other => Err(FileError::parse(
            path,
            1,
            "format_version",
            format!(
                "the session was written in format {}; this spcoslam reads format {FORMAT_VERSION} (since format 2 the scans and odometry are NumPy arrays, scans.npy and odometry.npy): simulate it again, the same scenario and seed give the same session",
                other.map_or_else(|| "(none)".to_string(), |v| v.to_string())
            ),
        )),
    }
}

/// A test utterance's lattice, of at most [`MAX_UTTERANCE_SYLLABLES`] syllables (its
/// 10-best search grows faster than the utterance).
fn read_query(path: &Path) -> Result<Lattice, FileError> {
    let lattice = read_fst(path)?;
    let syllables = lattice.nodes().saturating_sub(1);
    if syllables > MAX_UTTERANCE_SYLLABLES {
        let message = format!(
            "{syllables} syllable positions: a test utterance has at most {MAX_UTTERANCE_SYLLABLES}"
        );
        return Err(FileError::parse(path, 1, "lattice", message));
    }
    Ok(lattice)
}

/// Reads a session directory written by [`write_session`].
pub fn load_session(dir: &Path) -> Result<Session, FileError> {
    let meta_path = dir.join("session.json");
    if !meta_path.exists() {
        let message = if dir.is_dir() {
            "not a session directory (no session.json; `spcoslam simulate --out DIR` writes one)"
        } else {
            "no such session directory (`spcoslam simulate --out DIR` writes one)"
        };
        let e = std::io::Error::new(std::io::ErrorKind::NotFound, message);
        return Err(FileError::io(dir, e));
    }
    let text = read_text(&meta_path)?;
    check_version(&meta_path, &text)?;
    let meta: SessionMeta = serde_json::from_str(&text)
        .map_err(|e| FileError::parse(&meta_path, e.line(), "session", e.to_string()))?;
    let observations_path = dir.join("observations.jsonl");
    let records: Vec<(usize, ObservationRecord)> = read_jsonl_lines(&observations_path)?;
    check_observations(&observations_path, &meta, &records)?;
    let (scans, odometry) = read_arrays(dir, &meta)?;
    let readings = scans.chunks_exact(meta.lidar.beams).zip(odometry);
    let observations = records
        .into_iter()
        .zip(readings)
        .map(|((_, r), (ranges, odometry))| {
            let teaching = match r.teaching {
                None => None,
                Some(t) => Some(Teaching {
                    step: t.step,
                    image: t.image,
                    lattice: read_fst(&dir.join(lattice_file(t.step, meta.steps)))?,
                }),
            };
            Ok(Observation {
                frame: r.frame,
                time: r.time,
                odometry,
                ranges: ranges.to_vec(),
                teaching,
            })
        })
        .collect::<Result<Vec<_>, FileError>>()?;
    let query_truth: Vec<UtteranceTruth> = read_jsonl(&dir.join("truth/queries.jsonl"))?;
    let queries = (0..query_truth.len())
        .map(|k| read_query(&dir.join(query_file(k, query_truth.len()))))
        .collect::<Result<Vec<_>, _>>()?;
    let events_path = dir.join("truth/teaching.jsonl");
    let events: Vec<(usize, TruthEvent)> = read_jsonl_lines(&events_path)?;
    check_count(
        &events_path,
        end_line(&events),
        "teaching events",
        events.len(),
        meta.steps,
    )?;
    let poses_path = dir.join("truth/poses.tum");
    let poses_text = read_text(&poses_path)?;
    let poses: Vec<Pose2> = tum::parse_trajectory(&poses_path, &poses_text)?
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    let lines = poses_text.lines().count().max(1);
    check_count(&poses_path, lines, "poses", poses.len(), meta.frames)?;
    let utterances_path = dir.join("truth/utterances.jsonl");
    let utterances: Vec<(usize, UtteranceTruth)> = read_jsonl_lines(&utterances_path)?;
    let end = end_line(&utterances);
    check_count(
        &utterances_path,
        end,
        "utterances",
        utterances.len(),
        meta.steps,
    )?;
    let pgm_path = dir.join("truth/map.pgm");
    let pgm = crate::io::read_bytes(&pgm_path)?;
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
        queries,
        truth: GroundTruth {
            poses,
            events: events.into_iter().map(|(_, e)| e).collect(),
            map,
            utterances: utterances.into_iter().map(|(_, u)| u).collect(),
            queries: query_truth,
        },
        sources,
    })
}

/// The farthest an odometry reading may lie from the origin (m): beyond any world.
const MAX_ODOMETRY: f64 = 1e6;

/// Fails unless the record's time is finite and after the frame before's (`before`).
fn check_time(
    path: &Path,
    line: usize,
    r: &ObservationRecord,
    before: Option<f64>,
) -> Result<(), FileError> {
    if r.time.is_finite() && before.is_none_or(|t| r.time > t) {
        return Ok(());
    }
    let after = before.map_or(String::new(), |t| {
        format!(", not after the frame before's {t}")
    });
    let message = format!("{}{after}: times must be finite and increase", r.time);
    Err(FileError::parse(path, line, "time", message))
}

/// `scans.npy` (`frames × beams` float32, every range in `[0, max_range]`) and
/// `odometry.npy` (`frames × 3`: x, y, θ, finite, within [`MAX_ODOMETRY`]) of the session
/// in `dir`, checked against `meta`; an error names the array, its row (the frame) and
/// column.
fn read_arrays(dir: &Path, meta: &SessionMeta) -> Result<(Vec<f32>, Vec<Pose2>), FileError> {
    let (scans_path, odometry_path) = (dir.join("scans.npy"), dir.join("odometry.npy"));
    let (shape, scans) = npy::read_npy::<f32>(&scans_path)?;
    let says = format!(
        "session.json says {} frames of lidar.beams = {}",
        meta.frames, meta.lidar.beams
    );
    let bad =
        |path: &Path, field: String, message: String| FileError::parse(path, 1, field, message);
    if meta.lidar.beams == 0 || shape != (meta.frames, meta.lidar.beams) {
        return Err(bad(
            &scans_path,
            "shape".into(),
            format!("{shape:?}; {says}"),
        ));
    }
    let max = meta.lidar.max_range;
    if let Some(k) = scans.iter().position(|&v| !(0.0..=max as f32).contains(&v)) {
        let (frame, beam) = (k / shape.1, k % shape.1);
        let message = format!("{}: ranges lie in [0, lidar.max_range = {max}]", scans[k]);
        return Err(bad(&scans_path, format!("[{frame}, {beam}]"), message));
    }
    let (shape, values) = npy::read_npy::<f64>(&odometry_path)?;
    if shape != (meta.frames, 3) {
        let message = format!(
            "{shape:?}; session.json says {} frames of x, y, θ",
            meta.frames
        );
        return Err(bad(&odometry_path, "shape".into(), message));
    }
    let far = |v: f64| !v.is_finite() || v.abs() > MAX_ODOMETRY;
    let mut odometry = Vec::with_capacity(meta.frames);
    for (frame, row) in values.chunks_exact(3).enumerate() {
        if far(row[0]) || far(row[1]) || !row[2].is_finite() {
            let [x, y, theta] = [row[0], row[1], row[2]].map(short);
            let message = format!(
                "({x}, {y}, {theta}): a reading must be finite, within {MAX_ODOMETRY:.0e} m"
            );
            return Err(bad(&odometry_path, format!("[{frame}]"), message));
        }
        odometry.push(Pose2::new(row[0], row[1], row[2]));
    }
    Ok((scans, odometry))
}

/// `v` as an error shows it: in exponent form when large.
fn short(v: f64) -> String {
    if v.is_finite() && v.abs() < 1e6 {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// Fails unless the observation records agree with `session.json` (`meta`): one per
/// frame, numbered in order, their times increasing, the teaching steps
/// 1, 2, … `meta.steps` in order, every image of the vision's dimensions. A session
/// edited by hand or cut short is refused, naming the line, rather than learned from.
fn check_observations(
    path: &Path,
    meta: &SessionMeta,
    records: &[(usize, ObservationRecord)],
) -> Result<(), FileError> {
    let mut steps = 0;
    for (k, (line, r)) in records.iter().enumerate() {
        let line = *line;
        let frame = || format!("frame {} where frame {k} was due", r.frame);
        require_equal(path, line, "frame", r.frame, k, frame)?;
        check_time(path, line, r, k.checked_sub(1).map(|p| records[p].1.time))?;
        if let Some(t) = &r.teaching {
            steps += 1;
            let step = || format!("step {} where step {steps} was due", t.step);
            require_equal(path, line, "teaching.step", t.step, steps, step)?;
            let (dimensions, image) = (meta.vision.dimensions, t.image.len());
            let says = || {
                format!(
                    "{image} image dimensions; session.json says vision.dimensions = {dimensions}"
                )
            };
            require_equal(path, line, "teaching.image", image, dimensions, says)?;
        }
    }
    let end = end_line(records);
    check_count(path, end, "frames", records.len(), meta.frames)?;
    check_count(path, end, "teaching steps", steps, meta.steps)
}

/// Fails unless `path`, which ends at line `end`, holds as many `what` (`found`) as
/// `session.json` declares.
fn check_count(
    path: &Path,
    end: usize,
    what: &str,
    found: usize,
    declared: usize,
) -> Result<(), FileError> {
    let says = || format!("{found} {what}; session.json declares {declared}");
    require_equal(path, end, what, found, declared, says)
}

/// Fails with `message()` about `field` at `line` of `path` unless `found == due`.
fn require_equal(
    path: &Path,
    line: usize,
    field: &str,
    found: usize,
    due: usize,
    message: impl FnOnce() -> String,
) -> Result<(), FileError> {
    if found == due {
        return Ok(());
    }
    Err(FileError::parse(path, line, field, message()))
}

/// The line of the last of `records` (1 if there are none).
fn end_line<T>(records: &[(usize, T)]) -> usize {
    records.last().map_or(1, |(line, _)| *line)
}

fn read_jsonl<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>, FileError> {
    Ok(read_jsonl_lines(path)?
        .into_iter()
        .map(|(_, r)| r)
        .collect())
}

/// The records of a JSON-lines file with their line numbers (blank lines skipped).
fn read_jsonl_lines<T: DeserializeOwned>(path: &Path) -> Result<Vec<(usize, T)>, FileError> {
    read_text(path)?
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l)
                .map(|r| (k + 1, r))
                .map_err(|e| FileError::parse(path, k + 1, "record", e.to_string()))
        })
        .collect()
}
