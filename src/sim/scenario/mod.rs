//! Scenario files (`scenarios/*.toml`): which world, which seed, the tour of teaching
//! places, the robot and its sensors. See `scenarios/office.toml` for every key. The
//! file's format is in `file`, its checks in `validate`, its layouts over the session in
//! `phases`.

mod file;
mod phases;
mod validate;

pub use file::BALANCED;
pub use phases::Phase;
pub use validate::{Rename, Tour};

use super::embedded;
use super::world::World;
use crate::config::{ConfigError, SourceFile};
use crate::sensors::{LidarConfig, OdometryConfig, RobotConfig, VisionConfig};
use crate::speech::{Phrase, SpeechConfig};
use file::ScenarioFile;
use phases::{check_tour_reachable, phase_at, phase_index, phases};
use std::path::{Path, PathBuf};
use validate::{parse_renames, parse_tour, set_categories, validate_speech};

/// A validated scenario with its world.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (the file's stem unless given).
    pub name: String,
    /// The world file as written (for provenance in the session).
    pub world_source: SourceFile,
    /// The scenario file as written.
    pub source: SourceFile,
    /// The validated world.
    pub world: World,
    /// Seed of every random stream.
    pub seed: u64,
    /// Teaching events.
    pub steps: usize,
    /// Teaching order.
    pub tour: Tour,
    /// The robot.
    pub robot: RobotConfig,
    /// The laser.
    pub lidar: LidarConfig,
    /// Odometry.
    pub odometry: OdometryConfig,
    /// Image features.
    pub vision: VisionConfig,
    /// The speech channel.
    pub speech: SpeechConfig,
    /// The carrier phrases, parsed.
    pub phrases: Vec<Phrase>,
    /// Name changes, sorted by step.
    pub renames: Vec<Rename>,
    /// The world's layouts over the session, by first step: one without `[[change]]`s,
    /// then one more per step with a change. Each is rasterised for this robot.
    pub phases: Vec<Phase>,
}

/// Path of the default scenario, which is embedded in the binary.
pub const DEFAULT_SCENARIO: &str = "scenarios/office.toml";

impl Scenario {
    /// Reads a scenario file and the world file it names (relative to the scenario).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let source = SourceFile::read(path)?;
        let world_path = |rel: &str| path.parent().unwrap_or(Path::new(".")).join(rel);
        Self::from_source(source, |rel| SourceFile::read(&world_path(rel)))
    }

    /// Reads a scenario file with the world file `world` in place of the one it names: a
    /// session directory's copies (its `scenario.toml` names the world as it was where
    /// the session was simulated).
    pub fn load_with_world(path: &Path, world: &Path) -> Result<Self, ConfigError> {
        let source = SourceFile::read(path)?;
        Self::from_source(source, |_| SourceFile::read(world))
    }

    /// A scenario from its file's text and its world file's (as a program that writes
    /// them holds them), checked as [`Scenario::load`] checks files.
    pub fn from_sources(scenario: SourceFile, world: SourceFile) -> Result<Self, ConfigError> {
        Self::from_source(scenario, |_| Ok(world))
    }

    /// The default scenario (`scenarios/office.toml`), from the copy inside the binary.
    pub fn embedded_default() -> Result<Self, ConfigError> {
        Self::embedded(DEFAULT_SCENARIO)
    }

    /// A scenario shipped in `scenarios/`, from the copy inside the binary.
    pub fn embedded(path: &str) -> Result<Self, ConfigError> {
        let source = embedded::source(path)?;
        let dir = Path::new(path)
            .parent()
            .unwrap_or(Path::new(""))
            .to_path_buf();
        Self::from_source(source, |rel| embedded::source(&normalize(&dir.join(rel))))
    }

    fn from_source(
        source: SourceFile,
        read_world: impl FnOnce(&str) -> Result<SourceFile, ConfigError>,
    ) -> Result<Self, ConfigError> {
        let file: ScenarioFile = source.parse()?;
        let world_source = read_world(&file.world).map_err(|e| match e {
            ConfigError::Io { path, source: io } => source.error(
                "world",
                format!("cannot read world file {}: {io}", path.display()),
            ),
            other => other,
        })?;
        let world = World::from_source(&world_source)?;
        let src = &source;
        let why = "teaching events; the longest shipped scenario has 500";
        src.check_count("steps", file.steps, (1, MAX_STEPS), why)?;
        let tour = parse_tour(src, &world, &file.tour)?;
        file.robot.validate(src)?;
        file.lidar.validate(src)?;
        file.odometry.validate(src)?;
        file.vision.validate(src)?;
        let renames = parse_renames(src, &world, &file.rename, file.steps)?;
        let (speech, phrases) = validate_speech(src, &file.speech)?;
        let mut world = world;
        set_categories(src, &mut world, &file.category)?;
        world.add_obstacles(src, &file.walls, &file.boxes)?;
        let phases = phases(src, &world_source, &world, &file)?;
        if let Tour::Places(list) = &tour {
            check_tour_reachable(src, &world, &phases, list, file.steps)?;
        }
        let name = match &file.name {
            Some(name) => {
                check_scenario_name(src, name)?;
                name.clone()
            }
            None => source
                .path()
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned()),
        };
        Ok(Scenario {
            name,
            world_source,
            source,
            world,
            seed: file.seed,
            steps: file.steps,
            tour,
            robot: file.robot,
            lidar: file.lidar,
            odometry: file.odometry,
            vision: file.vision,
            speech,
            phrases,
            renames,
            phases,
        })
    }

    /// The world's layout during the drive to teaching step `step` (1-based).
    pub fn phase_at(&self, step: usize) -> &Phase {
        phase_at(&self.phases, step)
    }

    /// Index in [`Scenario::phases`] of [`Scenario::phase_at`].
    pub fn phase_index(&self, step: usize) -> usize {
        phase_index(&self.phases, step)
    }

    /// The layout at the end of the session: what the ground-truth map shows.
    pub fn final_phase(&self) -> &Phase {
        self.phase_at(self.steps)
    }

    /// The same scenario with another seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Per obstacle of the world, whether it stands in some phase and not in another
    /// (a wall or box that appears or disappears during the session).
    pub fn changing_obstacles(&self) -> Vec<bool> {
        let first = &self.phases[0].layout;
        (0..first.len())
            .map(|o| self.phases.iter().any(|p| p.layout[o] != first[o]))
            .collect()
    }

    /// The name of place `place` at teaching step `step` (1-based), renames applied
    /// (`step = steps` gives the names at the end of the session).
    pub fn name_at(&self, place: usize, step: usize) -> &str {
        self.renames
            .iter()
            .rev()
            .find(|r| r.place == place && r.step <= step)
            .map_or(self.world.places[place].name.as_str(), |r| r.name.as_str())
    }

    /// An error pointing into the scenario file.
    pub fn error(&self, field: &str, message: impl Into<String>) -> ConfigError {
        self.source.error(field, message)
    }
}

/// `a/b/../c` → `a/c`, as a `/`-separated string (paths inside the binary).
fn normalize(path: &Path) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in path.components() {
        match c {
            std::path::Component::ParentDir => {
                parts.pop();
            }
            std::path::Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
            _ => {}
        }
    }
    PathBuf::from_iter(&parts)
        .to_string_lossy()
        .replace('\\', "/")
}

/// The most teaching steps a scenario may have.
pub const MAX_STEPS: usize = 100_000;

/// A scenario's `name` names directories (`runs/NAME-seedN`): letters, digits, `-`, `_`
/// and `.`, not starting with a `.`, so that it can neither be empty nor lead elsewhere.
fn check_scenario_name(src: &SourceFile, name: &str) -> Result<(), ConfigError> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if name.is_empty() || name.starts_with('.') || !name.chars().all(allowed) || name.len() > 100 {
        return Err(src.error(
            "name",
            format!("`{name}`: a name is 1 to 100 letters, digits, `-`, `_` or `.`, not starting with `.` (it names the run's directory)"),
        ));
    }
    Ok(())
}
