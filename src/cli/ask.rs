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
    say!("heard words: {}", answer.heard.join(" | "))?;
    if args.nbest > 1 {
        for (rank, (words, log_score)) in answer.nbest.iter().enumerate() {
            let spelled: Vec<String> = words
                .iter()
                .map(|(w, known)| format!("{w}{}", if *known { "" } else { "?" }))
                .collect();
            say!(
                "  {:>2}. {}  (ln score {log_score:.2})",
                rank + 1,
                spelled.join(" | "),
            )?;
        }
    }
    let [x, y] = answer.position;
    say!("position: ({x:.2}, {y:.2})")?;
    say!(
        "heard through a syllable edit channel at error rate {:.2}",
        answer.error_rate
    )?;
    if let Some(c) = answer.concept {
        let top: Vec<String> = c
            .top_words
            .iter()
            .map(|(w, n)| format!("{w} ({n})"))
            .collect();
        say!(
            "concept {} ({} events, posterior {:.2}): {}",
            c.index,
            c.events,
            c.posterior,
            top.join(", ")
        )?;
    }
    Ok(())
}
