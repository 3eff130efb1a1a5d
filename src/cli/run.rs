//! `spcoslam run` (simulate → learn → evaluate) and `spcoslam learn` (a saved session).

use super::output::{note_if_moved, OutputArgs, Progress};
use super::simulate::load_scenario;
use anyhow::Result;
use clap::Args;
use spcoslam::engine::{EngineParams, Method};
use spcoslam::experiment::{
    learn_session, run_scenario, session_summary, LiveStream, Navigation, RunRequest,
};
use spcoslam::nav::Tracking;
use spcoslam::session::load_session;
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
            ..SlamParams::read_or_default(self.slam_params.as_deref())?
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
    /// What to learn and where it goes: `methods` with `params` into `out`, which may not
    /// be, hold or lie inside the `--slam-params` file either.
    pub fn request<'a>(
        &'a self,
        methods: &'a [Method],
        params: &'a EngineParams,
        out: &'a Path,
    ) -> RunRequest<'a> {
        RunRequest {
            methods,
            params,
            out,
            force: self.output.force,
            inputs: self.model.slam_params.as_slice(),
        }
    }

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
    /// Where the run streams to.
    fn live(&self) -> LiveStream {
        #[cfg(feature = "rerun")]
        return LiveStream {
            file: self.rerun.clone(),
            connect: self.rerun_connect,
        };
        #[cfg(not(feature = "rerun"))]
        LiveStream::default()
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
    let out = args
        .learn
        .output
        .dir_or_fresh(&format!("runs/{}-seed{seed}-run", scenario.name));
    let params = args.learn.engine_params(seed, slam);
    let request = args.learn.request(&methods, &params, &out);
    let progress = Progress::new(args.learn.output.shows_progress());
    let navigation = args.nav.navigation();
    let live = args.live();
    let (done, session) = run_scenario(
        &scenario,
        &request,
        &navigation,
        args.keep_session,
        &live,
        &progress,
    )?;
    eprintln!("simulated {}", session_summary(&session));
    note_if_moved(&out, &done.dir);
    say!("{}", done.table)?;
    let seconds = started.elapsed().as_secs_f64();
    eprintln!("whole run {seconds:.1} s -> {}", done.dir.display());
    Ok(())
}

/// Runs `spcoslam learn`.
pub fn run_learn(args: &LearnArgs) -> Result<()> {
    let methods = parse_methods(&args.learn.method)?;
    let slam = args.learn.model.slam()?;
    let session = load_session(&args.session)?;
    let meta = &session.meta;
    let out = args
        .learn
        .output
        .dir_or_fresh(&format!("runs/{}-seed{}-learn", meta.scenario, meta.seed));
    let params = args.learn.engine_params(meta.seed, slam);
    let request = args.learn.request(&methods, &params, &out);
    let progress = Progress::new(args.learn.output.shows_progress());
    let done = learn_session(&session, &args.session, &request, &progress)?;
    note_if_moved(&out, &done.dir);
    say!("{}", done.table)?;
    eprintln!("-> {}", done.dir.display());
    Ok(())
}
