//! `spcoslam navigate --run DIR "<utterance>"`: "go to X" with a saved run.

use anyhow::Result;
use clap::Args;
use spcoslam::experiment::{navigate_saved, Navigation, SavedRun};
use spcoslam::io::{check_inputs_survive, write_atomic};
use spcoslam::nav::NavLimits;
use std::path::PathBuf;

/// Arguments of `spcoslam navigate`.
#[derive(Debug, Args)]
pub struct NavigateArgs {
    /// A method's output directory of `run` or `learn` (holding `model.json` and
    /// `trajectory.tum`).
    #[arg(long)]
    pub run: PathBuf,
    /// The session it learned from [default: the run's own, kept by `run --keep-session`].
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// The utterance, in romaji syllables (e.g. "toire ni iqte").
    pub utterance: String,
    /// The picture of the drive on the method's map.
    #[arg(long, default_value = "navigate.png")]
    pub png: PathBuf,
    /// Time allowed (s of simulated time).
    #[arg(long, default_value_t = NavLimits::default().seconds, value_parser = super::positive)]
    pub seconds: f64,
}

/// Runs `spcoslam navigate`.
pub fn run(args: &NavigateArgs) -> Result<()> {
    let run = SavedRun::find(&args.run, args.session.as_deref())?;
    check_inputs_survive(&args.png, run.inputs())?;
    let navigation = Navigation {
        limits: NavLimits {
            seconds: args.seconds,
            ..NavLimits::default()
        },
        ..Navigation::default()
    };
    let saved = navigate_saved(&run, &args.utterance, &navigation)?;
    say!("{saved}")?;
    write_atomic(&args.png, &saved.picture.to_png()?)?;
    eprintln!("-> {}", args.png.display());
    Ok(())
}
