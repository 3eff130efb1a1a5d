//! Scoring any learner: the labels it gave a session's teaching events (concept C_t and
//! position distribution i_t, optionally the words it segmented and a name per concept)
//! and, optionally, the position it answered for each test utterance, scored against
//! the ground truth with the built-in learners' metrics.
//!
//! The file (`labels.json`; `run` and `learn` write one per method, its max-weight
//! particle's):
//!
//! ```json
//! {
//!   "format_version": 1,
//!   "events": [
//!     {"concept": 0, "position": 0, "words": ["koko", "wa", "kyuukeijo", "desu"]},
//!     {"concept": 1, "position": 1}
//!   ],
//!   "names": ["kyuukeijo", null],
//!   "answers": [[3.1, 4.2], null]
//! }
//! ```
//!
//! `events` in teaching order, one per event of the session; `words` (romaji syllables)
//! for every event or none; `names[l]` the name of concept `l` (`null`: none), or no
//! `names`; `answers` in the order of `truth/queries.jsonl` (`null`: no answer), or no
//! `answers`.

use super::learning::{concept_scores, mean_par_heard, truth_labels, ConceptScores};
use super::naming::naming_accuracy;
use super::place_recognition::recognition_rates;
use super::segmentation::{word_scores, WordScores};
use super::shared_concepts::places_sharing_a_concept;
use crate::io::{read_text, FileError};
use crate::session::Session;
use crate::speech::{parse_romaji, syllable_ids};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::Path;

/// The version of the labels file this crate reads and writes.
pub const LABELS_FORMAT_VERSION: u32 = 1;

/// A learner's labels of one session ([module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelsFile {
    /// [`LABELS_FORMAT_VERSION`].
    pub format_version: u32,
    /// Per teaching event, in order.
    pub events: Vec<EventLabel>,
    /// Per concept id, its name (romaji), if the learner names its concepts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub names: Vec<Option<String>>,
    /// Per test utterance, the position answered, if the learner answers them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub answers: Option<Vec<Option<[f64; 2]>>>,
}

/// What a learner made of one teaching event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventLabel {
    /// Its concept C_t.
    pub concept: usize,
    /// Its position distribution i_t.
    pub position: usize,
    /// The words its utterance was segmented into (romaji), if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub words: Option<Vec<String>>,
}

/// A labels file that cannot be scored.
#[derive(Debug, thiserror::Error)]
pub enum LabelsError {
    /// Reading or parsing failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// A field is wrong for the file's session.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The field, e.g. `events[3].words[1]`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// The scores of a labels file: those of the built-in learners' scorecard that labels
/// determine (no particle means, path or timing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelScores {
    /// NMI, ARI and EAR of the labels.
    pub best: ConceptScores,
    /// PRR of the answers (`None`: no answers).
    pub prr: Option<f64>,
    /// Of the answers to names no longer borne, the fraction still at the old place.
    pub prr_retired: Option<f64>,
    /// Naming accuracy of the names (`None`: no names, or no concept of two events).
    pub naming: Option<f64>,
    /// Places with different names whose events fall mostly in one concept.
    pub shared_concepts: Vec<[String; 2]>,
    /// Segmentation scores of the words (`None`: no words).
    pub words: Option<WordScores>,
    /// Mean PAR of every teaching utterance's acoustic 1-best path (the session's).
    pub par_heard: f64,
}

/// The scores as `eval labels` prints them: the clustering scores, PRR, PRRr and NAM
/// (`-` where the file gives nothing to score), the words' scores, the shared concepts.
impl std::fmt::Display for LabelScores {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let optional = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
        write!(
            f,
            "{} PRR {} PRRr {} NAM {}",
            self.best,
            optional(self.prr),
            optional(self.prr_retired),
            optional(self.naming)
        )?;
        if let Some(w) = &self.words {
            write!(
                f,
                "\nwords {}/{} (phrase segmentation), token F {:.3}, names found {}/{}",
                w.words, w.phrase_words, w.token.f, w.names_found, w.names_taught
            )?;
        }
        for [p, q] in &self.shared_concepts {
            write!(f, "\n{p} and {q} share a concept")?;
        }
        Ok(())
    }
}

/// Reads the labels file `path` and checks it against `session`.
pub fn read_labels(path: &Path, session: &Session) -> Result<LabelsFile, LabelsError> {
    parse_labels(path, &read_text(path)?, session)
}

/// Parses `text` (the labels file `path`, which errors name) and checks it against
/// `session`.
pub fn parse_labels(path: &Path, text: &str, session: &Session) -> Result<LabelsFile, LabelsError> {
    let labels: LabelsFile = serde_json::from_str(text)
        .map_err(|e| FileError::parse(path, e.line(), "labels", e.to_string()))?;
    let invalid = |field: String, message: String| LabelsError::Invalid {
        path: path.display().to_string(),
        field,
        message,
    };
    if labels.format_version != LABELS_FORMAT_VERSION {
        let found = labels.format_version;
        let message = format!("{found}; this spcoslam reads {LABELS_FORMAT_VERSION}");
        return Err(invalid("format_version".into(), message));
    }
    let events = session.truth.events.len();
    if labels.events.len() != events {
        let message = format!(
            "{} labels for the session's {events} teaching events",
            labels.events.len()
        );
        return Err(invalid("events".into(), message));
    }
    let worded = labels.events.iter().filter(|e| e.words.is_some()).count();
    if worded != 0 && worded != events {
        let first = labels
            .events
            .iter()
            .position(|e| e.words.is_none())
            .unwrap_or(0);
        let message = "missing: give words for every event or for none".to_string();
        return Err(invalid(format!("events[{first}].words"), message));
    }
    let named = labels.names.len();
    for (k, e) in labels.events.iter().enumerate() {
        if named > 0 && e.concept >= named {
            let message = format!("concept {} has no entry in `names` ({named})", e.concept);
            return Err(invalid(format!("events[{k}].concept"), message));
        }
        for (j, w) in e.words.iter().flatten().enumerate() {
            if let Err(error) = parse_romaji(w) {
                return Err(invalid(
                    format!("events[{k}].words[{j}]"),
                    error.to_string(),
                ));
            }
        }
    }
    if let Some(answers) = &labels.answers {
        let queries = session.truth.queries.len();
        if answers.len() != queries {
            let message = format!(
                "{} answers for the session's {queries} test utterances",
                answers.len()
            );
            return Err(invalid("answers".into(), message));
        }
        let finite = |a: &[f64; 2]| a.iter().all(|v| v.is_finite());
        if let Some(q) = answers
            .iter()
            .position(|a| a.as_ref().is_some_and(|a| !finite(a)))
        {
            return Err(invalid(
                format!("answers[{q}]"),
                "not a finite position".into(),
            ));
        }
    }
    Ok(labels)
}

/// Scores `labels` (checked by [`read_labels`]) against `session`'s truth.
pub fn score_labels(session: &Session, labels: &LabelsFile) -> LabelScores {
    let (tc, ti) = truth_labels(session);
    let assigned: Vec<(usize, usize)> = labels
        .events
        .iter()
        .map(|e| (e.concept, e.position))
        .collect();
    let rates = labels
        .answers
        .as_ref()
        .map(|a| recognition_rates(session, session.meta.steps, a));
    let concepts: Vec<usize> = assigned.iter().map(|z| z.0).collect();
    let events = &session.truth.events;
    let naming = (!labels.names.is_empty())
        .then(|| naming_accuracy(events, &concepts, &labels.names))
        .flatten();
    LabelScores {
        best: concept_scores(&assigned, &tc, &ti),
        prr: rates.as_ref().map(|r| r.current.unwrap_or(0.0)),
        prr_retired: rates.and_then(|r| r.retired),
        naming,
        shared_concepts: places_sharing_a_concept(events, &assigned),
        words: segmented(labels).map(|predicted| {
            let types: BTreeSet<&[u32]> = predicted.iter().flatten().map(Vec::as_slice).collect();
            let truths = &session.truth.utterances;
            word_scores(predicted.len(), &predicted, truths, &|w| types.contains(w))
        }),
        par_heard: mean_par_heard(session),
    }
}

/// The words of every event as syllable ids, if the labels give words.
fn segmented(labels: &LabelsFile) -> Option<Vec<Vec<Vec<u32>>>> {
    labels
        .events
        .iter()
        .map(|e| {
            let words = e.words.as_ref()?;
            // Checked by `read_labels`: every word parses.
            let ids = words.iter().filter_map(|w| parse_romaji(w).ok());
            Some(ids.map(|s| syllable_ids(&s)).collect())
        })
        .collect()
}
