//! Sweeps: many seeds of one scenario (trial j uses seed + j), optionally one shard of
//! them, each trial's scorecards kept in `trials/trial-NNN.json`; and merging the trials
//! of several sweep directories into one table with its curves.

use super::in_the_loop::{scored_with_drives, simulate_and_learn};
use super::learn::{check_snapshots, truth_card};
use super::navigate::Navigation;
use super::run_dir::write_slam_params;
use super::shard::Shard;
use super::{ExperimentError, Observer, Quiet};
use crate::engine::{EngineParams, Learned, Method};
use crate::io::{is_non_empty_dir, read_text, write_atomic, FileError};
use crate::nav::Tracking;
use crate::render::render_curves;
use crate::report::{sweep_curves, sweep_curves_csv, sweep_table, SweepSetup, TrialResult};
use crate::sim::Scenario;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What a sweep runs.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The scenario; trial j simulates it with seed `scenario.seed + j` (mod 2^64).
    pub scenario: Scenario,
    /// Trials in the whole sweep.
    pub trials: usize,
    /// The methods, in table order.
    pub methods: Vec<Method>,
    /// The learners' parameters (each trial's seed replaces theirs, and its snapshots are
    /// the steps of `navigation`).
    pub params: EngineParams,
    /// The share of the trials to run ([`Shard::WHOLE`]: all).
    pub shard: Shard,
    /// Trials run at once.
    pub parallel: usize,
    /// Run kept trials again instead of keeping them.
    pub force: bool,
    /// The drives after learning (and at chosen steps).
    pub navigation: Navigation,
}

impl SweepPlan {
    /// What the trials are run with ([`SweepSetup`]): kept trials and shards must agree.
    pub fn setup(&self) -> SweepSetup {
        let scenario = &self.scenario;
        SweepSetup {
            scenario: scenario.name.clone(),
            sources: SweepSetup::digest(&[scenario.world_source.text(), scenario.source.text()]),
            seed: scenario.seed,
            trials: self.trials,
            methods: self.methods.iter().map(|m| m.name().to_string()).collect(),
            settings: self.settings(),
            generator: format!("spcoslam {}", env!("CARGO_PKG_VERSION")),
        }
    }

    /// [`settings`] of its learners, and the steps they drive at and how they track their
    /// pose if not by default (not written then, so that trials run before these options
    /// existed still match).
    fn settings(&self) -> Vec<(String, String)> {
        let mut out = settings(&self.params);
        let steps = &self.navigation.at_steps;
        if !steps.is_empty() {
            let list: Vec<String> = steps.iter().map(usize::to_string).collect();
            out.push(("nav_steps".into(), list.join(",")));
        }
        let tracking = self.navigation.tracking;
        if tracking != Tracking::default() {
            out.push(("nav_tracking".into(), tracking.name().into()));
        }
        out
    }

    /// The trials of this shard.
    pub fn mine(&self) -> Vec<usize> {
        (0..self.trials).filter(|&j| self.shard.holds(j)).collect()
    }
}

/// A sweep's result: the table of its trials (`table.txt`) and how many it holds.
#[derive(Debug, Clone)]
pub struct Aggregate {
    /// The table.
    pub table: String,
    /// Trials in it.
    pub trials: usize,
}

/// The settings that shape what is learned, as `(name, value)`: the learner's options,
/// then every SLAM parameter (`slam.motion.srr`, …).
pub fn settings(params: &EngineParams) -> Vec<(String, String)> {
    let mut settings = vec![
        (
            "acoustic_scale".to_string(),
            params.lexicon.scales.acoustic.to_string(),
        ),
        ("lag".into(), params.lexicon.lag.to_string()),
        ("memory".into(), params.memory.to_string()),
        ("lexicon_chains".into(), params.lexicon_chains.to_string()),
    ];
    flatten("slam", &serde_json::json!(params.slam), &mut settings);
    settings
}

/// The leaves of `value` as `(prefix.key.key…, value)`.
fn flatten(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match value {
        serde_json::Value::Object(fields) => {
            for (key, v) in fields {
                flatten(&format!("{prefix}.{key}"), v, out);
            }
        }
        leaf => out.push((prefix.to_string(), leaf.to_string())),
    }
}

/// Runs the trials of `plan`'s shard into `out` (kept trials of the same setup are
/// kept unless `force`), then writes the table and curves of its trials 0..trials.
pub fn run_sweep(
    plan: &SweepPlan,
    out: &Path,
    observer: &dyn Observer,
) -> Result<Aggregate, ExperimentError> {
    // Before any work: a step to drive at outside the session is refused.
    check_snapshots(plan.scenario.steps, &plan.navigation.at_steps)?;
    let trials_dir = out.join("trials");
    std::fs::create_dir_all(&trials_dir).map_err(|e| FileError::io(&trials_dir, e))?;
    write_slam_params(&plan.params.slam, out)?;
    let setup = plan.setup();
    let mine = plan.mine();
    let names: Vec<&str> = plan.methods.iter().map(|m| m.name()).collect();
    observer.note(&format!(
        "sweep {}: trials {mine:?} of {} (shard {}), methods {}",
        plan.scenario.name,
        plan.trials,
        plan.shard,
        names.join(",")
    ));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.parallel)
        .build()
        .map_err(|e| ExperimentError::Invalid(format!("starting the sweep's threads: {e}")))?;
    pool.install(|| {
        mine.par_iter().try_for_each(|&j| {
            let path = trials_dir.join(format!("trial-{j:03}.json"));
            if path.exists() && !plan.force {
                return keep_trial(&path, j, &setup, observer);
            }
            let trial = run_trial(plan, j, &setup, observer)?;
            let json = serde_json::to_string(&trial)
                .map_err(|e| ExperimentError::encode(&path.display().to_string(), e))?;
            write_atomic(&path, json.as_bytes())?;
            Ok(())
        })
    })?;
    // The table of this sweep: its trials (kept or run) of 0..trials, not others the
    // directory may hold from a longer sweep.
    let (trials, beyond): (Vec<_>, Vec<_>) = read_trials(&[out.to_path_buf()])?
        .into_iter()
        .partition(|t| t.trial < plan.trials);
    if let Some(first) = beyond.first() {
        observer.note(&format!(
            "{} kept trials from trial {} on are not in this table of {} (--trials {} includes them)",
            beyond.len(),
            first.trial,
            plan.trials,
            beyond.last().map_or(0, |t| t.trial) + 1
        ));
    }
    write_aggregate(&trials, out)
}

/// Keeps the trial file at `path` if it was run with `setup`.
fn keep_trial(
    path: &Path,
    j: usize,
    setup: &SweepSetup,
    observer: &dyn Observer,
) -> Result<(), ExperimentError> {
    let kept = read_trial(path)?;
    if let Some(difference) = setup_difference(Some(setup), kept.setup.as_ref()) {
        return Err(ExperimentError::Invalid(format!(
            "{}: this kept trial was run with {difference} as now; --force runs it again",
            path.display()
        )));
    }
    observer.note(&format!("trial {j}: kept {}", path.display()));
    Ok(())
}

/// Trial `j`: its session simulated, every method learned and scored, the `truth` row
/// last.
fn run_trial(
    plan: &SweepPlan,
    j: usize,
    setup: &SweepSetup,
    observer: &dyn Observer,
) -> Result<TrialResult, ExperimentError> {
    let seed = plan.scenario.seed.wrapping_add(j as u64);
    let scenario = plan.scenario.clone().with_seed(seed);
    // A step driven at keeps its learner and map (a snapshot), which the drives need.
    let params = EngineParams {
        seed,
        snapshots: plan.navigation.at_steps.clone(),
        ..plan.params.clone()
    };
    // Learned in the loop, as `run` learns, then driven: the same scorecards as learning
    // from the saved session, with the drives.
    let (session, learned) = simulate_and_learn(&scenario, &plan.methods, &params, false, &Quiet)?;
    let mut learned: Vec<Option<(Method, Learned)>> = learned.into_iter().map(Some).collect();
    let mut methods = Vec::new();
    for &m in &plan.methods {
        let scored = scored_with_drives(
            &scenario,
            &session,
            &mut learned,
            m,
            &params,
            &plan.navigation,
            &Quiet,
        )?;
        let card = scored.card;
        observer.note(&format!(
            "trial {j} (seed {seed}) {m}: NMI(C) {:.3} NMI(i) {:.3} PRR {:.2} SR {:.2} in {:.1} s",
            card.best.nmi_c,
            card.best.nmi_i,
            card.prr,
            card.navigation.map_or(f64::NAN, |n| n.success_rate),
            card.seconds
        ));
        methods.push((card, scored.steps));
    }
    methods.push((truth_card(&session, &params)?, Vec::new()));
    Ok(TrialResult {
        trial: j,
        seed,
        setup: Some(setup.clone()),
        methods,
    })
}

/// Merges the trials of the sweep directories `dirs` into `out`: a new or empty
/// directory, or one holding a table already (a sweep's or an earlier merge's, replaced).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Aggregate, ExperimentError> {
    if is_non_empty_dir(out) && !out.join("table.txt").exists() {
        return Err(ExperimentError::Invalid(format!(
            "{}: holds files but no sweep table; merge into a new directory or a sweep's",
            out.display()
        )));
    }
    let trials = read_trials(dirs)?;
    std::fs::create_dir_all(out).map_err(|e| FileError::io(out, e))?;
    write_aggregate(&trials, out)
}

/// Every `trials/trial-*.json` under `dirs`, by trial index. A trial found twice is an
/// error (two sweeps ran the same seed), and so are trials of different setups
/// ([`SweepSetup`]: another scenario, methods or settings), which one table cannot hold.
pub fn read_trials(dirs: &[PathBuf]) -> Result<Vec<TrialResult>, ExperimentError> {
    let mut trials: Vec<TrialResult> = Vec::new();
    let mut first: Option<(PathBuf, Option<SweepSetup>)> = None;
    for dir in dirs {
        for p in trial_files(dir)? {
            let t = read_trial(&p)?;
            let (first_path, setup) = first.get_or_insert_with(|| (p.clone(), t.setup.clone()));
            if let Some(difference) = setup_difference(setup.as_ref(), t.setup.as_ref()) {
                return Err(ExperimentError::Invalid(format!(
                    "{}: run with {difference} as {}: trials of different setups cannot share a table",
                    p.display(),
                    first_path.display()
                )));
            }
            if trials.iter().any(|u| u.trial == t.trial) {
                return Err(ExperimentError::Invalid(format!(
                    "{}: trial {} was already read from another directory",
                    p.display(),
                    t.trial
                )));
            }
            trials.push(t);
        }
    }
    trials.sort_by_key(|t| t.trial);
    Ok(trials)
}

/// The `.json` files of `dir/trials`, sorted.
fn trial_files(dir: &Path) -> Result<Vec<PathBuf>, ExperimentError> {
    let folder = dir.join("trials");
    let entries = std::fs::read_dir(&folder).map_err(|e| {
        ExperimentError::Invalid(format!("{}: not a sweep directory: {e}", dir.display()))
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    Ok(paths)
}

/// One trial file.
fn read_trial(path: &Path) -> Result<TrialResult, ExperimentError> {
    serde_json::from_str(&read_text(path)?).map_err(|e| {
        ExperimentError::Invalid(format!("{}: not a trial result: {e}", path.display()))
    })
}

/// How the setup `b` of a trial differs from `a`: `field = b's value, not a's` (a trial
/// file written before setups were recorded differs from one that records it).
fn setup_difference(a: Option<&SweepSetup>, b: Option<&SweepSetup>) -> Option<String> {
    let recorded = |s: Option<&SweepSetup>| {
        if s.is_some() {
            "recorded"
        } else {
            "unrecorded"
        }
    };
    let (field, a, b) = match (a, b) {
        (Some(a), Some(b)) => a.difference(b)?,
        (None, None) => return None,
        _ => ("setup".into(), recorded(a).into(), recorded(b).into()),
    };
    Some(format!("{field} = {b}, not {a}"))
}

/// Writes the table, curves CSV and curves picture of `trials` into `out`.
fn write_aggregate(trials: &[TrialResult], out: &Path) -> Result<Aggregate, ExperimentError> {
    let table = sweep_table(trials);
    write_atomic(&out.join("table.txt"), table.as_bytes())?;
    write_atomic(&out.join("curves.csv"), sweep_curves_csv(trials).as_bytes())?;
    render_curves(&sweep_curves(trials)).save_png(&out.join("curves.png"))?;
    Ok(Aggregate {
        table,
        trials: trials.len(),
    })
}
