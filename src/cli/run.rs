//! `spcoslam run` (simulate → learn → evaluate) and `spcoslam learn` (a saved session).

use super::output::{note_if_moved, OutputArgs, Progress};
use super::simulate::load_scenario;
use anyhow::{Context, Result};
use clap::Args;
use spcoslam::engine::{EngineParams, Method};
use spcoslam::experiment::{
    learn_and_drive_into, learn_into, session_summary, simulate_and_learn_into, Navigation,
};
use spcoslam::io::{check_inputs_survive, StagedDir};
use spcoslam::nav::Tracking;
use spcoslam::session::{load_session, Session};
use spcoslam::sim::{simulate, Scenario};
use spcoslam::slam::SlamParams;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The learner's settings, shared by `run`, `learn` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct ModelOptions {
    /// Particles R.
    #[arg(long, default_value_t = SlamParams::default().particles, value_parser = super::at_least_one)]
    pub particles: usize,
    /// Exponent of the lattices' acoustic probabilities in word segmentation.
    #[arg(long, default_value_t = spcoslam::lexicon::Scales::default().acoustic, value_parser = super::positive)]
    pub acoustic_scale: f64,
    /// Methods with a segmenter per particle (A-paper, B, C, A-no-lm-update):
    /// utterances each rejuvenates at each step (fixed lag).
    #[arg(long, default_value_t = spcoslam::engine::DEFAULT_REJUVENATION_LAG, value_parser = super::at_least_one)]
    pub lag: usize,
    /// Methods that forget (A+): the latest events per concept whose words and image
    /// features count.
    #[arg(long, default_value_t = spcoslam::engine::DEFAULT_MEMORY, value_parser = super::at_least_one)]
    pub memory: usize,
    /// (A), A-no-images and A+: each utterance is segmented once for all particles, by
    /// the most probable of this many chains (as `segment --session` does: LAG 50,
    /// β = 2, 5-step burn-in, pair merges, but 2 sweeps per step).
    #[arg(long, default_value_t = spcoslam::lexicon::SEARCH_CHAINS, value_parser = super::at_least_one)]
    pub lexicon_chains: usize,
    /// A TOML file of SLAM filter parameters, as `slam --params` takes (any field of
    /// `SlamParams`; the others keep their defaults), e.g. the motion noise of a robot
    /// whose odometry is better or worse than gmapping's defaults assume. --particles
    /// overrides its `particles`.
    #[arg(long)]
    pub slam_params: Option<PathBuf>,
}

impl ModelOptions {
    /// The SLAM filter's parameters, checked: `--slam-params` (or the defaults) with
    /// `--particles`.
    pub fn slam(&self) -> Result<SlamParams> {
        let params = SlamParams {
            particles: self.particles,
            ..self
                .slam_params
                .as_deref()
                .map_or(Ok(SlamParams::default()), SlamParams::read)?
        };
        params.validate()?;
        Ok(params)
    }

    /// The engine's parameters with these options, seed `seed` and the SLAM filter's
    /// `slam` (from [`ModelOptions::slam`], read once per command).
    pub fn engine_params(&self, seed: u64, slam: SlamParams) -> EngineParams {
        let mut params = EngineParams::with_seed(seed);
        params.slam = slam;
        params.lexicon.scales.acoustic = self.acoustic_scale;
        params.lexicon.lag = self.lag;
        params.memory = self.memory;
        params.lexicon_chains = self.lexicon_chains;
        params
    }
}

/// Options shared by `run` and `learn`.
#[derive(Debug, Clone, Args)]
pub struct LearnOptions {
    /// Methods: A, A-paper, B, C, D, A-no-images, A-no-lm-update, A+, comma-separated,
    /// or `all`.
    #[arg(long, default_value = "A")]
    pub method: String,
    /// Seed of the learner [default: the session's]. With `run`, the session's seed
    /// too: `run --seed N` is the sweep trial of seed N.
    #[arg(long)]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub model: ModelOptions,
    /// Teaching steps at which to draw the map with its concepts too (`map-step015.png`
    /// …, and in report.html), e.g. 15,30,50.
    #[arg(long, value_delimiter = ',')]
    pub snapshots: Vec<usize>,
    #[command(flatten)]
    pub output: OutputArgs,
}

impl LearnOptions {
    /// The engine's parameters: [`ModelOptions::engine_params`] with `--seed` (or
    /// `session_seed`) and `--snapshots`.
    pub fn engine_params(&self, session_seed: u64, slam: SlamParams) -> EngineParams {
        EngineParams {
            snapshots: self.snapshots.clone(),
            ..self
                .model
                .engine_params(self.seed.unwrap_or(session_seed), slam)
        }
    }
}

/// Arguments of `spcoslam run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Scenario file [default: the embedded scenarios/office.toml].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Also write the simulated session into the output directory (`session/`).
    #[arg(long)]
    pub keep_session: bool,
    #[command(flatten)]
    pub nav: NavOptions,
    /// Stream the run to this rerun file (`.rrd`).
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running rerun viewer.
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rerun_connect: bool,
    #[command(flatten)]
    pub learn: LearnOptions,
}

impl RunArgs {
    /// Whether the run goes to the rerun viewer.
    fn streams(&self) -> bool {
        #[cfg(feature = "rerun")]
        return self.rerun.is_some() || self.rerun_connect;
        #[cfg(not(feature = "rerun"))]
        false
    }
}

/// How the methods drive, shared by `run` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct NavOptions {
    /// Teaching steps at which each method also drives to every name in use then, from
    /// where the robot stood, on the map it had (e.g. 10,30,50; a snapshot picture is
    /// drawn at each too). It always drives after the session.
    #[arg(long, value_delimiter = ',')]
    pub nav_steps: Vec<usize>,
    /// What keeps the robot's pose while it drives: scan-matching (against the learned
    /// map, every frame) or filter (the SLAM filter kept running).
    #[arg(long, default_value = "scan-matching")]
    pub nav_tracking: Tracking,
}

impl NavOptions {
    /// The drives these options ask for.
    pub fn navigation(&self) -> Navigation {
        Navigation {
            at_steps: self.nav_steps.clone(),
            tracking: self.nav_tracking,
            ..Navigation::default()
        }
    }
}

/// Arguments of `spcoslam learn`.
#[derive(Debug, Clone, Args)]
pub struct LearnArgs {
    /// A session directory written by `spcoslam simulate`.
    #[arg(long)]
    pub session: PathBuf,
    #[command(flatten)]
    pub learn: LearnOptions,
}

/// Parses `A,B`, `all`, … into methods.
pub fn parse_methods(text: &str) -> Result<Vec<Method>> {
    if text.eq_ignore_ascii_case("all") {
        return Ok(Method::ALL.to_vec());
    }
    text.split(',')
        .map(|m| m.trim().parse::<Method>().map_err(anyhow::Error::from))
        .collect()
}

/// Runs `spcoslam run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let started = Instant::now();
    let methods = parse_methods(&args.learn.method)?;
    let slam = args.learn.model.slam()?;
    let scenario = load_scenario(args.scenario.as_deref())?;
    // `run --seed N` is the sweep trial of seed N: session and learner.
    let seed = args.learn.seed.unwrap_or(scenario.seed);
    let scenario = scenario.with_seed(seed);
    // The output directory first: one that cannot be written fails before any work.
    let base = format!("runs/{}-seed{}-run", scenario.name, scenario.seed);
    let out = args.learn.output.dir_or_fresh(&base);
    let inputs = [scenario.source.path(), scenario.world_source.path()];
    let staged = stage(&out, &args.learn, &inputs)?;
    let (params, navigation) = run_plan(args, scenario.seed, slam);
    let progress = Progress::new(args.learn.output.shows_progress());
    let into = staged.path();
    let (session, table) = if args.streams() {
        simulate_then_learn(
            args,
            &scenario,
            &methods,
            &params,
            &navigation,
            into,
            &progress,
        )?
    } else {
        // Each frame to every online method as the robot drives; the scans are kept
        // only if the session is written.
        let keep = args.keep_session;
        simulate_and_learn_into(
            &scenario,
            &methods,
            &params,
            keep,
            &navigation,
            into,
            &progress,
        )?
    };
    eprintln!("simulated {}", session_summary(&session));
    if args.keep_session {
        spcoslam::session::write_session(&session, &staged.path().join("session"), false)?;
    }
    let dir = staged.commit()?;
    note_if_moved(&out, &dir);
    say!("{table}")?;
    eprintln!(
        "whole run {:.1} s -> {}",
        started.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}

/// Runs `spcoslam learn`.
pub fn run_learn(args: &LearnArgs) -> Result<()> {
    let methods = parse_methods(&args.learn.method)?;
    let slam = args.learn.model.slam()?;
    let session = load_session(&args.session)?;
    let out = args.learn.output.dir_or_fresh(&format!(
        "runs/{}-seed{}-learn",
        session.meta.scenario, session.meta.seed
    ));
    let staged = stage(&out, &args.learn, &[args.session.as_path()])?;
    let params = args.learn.engine_params(session.meta.seed, slam);
    let progress = Progress::new(args.learn.output.shows_progress());
    let table = learn_into(&session, &methods, &params, staged.path(), &progress)?;
    let dir = staged.commit()?;
    note_if_moved(&out, &dir);
    say!("{table}")?;
    eprintln!("-> {}", dir.display());
    Ok(())
}

/// The engine's parameters of `run` and its drives: `--nav-steps` are kept as snapshots
/// too (the learner and map at a navigation step are what a snapshot keeps).
fn run_plan(args: &RunArgs, seed: u64, slam: SlamParams) -> (EngineParams, Navigation) {
    let mut params = args.learn.engine_params(seed, slam);
    let navigation = args.nav.navigation();
    for &step in &navigation.at_steps {
        if !params.snapshots.contains(&step) {
            params.snapshots.push(step);
        }
    }
    (params, navigation)
}

/// `run --rerun`: the session simulated first (the stream shows its ground truth with
/// every update), then learned from.
fn simulate_then_learn(
    args: &RunArgs,
    scenario: &Scenario,
    methods: &[Method],
    params: &EngineParams,
    navigation: &Navigation,
    out: &Path,
    progress: &Progress,
) -> Result<(Session, String)> {
    let session = simulate(scenario, &|_, _, _| {})
        .with_context(|| format!("simulating {}", scenario.source.path().display()))?;
    let learn = |observer: &dyn spcoslam::experiment::Observer| {
        learn_and_drive_into(
            scenario, &session, methods, params, navigation, out, observer,
        )
    };
    #[cfg(feature = "rerun")]
    let table = spcoslam::experiment::live::streamed(
        args.rerun.as_deref(),
        args.rerun_connect,
        &session,
        progress,
        learn,
    )?;
    #[cfg(not(feature = "rerun"))]
    let table = {
        let _ = args;
        learn(progress)?
    };
    Ok((session, table))
}

/// The output directory `out` staged, once it is known not to be, nor to hold, one of
/// `inputs` or the `--slam-params` file.
fn stage(out: &Path, learn: &LearnOptions, inputs: &[&Path]) -> Result<StagedDir> {
    let slam_params = learn.model.slam_params.as_deref();
    check_inputs_survive(out, inputs.iter().copied().chain(slam_params))?;
    Ok(StagedDir::new(out, learn.output.force)?)
}
