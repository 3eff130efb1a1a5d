//! Learning in the loop: the scenario simulated frame by frame and every online method
//! learning from each frame as it is produced, with no session written or held in full.

use super::learn::{check_snapshots, learn_and_score, score, Scored};
use super::navigate::{navigate, navigate_at, Navigation};
use super::run_dir::write_run;
use super::{ExperimentError, Observer};
use crate::engine::{EngineError, EngineParams, Learned, Method, OnlineRun, UpdateView};
use crate::eval::learning::StepScores;
use crate::eval::navigation::{NavAtStep, NavScores};
use crate::session::Session;
use crate::sim::{simulate_streamed, test_utterances, Scenario, SimError};
use std::path::Path;

/// Why a frame could not be simulated or learned from.
enum LoopError {
    Sim(SimError),
    Learn(Method, EngineError),
}

impl From<SimError> for LoopError {
    fn from(e: SimError) -> Self {
        LoopError::Sim(e)
    }
}

/// Simulates `scenario` while every online one of `methods` learns from each frame as it
/// is simulated ([`OnlineRun`]); the batch method (D), if asked for, learns from the
/// session afterwards. The session returned holds the scans only if `keep_ranges` (or D
/// needs them). Per online method what it learned, in `methods` order.
pub fn simulate_and_learn(
    scenario: &Scenario,
    methods: &[Method],
    params: &EngineParams,
    keep_ranges: bool,
    observer: &dyn Observer,
) -> Result<(Session, Vec<(Method, Learned)>), ExperimentError> {
    let sim_error = |source| ExperimentError::Sim {
        scenario: scenario.source.path().to_path_buf(),
        source,
    };
    let (queries, _) = test_utterances(scenario).map_err(sim_error)?;
    let mut runs = Vec::new();
    for &method in methods.iter().filter(|m| m.online()) {
        let run = OnlineRun::new(&scenario.lidar, &queries, method, params)
            .map_err(|source| ExperimentError::Learn { method, source })?;
        runs.push((method, run));
    }
    let keep_ranges = keep_ranges || methods.iter().any(|m| !m.online());
    let mut sink = |o: &crate::session::Observation| {
        for (method, run) in runs.iter_mut() {
            let watch = |view: &UpdateView<'_>| observer.update(*method, params, view);
            run.observe(o, &watch)
                .map_err(|e| LoopError::Learn(*method, e))?;
        }
        Ok(())
    };
    let session = simulate_streamed(scenario, &|_, _, _| {}, keep_ranges, &mut sink).map_err(
        |e| match e {
            LoopError::Sim(source) => sim_error(source),
            LoopError::Learn(method, source) => ExperimentError::Learn { method, source },
        },
    )?;
    let learned = runs.into_iter().map(|(m, run)| (m, run.finish())).collect();
    Ok((session, learned))
}

/// [`simulate_and_learn`], then each method's drives to the places its test utterances
/// name ([`navigate`]; and at `navigation.at_steps`), then the run directory under `out` as
/// [`super::learn_into`] writes it for a saved session, the drives in each scorecard;
/// returns the session and the scorecard table.
pub fn simulate_and_learn_into(
    scenario: &Scenario,
    methods: &[Method],
    params: &EngineParams,
    keep_ranges: bool,
    navigation: &Navigation,
    out: &Path,
    observer: &dyn Observer,
) -> Result<(Session, String), ExperimentError> {
    // Before any work: a snapshot outside the session is refused, not found at the end.
    check_snapshots(scenario.steps, &params.snapshots)?;
    let (session, learned) = simulate_and_learn(scenario, methods, params, keep_ranges, observer)?;
    let mut learned: Vec<Option<(Method, Learned)>> = learned.into_iter().map(Some).collect();
    let mut take = |method: Method| {
        let learned = &mut learned;
        scored_with_drives(
            scenario, &session, learned, method, params, navigation, observer,
        )
    };
    let table = write_run(&session, methods, params, out, observer, &mut take)?;
    Ok((session, table))
}

/// Learns every one of `methods` from the saved or simulated `session` of `scenario`,
/// drives as [`simulate_and_learn_into`] does, and writes the run directory under `out`;
/// returns the scorecard table. (For a run that must simulate first, as the rerun
/// stream, which shows the ground truth with every update, does.)
pub fn learn_and_drive_into(
    scenario: &Scenario,
    session: &Session,
    methods: &[Method],
    params: &EngineParams,
    navigation: &Navigation,
    out: &Path,
    observer: &dyn Observer,
) -> Result<String, ExperimentError> {
    check_snapshots(session.meta.steps, &params.snapshots)?;
    let mut take = |method: Method| {
        scored_with_drives(
            scenario,
            session,
            &mut [],
            method,
            params,
            navigation,
            observer,
        )
    };
    write_run(session, methods, params, out, observer, &mut take)
}

/// What `method` learned in the loop (taken from `learned`; a method not there, the
/// batch one, learns from `session` now), scored, with its drives after learning.
pub(super) fn scored_with_drives(
    scenario: &Scenario,
    session: &Session,
    learned: &mut [Option<(Method, Learned)>],
    method: Method,
    params: &EngineParams,
    navigation: &Navigation,
    observer: &dyn Observer,
) -> Result<Scored, ExperimentError> {
    let slot = learned
        .iter_mut()
        .find(|l| l.as_ref().is_some_and(|(m, _)| *m == method));
    let mut scored = match slot.and_then(Option::take) {
        Some((_, l)) => score(session, l, params),
        None => learn_and_score(session, method, params, observer)?,
    };
    let started = std::time::Instant::now();
    let learned = &scored.learned;
    let (drives, scores) = navigate(scenario, session, method, learned, params, navigation)?;
    let seconds = started.elapsed().as_secs_f64();
    observer.note(&format!(
        "{method}: {} drives in {seconds:.1} s",
        drives.len()
    ));
    let last = session.meta.steps;
    record_drives(&mut scored.steps, last, scores.as_ref());
    (scored.card.drives, scored.card.navigation) = (drives, scores);
    for &step in &navigation.at_steps {
        let at = navigate_at(scenario, session, &scored.learned, step, params, navigation)?;
        if let Some((drives, scores)) = at {
            if step != last {
                record_drives(&mut scored.steps, step, scores.as_ref());
            }
            let at_step = NavAtStep {
                step,
                scores,
                drives,
            };
            scored.card.navigation_at.push(at_step);
        }
    }
    Ok(scored)
}

/// The SR and SPL of drives at teaching `step` in its record of `steps` (the drives
/// after the session belong to the last step).
fn record_drives(steps: &mut [StepScores], step: usize, scores: Option<&NavScores>) {
    if let Some(record) = steps.iter_mut().find(|s| s.step == step) {
        record.nav_sr = scores.map(|s| s.success_rate);
        record.nav_spl = scores.map(|s| s.spl);
    }
}
