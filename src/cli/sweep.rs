//! `spcoslam sweep` (many seeds of one scenario, optionally one shard of them) and
//! `spcoslam merge` (the table of trials gathered from several sweep directories).

use super::output::{OutputArgs, Progress};
use super::run::{parse_methods, ModelOptions, NavOptions};
use super::simulate::load_scenario;
use anyhow::Result;
use clap::Args;
use spcoslam::experiment::{merge, run_sweep, Shard, SweepPlan};
use spcoslam::sim::Scenario;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `spcoslam sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scenario files, comma-separated or repeated; with several, each gets its own
    /// subdirectory (named after the scenario) and table [default: the embedded
    /// scenarios/office.toml].
    #[arg(long, value_delimiter = ',')]
    pub scenario: Vec<PathBuf>,
    /// Trials: trial j uses seed (scenario seed + j, modulo 2^64) for the session and the learners.
    #[arg(long, default_value_t = 10, value_parser = super::at_least_one)]
    pub trials: usize,
    /// Methods, comma-separated, or `all`.
    #[arg(long, default_value = "all")]
    pub methods: String,
    #[command(flatten)]
    pub model: ModelOptions,
    /// SR and SPL at `--nav-steps` go into the curves.
    #[command(flatten)]
    pub nav: NavOptions,
    /// Run only shard i of n (1-based): trials j with j mod n = i − 1.
    #[arg(long)]
    pub shard: Option<Shard>,
    /// Trials run at once (each also uses every core for its particles).
    #[arg(long, default_value_t = 2, value_parser = super::at_least_one)]
    pub parallel: usize,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Arguments of `spcoslam merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Sweep directories (each with a `trials/` folder).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged table and curves go (`table.txt`, `curves.csv`, `curves.png`): a
    /// new or empty directory, or one holding a table already (a sweep's or an earlier
    /// merge's, replaced).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `spcoslam sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    let scenarios = if args.scenario.is_empty() {
        vec![load_scenario(None)?]
    } else {
        args.scenario
            .iter()
            .map(|p| load_scenario(Some(p)))
            .collect::<Result<Vec<_>>>()?
    };
    let name = match scenarios.as_slice() {
        [one] => one.name.clone(),
        _ => "scenarios".to_string(),
    };
    let out = args.output.dir_or_fresh(&format!("runs/{name}-sweep"));
    let sources = scenarios
        .iter()
        .flat_map(|s| [s.source.path(), s.world_source.path()]);
    let slam_params = args.model.slam_params.as_deref();
    spcoslam::io::check_inputs_survive(&out, sources.chain(slam_params))?;
    for scenario in &scenarios {
        let dir = match scenarios.len() {
            1 => out.clone(),
            _ => out.join(&scenario.name),
        };
        sweep_scenario(scenario, args, &dir)?;
    }
    Ok(())
}

/// The trials of one scenario, into `out`.
fn sweep_scenario(scenario: &Scenario, args: &SweepArgs, out: &Path) -> Result<()> {
    let started = Instant::now();
    // Read once: a bad --slam-params file fails here, before any trial.
    let plan = SweepPlan {
        scenario: scenario.clone(),
        trials: args.trials,
        methods: parse_methods(&args.methods)?,
        params: args.model.engine_params(scenario.seed, args.model.slam()?),
        shard: args.shard.unwrap_or(Shard::WHOLE),
        parallel: args.parallel,
        force: args.output.force,
        navigation: args.nav.navigation(),
    };
    let aggregate = run_sweep(&plan, out, &Progress::new(false))?;
    say!("{}", aggregate.table)?;
    eprintln!(
        "{} trials in {:.0} s -> {}",
        aggregate.trials,
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// Runs `spcoslam merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    spcoslam::io::check_inputs_survive(&args.out, &args.dirs)?;
    let aggregate = merge(&args.dirs, &args.out)?;
    say!("{}", aggregate.table)?;
    eprintln!("{} trials -> {}", aggregate.trials, args.out.display());
    Ok(())
}
