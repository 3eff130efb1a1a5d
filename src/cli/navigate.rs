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
    let d = &saved.drive;
    say!("heard words: {}", saved.answer.heard.join(" | "))?;
    let [x, y] = saved.answer.position;
    say!("recognized position: ({x:.2}, {y:.2})")?;
    match d.goal {
        Some([gx, gy]) => say!("goal on the map: ({gx:.2}, {gy:.2})")?,
        None => say!("goal on the map: none")?,
    }
    let [ex, ey] = d.end;
    say!(
        "drove {:.2} m in {:.1} s, {} bumps, {} safety stops: {:?}, stopped at ({ex:.2}, {ey:.2})",
        d.length,
        d.seconds,
        d.bumps,
        d.stops,
        d.outcome
    )?;
    match &saved.name {
        Some(name) => say!(
            "arrived at a place named {name}: {} (SPL {:.2}; shortest path {})",
            if d.success { "yes" } else { "no" },
            d.spl(),
            d.shortest.map_or("none".into(), |l| format!("{l:.2} m"))
        )?,
        None => say!("arrived: not scored (the utterance says no name of the session)")?,
    }
    write_atomic(&args.png, &saved.picture.to_png()?)?;
    eprintln!("-> {}", args.png.display());
    Ok(())
}
