//! `ask`: place recognition on a saved model — where is the place an utterance names?

use super::ExperimentError;
use crate::concepts::{concept_posterior, hypotheses, recognize_place, WordChannel};
use crate::concepts::{query_error_rate, unexplained, RECOGNITION_NBEST};
use crate::lexicon::{nbest_lattice, UNKNOWN};
use crate::report::{ModelFile, Recognition};
use crate::rng::{stream, Channel};
use crate::speech::{ids_to_romaji, parse_romaji, Lattice, MAX_UTTERANCE_SYLLABLES};
use std::path::{Path, PathBuf};

/// Words a concept shows in an [`Answer`].
const TOP_WORDS: usize = 5;

/// The answer to an utterance.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// The words heard in the most probable recognition (known words only).
    pub heard: Vec<String>,
    /// The most probable word sequences under the learned language model: each word
    /// with whether the model knows it, and the sequence's ln score.
    pub nbest: Vec<(Vec<(String, bool)>, f64)>,
    /// The position recognized, argmax_x p(x | S^(1:10), Θ).
    pub position: [f64; 2],
    /// The error rate of the syllable edit channel the words were heard through.
    pub error_rate: f64,
    /// The probability that no learned word explains the utterance
    /// ([`crate::concepts::unexplained()`]).
    pub unexplained: f64,
    /// The most probable concept given the words.
    pub concept: Option<ConceptAnswer>,
}

/// The answer as `ask` prints it: the words heard (and the n-best sequences, unknown
/// words marked `?`, when more than one was asked for), the position, the channel's error
/// rate and the concept.
impl std::fmt::Display for Answer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_unexplained() {
            let p = self.unexplained;
            writeln!(f, "don't know: no learned word explains the utterance (probability {p:.2}); the answer below is the model's guess without one")?;
        }
        write!(f, "heard words: {}", self.heard.join(" | "))?;
        if self.nbest.len() > 1 {
            for (rank, (words, log_score)) in self.nbest.iter().enumerate() {
                let spelled: Vec<String> = words
                    .iter()
                    .map(|(w, known)| format!("{w}{}", if *known { "" } else { "?" }))
                    .collect();
                let sequence = spelled.join(" | ");
                write!(
                    f,
                    "\n  {:>2}. {sequence}  (ln score {log_score:.2})",
                    rank + 1
                )?;
            }
        }
        let [x, y] = self.position;
        write!(f, "\nposition: ({x:.2}, {y:.2})")?;
        let rate = self.error_rate;
        write!(
            f,
            "\nheard through a syllable edit channel at error rate {rate:.2}"
        )?;
        if let Some(c) = &self.concept {
            let top: Vec<String> = c
                .top_words
                .iter()
                .map(|(w, n)| format!("{w} ({n})"))
                .collect();
            let (index, events, posterior) = (c.index, c.events, c.posterior);
            write!(
                f,
                "\nconcept {index} ({events} events, posterior {posterior:.2}): {}",
                top.join(", ")
            )?;
        }
        Ok(())
    }
}

impl Answer {
    /// Whether no learned word more probably than not explains the utterance.
    pub fn is_unexplained(&self) -> bool {
        self.unexplained > 0.5
    }
}

/// The concept an utterance most probably names.
#[derive(Debug, Clone, PartialEq)]
pub struct ConceptAnswer {
    /// Its index.
    pub index: usize,
    /// Its teaching events.
    pub events: u32,
    /// Its posterior probability given the words.
    pub posterior: f64,
    /// Its most counted words, with their counts.
    pub top_words: Vec<(String, u32)>,
}

/// Recognizes `utterance` (romaji syllables; spaces are ignored, the recognizer hears
/// syllables) with `model`: the paper's 10-best recognitions (and `nbest` sequences
/// reported, if more), the place from candidates drawn from `seed`'s evaluation stream.
pub fn ask(
    model: &ModelFile,
    utterance: &str,
    seed: u64,
    nbest: usize,
) -> Result<Answer, ExperimentError> {
    // (A long utterance is shown by its start.)
    let shown: String = match utterance.char_indices().nth(40) {
        Some((cut, _)) => format!(
            "{}… ({} characters)",
            &utterance[..cut],
            utterance.chars().count()
        ),
        None => utterance.to_string(),
    };
    let invalid = |message: String| ExperimentError::Utterance {
        utterance: shown.clone(),
        message,
    };
    let spoken: String = utterance.split_whitespace().collect();
    if spoken.is_empty() {
        return Err(ExperimentError::Invalid(
            "the utterance is empty: say the place in romaji, e.g. \"toire ni iqte\"".into(),
        ));
    }
    let syllables = parse_romaji(&spoken).map_err(|e| invalid(e.to_string()))?;
    if syllables.len() > MAX_UTTERANCE_SYLLABLES {
        return Err(invalid(format!(
            "{} syllables: an utterance has at most {MAX_UTTERANCE_SYLLABLES} (a spoken request of a few seconds has 10 to 30; the 10-best search grows faster than the utterance)",
            syllables.len()
        )));
    }
    let lattice = Lattice::from_sequence(&syllables).map_err(|e| invalid(e.to_string()))?;
    let lm = model
        .language_model()
        .map_err(|e| ExperimentError::Invalid(e.to_string()))?;
    let recognition = Recognition {
        seed,
        ..model.recognition_or(seed)
    };
    let list = nbest_lattice(
        &lm,
        &lattice,
        recognition.scales(),
        RECOGNITION_NBEST.max(nbest),
    );
    let used = hypotheses(&lm, &list[..list.len().min(RECOGNITION_NBEST)]);
    // Word ids of the language model, which are the concept state's (see `concept_state`).
    let heard = used[0]
        .words
        .iter()
        .filter(|&&w| w != UNKNOWN)
        .filter_map(|&id| model.lexicon_index(id))
        .map(|i| model.lexicon[i].0.clone())
        .collect();
    let state = model.concept_state();
    let mut rng = stream(seed, Channel::Evaluation, recognition.stream);
    let channel = WordChannel::for_query(&lm, &lattice);
    let position =
        recognize_place(&state, &used, &channel, &model.params, &mut rng).ok_or_else(|| {
            ExperimentError::Invalid("the model has no position distributions".into())
        })?;
    let nbest = list
        .iter()
        .take(nbest)
        .map(|d| {
            let words = d.words.iter();
            let words = words.map(|w| (ids_to_romaji(w), lm.known(w).is_some()));
            (words.collect(), d.log_score)
        })
        .collect();
    let posterior = concept_posterior(&state, &used, &channel, model.params.beta);
    let best = (0..posterior.len()).max_by(|&a, &b| posterior[a].total_cmp(&posterior[b]));
    let concept = best.map(|index| {
        let c = &model.concepts[index];
        let mut top: Vec<(u32, &str)> = c
            .words
            .iter()
            .map(|&(w, n)| (n, model.lexicon[w].0.as_str()))
            .collect();
        top.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(b.1)));
        ConceptAnswer {
            index,
            events: c.n,
            posterior: posterior[index].exp(),
            top_words: top
                .iter()
                .take(TOP_WORDS)
                .map(|&(n, w)| (w.to_string(), n))
                .collect(),
        }
    });
    Ok(Answer {
        heard,
        nbest,
        position,
        error_rate: query_error_rate(&lattice),
        unexplained: unexplained(&lm, &used, &channel),
        concept,
    })
}

/// The model file that `model` names: itself, or the `model.json` in it. A run
/// directory, which holds one per method, is refused with the methods it holds.
pub fn model_path(model: &Path) -> Result<PathBuf, ExperimentError> {
    if !model.is_dir() {
        return Ok(model.to_path_buf());
    }
    let path = model.join("model.json");
    if path.exists() {
        return Ok(path);
    }
    let entries = std::fs::read_dir(model).map_err(|e| crate::io::FileError::io(model, e))?;
    let mut methods: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("model.json").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    methods.sort();
    let Some(first) = methods.first() else {
        return Err(ExperimentError::Invalid(format!(
            "{}: no model.json here (`run` and `learn` write one per method)",
            model.display()
        )));
    };
    Err(ExperimentError::Invalid(format!(
        "{}: a run directory with one model per method ({}): name one, e.g. {}",
        model.display(),
        methods.join(", "),
        model.join(first).display()
    )))
}
