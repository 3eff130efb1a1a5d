//! `spcoslam slam`: the SLAM filter on a CARMEN log or a simulated session.

use super::output::{progress_bar, OutputArgs};
use anyhow::{bail, Result};
use clap::Args;
use indicatif::ProgressBar;
use spcoslam::experiment::{slam_into, FlaserLaser, ScanLog};
use spcoslam::session::load_session;
use spcoslam::slam::SlamParams;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `spcoslam slam`.
#[derive(Debug, Args)]
pub struct SlamArgs {
    /// A CARMEN log (FLASER, ROBOTLASER1).
    #[arg(long, conflicts_with = "session", required_unless_present = "session")]
    pub log: Option<PathBuf>,
    /// A simulated session directory.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Number of particles.
    #[arg(long, default_value_t = SlamParams::default().particles, value_parser = super::at_least_one)]
    pub particles: usize,
    /// Map resolution (m).
    #[arg(long, default_value_t = SlamParams::default().resolution, value_parser = super::positive)]
    pub resolution: f64,
    /// Seed of the filter's random streams.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Field of view of FLASER scans (degrees), which do not carry it.
    #[arg(long, default_value_t = 180.0)]
    pub fov_deg: f64,
    /// Maximum range of FLASER scans (m): readings at or above it are "no return".
    #[arg(long, default_value_t = 80.0, value_parser = super::positive)]
    pub max_range: f64,
    /// A TOML file of filter parameters (any field of `SlamParams`; others keep their
    /// defaults), e.g. params/no-loop-closure.toml for gmapping's filter without the
    /// loop search and the odometry fits. --particles and --resolution override it.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Skip malformed log lines (and count them) instead of stopping.
    #[arg(long)]
    pub lenient: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The scans of `--log` or `--session`.
fn read_input(args: &SlamArgs) -> Result<ScanLog> {
    let flaser = FlaserLaser {
        fov_deg: args.fov_deg,
        max_range: args.max_range,
    };
    match (&args.log, &args.session) {
        (Some(path), _) => {
            let (log, skipped) = ScanLog::read_log(path, flaser, args.lenient)?;
            for e in skipped.iter().take(3) {
                eprintln!("skipped {e}");
            }
            if !skipped.is_empty() {
                eprintln!(
                    "skipped {} malformed lines of {}",
                    skipped.len(),
                    path.display()
                );
            }
            Ok(log)
        }
        (None, Some(dir)) => Ok(ScanLog::from_session(load_session(dir)?)),
        (None, None) => bail!("give --log FILE or --session DIR"),
    }
}

/// Runs `spcoslam slam`.
pub fn run(args: &SlamArgs) -> Result<()> {
    let started = Instant::now();
    // Parameters first: a refused one costs no reading of the log.
    let base = SlamParams::read_or_default(args.params.as_deref())?;
    let params = SlamParams {
        particles: args.particles,
        resolution: args.resolution,
        ..base
    };
    params.validate()?;
    let log = read_input(args)?;
    let inputs: Vec<&Path> = [&args.log, &args.session, &args.params]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
        .collect();
    let bar = args.output.shows_progress().then(|| {
        progress_bar(
            log.scans.len(),
            "slam [{bar:40}] {pos}/{len} scans {elapsed}",
        )
    });
    let progress = |done: usize, _: usize| bar.iter().for_each(|b| b.set_position(done as u64));
    // Named by the log or session, made absolute so that `.` is named by its directory.
    let input = inputs.first().and_then(|p| std::path::absolute(p).ok());
    let name = input.as_deref().and_then(Path::file_stem);
    let name = name.map_or("input".into(), |n| n.to_string_lossy());
    let asked = args
        .output
        .dir_or_fresh(&format!("runs/{name}-seed{}-slam", args.seed));
    let out = (asked.as_path(), args.output.force);
    let (dir, summary) = slam_into(&log, (&params, args.seed), out, &inputs, &progress)?;
    bar.iter().for_each(ProgressBar::finish_and_clear);
    super::output::note_if_moved(&asked, &dir);
    let seconds = started.elapsed().as_secs_f64();
    eprintln!(
        "slam: {summary}; {seconds:.1} s in all -> {}",
        dir.display()
    );
    Ok(())
}
