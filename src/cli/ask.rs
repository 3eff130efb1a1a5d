//! `spcoslam ask --model DIR "<utterance>"`: place recognition on a saved model.

use anyhow::{Context, Result};
use clap::Args;
use spcoslam::experiment::{ask, model_path};
use spcoslam::report::read_model;
use std::path::PathBuf;

/// Arguments of `spcoslam ask`.
#[derive(Debug, Args)]
pub struct AskArgs {
    /// A method's output directory (holding `model.json`) or the model file itself.
    #[arg(long)]
    pub model: PathBuf,
    /// The utterance, in romaji syllables (e.g. "kyuukeijoniiqte"; spaces between
    /// words, as in "kyuukeijo ni iqte", are ignored: the recognizer hears syllables).
    pub utterance: String,
    /// Seed of the candidate positions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also print the N most probable word sequences under the learned language model
    /// (unknown words marked `?`).
    #[arg(long, default_value_t = 1)]
    pub nbest: usize,
}

/// Runs `spcoslam ask`.
pub fn run(args: &AskArgs) -> Result<()> {
    let path = model_path(&args.model)?;
    let model = read_model(&path)?;
    let answer = ask(&model, &args.utterance, args.seed, args.nbest)
        .with_context(|| format!("{}", path.display()))?;
    say!("{answer}")?;
    Ok(())
}
