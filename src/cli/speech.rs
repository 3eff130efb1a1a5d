//! `spcoslam speech ...`.

use super::simulate::ScenarioArgs;
use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use spcoslam::sim::speech_samples;

/// Subcommands of `spcoslam speech`.
#[derive(Debug, Subcommand)]
pub enum SpeechCommand {
    /// Print sample utterances as said and as heard, with their error rates.
    Sample(SampleArgs),
}

/// Arguments of `spcoslam speech sample`.
#[derive(Debug, Args)]
pub struct SampleArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of utterances (at most a million: all are made before any is printed).
    #[arg(short = 'n', default_value_t = 10, value_parser = super::at_least_one)]
    pub count: usize,
    /// Syllable error rate of the channel [default: the scenario's].
    #[arg(long)]
    pub ser: Option<f64>,
    /// One JSON object per utterance instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The most utterances `speech sample` makes.
const MAX_SAMPLES: usize = 1_000_000;

/// Runs a `spcoslam speech` subcommand.
pub fn run(cmd: &SpeechCommand) -> Result<()> {
    let SpeechCommand::Sample(args) = cmd;
    let mut scenario = args.scenario.load()?;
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
        for s in &samples.samples {
            say!("{}", serde_json::to_string(s)?)?;
        }
        return Ok(());
    }
    say!("{samples}")?;
    Ok(())
}
