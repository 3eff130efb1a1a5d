//! `spcoslam speech ...`.

use super::simulate::load_scenario;
use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use spcoslam::sim::{speech_samples, SpeechSample};
use std::path::PathBuf;

/// Subcommands of `spcoslam speech`.
#[derive(Debug, Subcommand)]
pub enum SpeechCommand {
    /// Print sample utterances as said and as heard, with their error rates.
    Sample(SampleArgs),
}

/// Arguments of `spcoslam speech sample`.
#[derive(Debug, Args)]
pub struct SampleArgs {
    /// Scenario file [default: the embedded scenarios/office.toml].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Number of utterances (at most a million: all are made before any is printed).
    #[arg(short = 'n', default_value_t = 10, value_parser = super::at_least_one)]
    pub count: usize,
    /// Syllable error rate of the channel [default: the scenario's].
    #[arg(long)]
    pub ser: Option<f64>,
    /// Seed [default: the scenario's].
    #[arg(long)]
    pub seed: Option<u64>,
    /// One JSON object per utterance instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The most utterances `speech sample` makes.
const MAX_SAMPLES: usize = 1_000_000;

/// Runs a `spcoslam speech` subcommand.
pub fn run(cmd: &SpeechCommand) -> Result<()> {
    let SpeechCommand::Sample(args) = cmd;
    let mut scenario = load_scenario(args.scenario.as_deref())?;
    if let Some(seed) = args.seed {
        scenario = scenario.with_seed(seed);
    }
    if let Some(rate) = args.ser {
        if !(0.0..1.0).contains(&rate) {
            bail!("--ser must be in [0, 1), got {rate}");
        }
        scenario.speech.channel.error_rate = rate;
    }
    if args.count > MAX_SAMPLES {
        bail!(
            "-n {}: at most {MAX_SAMPLES} utterances (all are made before any is printed)",
            args.count
        );
    }
    let samples = speech_samples(&scenario, args.count)?;
    if args.json {
        for s in &samples {
            say!("{}", serde_json::to_string(s)?)?;
        }
        return Ok(());
    }
    for (i, s) in samples.iter().enumerate() {
        say!("{:>4}  {:<14} said  {}", i + 1, s.place, s.said)?;
        say!(
            "      {:<14} heard {}   (SER {:.2}, oracle {:.2}, {} arcs)",
            "",
            s.heard,
            s.errors as f64 / s.syllables as f64,
            s.oracle_errors as f64 / s.syllables as f64,
            s.arcs
        )?;
    }
    let total: usize = samples.iter().map(|s| s.syllables).sum();
    let rate = |f: fn(&SpeechSample) -> usize| {
        samples.iter().map(f).sum::<usize>() as f64 / total.max(1) as f64
    };
    say!(
        "{} utterances, {} syllables: 1-best SER {:.3} (configured {:.3}), lattice oracle error rate {:.3}",
        samples.len(),
        total,
        rate(|s| s.errors),
        scenario.speech.channel.error_rate,
        rate(|s| s.oracle_errors)
    )?;
    Ok(())
}
