//! `run` and `learn` whole: the output directory checked and staged before any work
//! (refused if it is, holds or lies inside an input), the methods learned and scored
//! into it ([`simulate_and_learn_into`], [`learn_into`]), the session written beside them
//! if asked, the directory committed.

use super::in_the_loop::simulate_and_learn_into;
use super::run_dir::learn_into;
use super::{ExperimentError, Navigation, Observer};
use crate::engine::{EngineParams, Method};
use crate::io::{check_inputs_survive, StagedDir};
use crate::session::{write_session, Session};
use crate::sim::Scenario;
use std::path::{Path, PathBuf};

/// What to learn and where its run directory goes.
#[derive(Debug, Clone)]
pub struct RunRequest<'a> {
    /// The methods.
    pub methods: &'a [Method],
    /// The learner's parameters.
    pub params: &'a EngineParams,
    /// The output directory.
    pub out: &'a Path,
    /// Replace a non-empty output directory.
    pub force: bool,
    /// Input files beside the scenario's or session's own (e.g. `--slam-params`), which
    /// the output may not be, hold or lie inside either.
    pub inputs: &'a [PathBuf],
}

/// Where a run streams to live (feature `rerun`): a `.rrd` file, a running viewer, or
/// neither.
#[derive(Debug, Clone, Default)]
pub struct LiveStream {
    /// The `.rrd` file.
    pub file: Option<PathBuf>,
    /// Whether to connect to a running viewer.
    pub connect: bool,
}

/// A run done.
#[derive(Debug, Clone)]
pub struct RunDone {
    /// The directory written (the one asked for, or beside it if another process filled
    /// it meanwhile).
    pub dir: PathBuf,
    /// The scorecard table.
    pub table: String,
}

/// `run`: `scenario` simulated while the online methods learn from each frame, then
/// scored, each method driving as `navigation` says (its steps are kept as snapshots
/// too); the session kept in `session/` if `keep_session`. Streamed to `live` (the
/// session simulated first, then learned from) when it names a target. Returns the
/// session too (without the scans, unless they were kept).
pub fn run_scenario(
    scenario: &Scenario,
    request: &RunRequest,
    navigation: &Navigation,
    keep_session: bool,
    live: &LiveStream,
    observer: &dyn Observer,
) -> Result<(RunDone, Session), ExperimentError> {
    let own = [scenario.source.path(), scenario.world_source.path()];
    let staged = stage(request, &own)?;
    let mut params = request.params.clone();
    for &step in &navigation.at_steps {
        if !params.snapshots.contains(&step) {
            params.snapshots.push(step);
        }
    }
    let (methods, into) = (request.methods, staged.path());
    let (session, table) = if live.file.is_some() || live.connect {
        streamed(scenario, methods, &params, navigation, into, live, observer)?
    } else {
        // The scans are kept only if the session is written.
        simulate_and_learn_into(
            scenario,
            methods,
            &params,
            keep_session,
            navigation,
            into,
            observer,
        )?
    };
    if keep_session {
        write_session(&session, &into.join("session"), false)?;
    }
    let dir = staged.commit()?;
    Ok((RunDone { dir, table }, session))
}

/// `learn`: `session` (read from `session_dir`) learned from by each method and scored.
pub fn learn_session(
    session: &Session,
    session_dir: &Path,
    request: &RunRequest,
    observer: &dyn Observer,
) -> Result<RunDone, ExperimentError> {
    let staged = stage(request, &[session_dir])?;
    let table = learn_into(
        session,
        request.methods,
        request.params,
        staged.path(),
        observer,
    )?;
    let dir = staged.commit()?;
    Ok(RunDone { dir, table })
}

/// The output directory staged, once it is known not to be, hold or lie inside one of
/// `own` inputs or the request's.
fn stage(request: &RunRequest, own: &[&Path]) -> Result<StagedDir, ExperimentError> {
    let inputs = own
        .iter()
        .copied()
        .chain(request.inputs.iter().map(PathBuf::as_path));
    check_inputs_survive(request.out, inputs)?;
    Ok(StagedDir::new(request.out, request.force)?)
}

/// The run streamed to `live`: the session simulated first (the stream shows its ground
/// truth with every update), then learned from.
#[cfg(feature = "rerun")]
fn streamed(
    scenario: &Scenario,
    methods: &[Method],
    params: &EngineParams,
    navigation: &Navigation,
    out: &Path,
    live: &LiveStream,
    observer: &dyn Observer,
) -> Result<(Session, String), ExperimentError> {
    let session =
        crate::sim::simulate(scenario, &|_, _, _| {}).map_err(|source| ExperimentError::Sim {
            scenario: scenario.source.path().to_path_buf(),
            source,
        })?;
    let learn = |observer: &dyn Observer| {
        super::learn_and_drive_into(
            scenario, &session, methods, params, navigation, out, observer,
        )
    };
    let file = live.file.as_deref();
    let table = super::live::streamed(file, live.connect, &session, observer, learn)?;
    Ok((session, table))
}

/// Without the `rerun` feature nothing streams.
#[cfg(not(feature = "rerun"))]
fn streamed(
    _: &Scenario,
    _: &[Method],
    _: &EngineParams,
    _: &Navigation,
    _: &Path,
    _: &LiveStream,
    _: &dyn Observer,
) -> Result<(Session, String), ExperimentError> {
    Err(ExperimentError::Invalid(
        "this spcoslam was built without the `rerun` feature: it cannot stream".into(),
    ))
}
