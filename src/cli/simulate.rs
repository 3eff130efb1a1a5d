//! `spcoslam simulate`.

use super::output::{progress_bar, OutputArgs};
use anyhow::{Context, Result};
use clap::Args;
use spcoslam::experiment::session_summary;
use spcoslam::io::{check_inputs_survive, StagedDir};
use spcoslam::session::{write_session, write_session_with_carmen};
use spcoslam::sim::{simulate, Scenario};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// The scenario a command simulates, and its seed.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// Scenario file [default: the embedded scenarios/office.toml].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Seed of every random stream [default: the scenario's].
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ScenarioArgs {
    /// The scenario, with `--seed` if given.
    pub fn load(&self) -> Result<Scenario> {
        let scenario = load_scenario(self.scenario.as_deref())?;
        Ok(match self.seed {
            Some(seed) => scenario.with_seed(seed),
            None => scenario,
        })
    }
}

/// Arguments of `spcoslam simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Also write `session.clf`, the observations as a CARMEN log for other SLAM tools
    /// (46 MB for the default session, twice the rest of it).
    #[arg(long)]
    pub carmen: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Loads the scenario named by `path`, or the embedded default.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario> {
    Ok(match path {
        Some(p) => Scenario::load(p)?,
        None => Scenario::embedded_default()?,
    })
}

/// Runs `spcoslam simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let started = Instant::now();
    let scenario = args.scenario.load()?;
    let out = args
        .output
        .dir_or_fresh(&format!("runs/{}-seed{}", scenario.name, scenario.seed));
    // A non-empty output without --force fails before the simulation, not after.
    StagedDir::check(&out, args.output.force)?;
    check_inputs_survive(&out, [scenario.source.path(), scenario.world_source.path()])?;
    let show = args.output.shows_progress();
    let bar =
        Mutex::new(show.then(|| progress_bar(1, "{prefix:>9} [{bar:40}] {pos}/{len} {elapsed}")));
    let progress = |stage: &str, done: usize, total: usize| {
        if let Ok(guard) = bar.lock() {
            if let Some(b) = guard.as_ref() {
                b.set_prefix(stage.to_string());
                b.set_length(total as u64);
                b.set_position(done as u64);
            }
        }
    };
    let session = simulate(&scenario, &progress)
        .with_context(|| format!("simulating {}", scenario.source.path().display()))?;
    if let Ok(Some(b)) = bar.lock().map(|mut g| g.take()) {
        b.finish_and_clear();
    }
    let write = if args.carmen {
        write_session_with_carmen
    } else {
        write_session
    };
    let dir = write(&session, &out, args.output.force)?;
    super::output::note_if_moved(&out, &dir);
    eprintln!(
        "simulated {}\nin {:.2} s -> {}",
        session_summary(&session),
        started.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}
