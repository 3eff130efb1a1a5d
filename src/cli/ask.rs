//! `spcoslam ask --model DIR "<utterance>"`: place recognition on a saved model.

use anyhow::{bail, Context, Result};
use clap::Args;
use spcoslam::concepts::{concept_posterior, hypotheses, recognize_place, WordChannel};
use spcoslam::concepts::{query_error_rate, RECOGNITION_NBEST};
use spcoslam::lexicon::{nbest_lattice, Scales, UNKNOWN};
use spcoslam::report::{read_model, ModelFile};
use spcoslam::rng::{stream, Channel};
use spcoslam::speech::{ids_to_romaji, parse_romaji, Lattice};
use std::path::{Path, PathBuf};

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

/// The model file that `model` names: itself, or the `model.json` in it. A run
/// directory, which holds one per method, is refused with the methods it holds.
pub fn model_path(model: &Path) -> Result<PathBuf> {
    if !model.is_dir() {
        return Ok(model.to_path_buf());
    }
    let path = model.join("model.json");
    if path.exists() {
        return Ok(path);
    }
    let mut methods: Vec<String> = std::fs::read_dir(model)
        .with_context(|| format!("{}: cannot read", model.display()))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("model.json").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    methods.sort();
    if methods.is_empty() {
        bail!(
            "{}: no model.json here (`run` and `learn` write one per method)",
            model.display()
        );
    }
    bail!(
        "{}: a run directory with one model per method ({}): name one, e.g. {}",
        model.display(),
        methods.join(", "),
        model.join(&methods[0]).display()
    )
}

/// Runs `spcoslam ask`.
pub fn run(args: &AskArgs) -> Result<()> {
    let path = model_path(&args.model)?;
    let model = read_model(&path)?;
    let spoken: String = args.utterance.split_whitespace().collect();
    if spoken.is_empty() {
        bail!("the utterance is empty: say the place in romaji, e.g. \"toire ni iqte\"");
    }
    let syllables =
        parse_romaji(&spoken).with_context(|| format!("the utterance `{}`", args.utterance))?;
    let lattice = Lattice::from_sequence(&syllables)
        .with_context(|| format!("the utterance `{}`", args.utterance))?;
    let lm = model.language_model();
    // The paper's 10-best for place recognition; more are printed if asked for.
    let list = nbest_lattice(
        &lm,
        &lattice,
        Scales::default(),
        RECOGNITION_NBEST.max(args.nbest),
    );
    let used = hypotheses(&lm, &list[..list.len().min(RECOGNITION_NBEST)]);
    // Word ids of the language model, which are the concept state's (see `concept_state`).
    let ids: Vec<u32> = used[0]
        .words
        .iter()
        .copied()
        .filter(|&w| w != UNKNOWN)
        .collect();
    let words: Vec<&str> = ids
        .iter()
        .filter_map(|&id| ModelFile::lexicon_index(id))
        .map(|i| model.lexicon[i].0.as_str())
        .collect();
    let state = model.concept_state();
    let mut rng = stream(args.seed, Channel::Evaluation, 0);
    let channel = WordChannel::for_query(&lm, &lattice);
    let Some([x, y]) = recognize_place(&state, &used, &channel, &model.params, &mut rng) else {
        anyhow::bail!(
            "{}: the model has no position distributions",
            path.display()
        );
    };
    say!("heard words: {}", words.join(" | "))?;
    if args.nbest > 1 {
        for (rank, d) in list.iter().take(args.nbest).enumerate() {
            let spelled: Vec<String> = d
                .words
                .iter()
                .map(|w| {
                    let marker = if lm.known(w).is_some() { "" } else { "?" };
                    format!("{}{marker}", ids_to_romaji(w))
                })
                .collect();
            say!(
                "  {:>2}. {}  (ln score {:.2})",
                rank + 1,
                spelled.join(" | "),
                d.log_score
            )?;
        }
    }
    say!("position: ({x:.2}, {y:.2})")?;
    say!(
        "heard through a syllable edit channel at error rate {:.2}",
        query_error_rate(&lattice)
    )?;
    let posterior = concept_posterior(&state, &used, &channel, model.params.beta);
    let best = (0..posterior.len()).max_by(|&a, &b| posterior[a].total_cmp(&posterior[b]));
    if let Some(l) = best {
        let c = &model.concepts[l];
        let mut top: Vec<(u32, &str)> = c
            .words
            .iter()
            .map(|&(w, n)| (n, model.lexicon[w].0.as_str()))
            .collect();
        top.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(b.1)));
        let top: Vec<String> = top
            .iter()
            .take(5)
            .map(|(n, w)| format!("{w} ({n})"))
            .collect();
        say!(
            "concept {l} ({} events, posterior {:.2}): {}",
            c.n,
            posterior[l].exp(),
            top.join(", ")
        )?;
    }
    Ok(())
}
