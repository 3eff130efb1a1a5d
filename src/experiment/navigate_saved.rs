//! "Go to X" with a saved run: the utterance recognized with a method's `model.json`,
//! the goal driven to on the map its `trajectory.tum` rebuilds from the session's scans,
//! in the session's world, from where the session left the robot.

use super::ask::{ask, model_path, Answer};
use super::navigate::{DriveStart, Driver, Navigation, Target, DRIVE_FRAMES};
use super::run_dir::draw_map;
use super::ExperimentError;
use crate::config::SourceFile;
use crate::eval::navigation::DriveScore;
use crate::eval::place_recognition::name_rectangles;
use crate::io::{read_text, tum};
use crate::render::Canvas;
use crate::report::read_model;
use crate::session::{load_session, Session};
use crate::sim::Scenario;
use crate::slam::{map_along, OccupancyMap, SlamParams};
use std::path::{Path, PathBuf};

/// One drive of a saved run.
pub struct SavedDrive {
    /// The recognition of the utterance.
    pub answer: Answer,
    /// The name of the session's the utterance says (the longest found in it), if any:
    /// the drive is scored against the places bearing it at the end of the session.
    pub name: Option<String>,
    /// The drive, scored (`success` false and `shortest` `None` when the utterance names
    /// no place of the session).
    pub drive: DriveScore,
    /// The method's map with its position distributions and the drive.
    pub picture: Canvas,
}

/// The drive as `navigate` prints it: what was heard and recognized, the goal, the
/// drive and, when the utterance says a name of the session, whether it arrived.
impl std::fmt::Display for SavedDrive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = &self.drive;
        let [x, y] = self.answer.position;
        writeln!(f, "heard words: {}", self.answer.heard.join(" | "))?;
        writeln!(f, "recognized position: ({x:.2}, {y:.2})")?;
        match d.goal {
            Some([gx, gy]) => writeln!(f, "goal on the map: ({gx:.2}, {gy:.2})")?,
            None => writeln!(f, "goal on the map: none")?,
        }
        let [ex, ey] = d.end;
        writeln!(
            f,
            "drove {:.2} m in {:.1} s, {} bumps, {} safety stops: {:?}, stopped at ({ex:.2}, {ey:.2})",
            d.length, d.seconds, d.bumps, d.stops, d.outcome
        )?;
        match &self.name {
            Some(name) => write!(
                f,
                "arrived at a place named {name}: {} (SPL {:.2}; shortest path {})",
                if d.success { "yes" } else { "no" },
                d.spl(),
                d.shortest.map_or("none".into(), |l| format!("{l:.2} m"))
            ),
            None => write!(
                f,
                "arrived: not scored (the utterance says no name of the session)"
            ),
        }
    }
}

/// Where a saved run's parts are: a method's directory (`model.json`, `trajectory.tum`),
/// the session it learned from and the filter parameters (`slam.toml`) it ran with.
#[derive(Debug, Clone)]
pub struct SavedRun {
    /// The method's directory.
    pub method: PathBuf,
    /// The session directory.
    pub session: PathBuf,
    /// The run's `slam.toml`.
    pub slam: PathBuf,
}

impl SavedRun {
    /// The parts of the run `dir` names (a method's directory, or the run's with one
    /// method): the session is `session` if given, else the run's kept one (`run
    /// --keep-session`).
    pub fn find(dir: &Path, session: Option<&Path>) -> Result<Self, ExperimentError> {
        let model = model_path(dir)?;
        let method = model.parent().unwrap_or(Path::new(".")).to_path_buf();
        let run = method.parent().unwrap_or(Path::new(".")).to_path_buf();
        let session = match session {
            Some(s) => s.to_path_buf(),
            None if run.join("session/session.json").exists() => run.join("session"),
            None => {
                return Err(ExperimentError::Invalid(format!(
                    "{}: no session in this run (`run --keep-session` keeps it); give the \
                     session it learned from with --session",
                    run.display()
                )))
            }
        };
        Ok(Self {
            slam: run.join("slam.toml"),
            method,
            session,
        })
    }

    /// Every file and directory the drive reads.
    pub fn inputs(&self) -> [&Path; 3] {
        [&self.method, &self.session, &self.slam]
    }
}

/// Drives the robot of `run`'s session to where `utterance` (romaji) names, on the map of
/// `run`'s method, as `navigation` says (its limits and tracking).
pub fn navigate_saved(
    run: &SavedRun,
    utterance: &str,
    navigation: &Navigation,
) -> Result<SavedDrive, ExperimentError> {
    let model = read_model(&run.method.join("model.json"))?;
    let slam: SlamParams = SourceFile::read(&run.slam)?.parse()?;
    slam.validate()?;
    let session = load_session(&run.session)?;
    let scenario = Scenario::load_with_world(
        &run.session.join("scenario.toml"),
        &run.session.join("world.toml"),
    )?
    .with_seed(session.meta.seed);
    let answer = ask(&model, utterance, session.meta.seed, 1)?;
    let (map, estimate) = saved_map(run, &session, &slam)?;
    let last = session.observations.len() - 1;
    let from = DriveStart {
        step: session.meta.steps,
        frame: last,
        estimate,
    };
    let named = named_query(&session, utterance);
    let rectangles = named.and_then(|q| name_rectangles(&session, from.step, q));
    let queries = session.queries.len();
    let target = Target {
        place: named.map_or("", |q| &session.truth.queries[q].place),
        rectangles: rectangles.as_deref(),
        // Noise streams no drive of the run used.
        frame: last + (queries + 1) * DRIVE_FRAMES,
    };
    let tracking = (navigation.tracking, session.meta.seed);
    let mut driver = Driver::new(&scenario, &session, (&map, &slam), &from, tracking)?;
    let limits = &navigation.limits;
    let drive = driver.drive(Some(answer.position), &target, limits)?;
    let frames = session.truth.poses.len();
    let drawn = [(drive.path.clone(), drive.success)];
    let threshold = slam.occupied_threshold;
    let picture = draw_map(&session, &map, &model, threshold, frames, &drawn);
    Ok(SavedDrive {
        answer,
        name: named.map(|q| session.truth.queries[q].name.clone()),
        drive,
        picture,
    })
}

/// The map of `run`'s method, rebuilt along its saved path from `session`'s scans, and
/// the last pose of that path.
pub fn saved_map(
    run: &SavedRun,
    session: &Session,
    slam: &SlamParams,
) -> Result<(OccupancyMap, crate::math::Pose2), ExperimentError> {
    let path = run.method.join("trajectory.tum");
    let poses = tum::parse_trajectory(&path, &read_text(&path)?)?;
    let observations = &session.observations;
    let mut scans = Vec::with_capacity(poses.len());
    for (k, (time, pose)) in poses.iter().enumerate() {
        let frame = observations.partition_point(|o| o.time < *time);
        match observations.get(frame) {
            Some(o) if o.time == *time => scans.push((*pose, o.ranges.as_slice())),
            _ => {
                return Err(ExperimentError::Invalid(format!(
                    "{}: pose {} (time {time}): {} has no frame at that time, so it is \
                     not the session this run learned from",
                    path.display(),
                    k + 1,
                    run.session.display()
                )))
            }
        }
    }
    let Some(&(_, last)) = poses.last() else {
        return Err(ExperimentError::Invalid(format!(
            "{}: no poses",
            path.display()
        )));
    };
    Ok((map_along(scans, slam, &session.meta.lidar), last))
}

/// The test utterance whose name `utterance` says (spaces ignored; the longest such name,
/// the first of its utterances at the end of the session), if any.
fn named_query(session: &Session, utterance: &str) -> Option<usize> {
    let spoken: String = utterance.split_whitespace().collect();
    let steps = session.meta.steps;
    let queries = session.truth.queries.iter().enumerate();
    let current = queries.filter(|(q, _)| name_rectangles(session, steps, *q).is_some());
    let said = current.filter(|(_, u)| {
        let name: String = u.name.split_whitespace().collect();
        !name.is_empty() && spoken.contains(&name)
    });
    said.max_by(|a, b| a.1.name.len().cmp(&b.1.name.len()).then(b.0.cmp(&a.0)))
        .map(|(q, _)| q)
}
