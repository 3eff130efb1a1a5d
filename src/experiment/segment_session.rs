//! `segment --session`: one online segmentation of a session's teaching lattices (the
//! most probable of independent chains at each step), scored per step against the truth
//! (the paper's Fig. 7 and Table IV, plus token F, name discovery and PAR).

use super::{ExperimentError, Observer};
use crate::eval::segmentation::{phoneme_accuracy, word_scores, WordScores};
use crate::lexicon::{best_lattice, Chains, OnlineOptions, OnlineSegmenter};
use crate::session::Session;
use crate::speech::{ids_to_romaji, syllable_ids, Lattice};
use std::sync::Arc;
use std::time::Instant;

/// How a session is segmented.
#[derive(Debug, Clone, Copy)]
pub struct SegmentSessionParams {
    /// Each chain's settings.
    pub options: OnlineOptions,
    /// Chains, of which the most probable is reported at each step.
    pub chains: usize,
    /// Seed of the chains.
    pub seed: u64,
    /// Segment only each lattice's acoustic 1-best path (no LM update).
    pub no_lm_update: bool,
}

impl SegmentSessionParams {
    /// Checks the segmenter's options and the chain count, naming the one refused.
    pub fn validate(&self) -> Result<(), crate::config::ParamError> {
        self.options.validate()?;
        let check = crate::config::ParamCheck("segment");
        check.at_least_one("chains", self.chains, "must be at least 1")
    }
}

/// One step's scores.
#[derive(Debug, Clone)]
pub struct SegmentRow {
    /// Word scores of every utterance so far.
    pub scores: WordScores,
    /// PAR of this step's 1-best path.
    pub par_heard: f64,
    /// PAR of this step's utterance recognized with LM_{t−1}.
    pub par_recognized: f64,
    /// The chain reported (the most probable) and its log joint.
    pub chain: usize,
    /// Its log joint.
    pub log_joint: f64,
    /// Wall time of the step (s).
    pub seconds: f64,
}

/// A session segmented: per step its row, and the chains at the end.
pub struct SegmentedSession {
    /// Per teaching step.
    pub rows: Vec<SegmentRow>,
    /// The chains.
    pub chains: Chains,
    /// The chain reported at the last step.
    pub best: usize,
}

impl SegmentedSession {
    /// The segmenter reported at the last step.
    pub fn segmenter(&self) -> &OnlineSegmenter {
        &self.chains.chains()[self.best]
    }

    /// What `segment --session` prints: the last step's scores, the means over the steps,
    /// the longest words found, and the last `show` utterances of `session` as said and
    /// as segmented.
    pub fn summary(&self, session: &Session, show: usize) -> String {
        let rows = &self.rows;
        let Some(last_row) = rows.last() else {
            return "no teaching steps".into();
        };
        let last = &last_row.scores;
        let n = rows.len() as f64;
        let mean = |f: fn(&SegmentRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
        let seconds: f64 = rows.iter().map(|r| r.seconds).sum();
        let mut text = format!(
            "step {}: {} words (phrase segmentation {}, morphemes {}: {:+.0}% of phrase), token F {:.3}, names {}/{}, name PAR {:.3}\n",
            last.step,
            last.words,
            last.phrase_words,
            last.morphemes,
            100.0 * (last.words as f64 / last.phrase_words as f64 - 1.0),
            last.token.f,
            last.names_found,
            last.names_taught,
            last.name_par
        );
        text += &format!(
            "chain {} of {} (log joint {:.1}); mean PAR over steps: 1-best {:.3}, recognized with LM_(t-1) {:.3}; {} steps in {seconds:.2} s ({:.1} ms per step)\n",
            last_row.chain + 1,
            self.chains.chains().len(),
            last_row.log_joint,
            mean(|r| r.par_heard),
            mean(|r| r.par_recognized),
            rows.len(),
            1e3 * seconds / n
        );
        let segmenter = self.segmenter();
        let mut longest: Vec<String> = segmenter
            .model()
            .known_words()
            .map(|(_, w)| ids_to_romaji(w))
            .collect();
        longest.sort_by_key(|w| std::cmp::Reverse(w.len()));
        longest.truncate(15);
        text += &format!(
            "longest discovered words: {}\nlast utterances (truth → words):",
            longest.join(" ")
        );
        let truths = &session.truth.utterances;
        for (t, truth) in truths
            .iter()
            .enumerate()
            .skip(truths.len().saturating_sub(show))
        {
            let words: Vec<String> = segmenter
                .words(t)
                .iter()
                .map(|w| ids_to_romaji(w))
                .collect();
            let said = truth.spoken.phrase_words.join("|");
            text += &format!("\n  {:>3} {said} → {}", t + 1, words.join("|"));
        }
        text
    }
}

/// Segments `session`'s teaching lattices online; each step's row is shown to
/// `observer` as a table line (the header first).
pub fn segment_session(
    session: &Session,
    params: &SegmentSessionParams,
    observer: &dyn Observer,
) -> Result<SegmentedSession, ExperimentError> {
    params.validate()?;
    let teachings: Vec<_> = session.teachings().collect();
    let truths = &session.truth.utterances;
    if teachings.is_empty() {
        return Err(ExperimentError::Invalid(
            "the session has no teaching events".into(),
        ));
    }
    if truths.len() != teachings.len() {
        return Err(ExperimentError::Invalid(format!(
            "{} teaching lattices but {} utterance truths",
            teachings.len(),
            truths.len()
        )));
    }
    let mut chains = Chains::new(params.options, params.chains, params.seed);
    // The chain whose model is LM_{t−1}: the most probable after the step before.
    let mut best = 0;
    let mut rows = Vec::with_capacity(teachings.len());
    observer.note(&table_line(&COLUMNS.map(String::from)));
    for (t, teaching) in teachings.iter().enumerate() {
        let started = Instant::now();
        let truth = syllable_ids(&truths[t].spoken.syllables);
        let heard = teaching.lattice.best_path();
        let lm = chains.chains()[best].model();
        let recognized = best_lattice(lm, &teaching.lattice, params.options.scales)
            .words
            .concat();
        let input = if params.no_lm_update {
            Lattice::from_sequence(&heard).map_err(|e| {
                ExperimentError::Invalid(format!("step {}: an empty lattice: {e}", t + 1))
            })?
        } else {
            teaching.lattice.clone()
        };
        chains.observe(Arc::new(input));
        let (chain, log_joint) = chains.best();
        best = chain;
        let segmenter = &chains.chains()[best];
        let predicted: Vec<Vec<Vec<u32>>> = (0..=t).map(|u| segmenter.words(u)).collect();
        let model = segmenter.model();
        let scores = word_scores(t + 1, &predicted, truths, &|w| model.known(w).is_some());
        let row = SegmentRow {
            par_heard: phoneme_accuracy(&syllable_ids(&heard), &truth),
            par_recognized: phoneme_accuracy(&recognized, &truth),
            chain,
            log_joint,
            seconds: started.elapsed().as_secs_f64(),
            scores,
        };
        observer.note(&table_line(&row.cells(3)));
        rows.push(row);
    }
    Ok(SegmentedSession { rows, chains, best })
}

/// Column names of the per-step table and CSV.
const COLUMNS: [&str; 15] = [
    "step",
    "words",
    "morphemes",
    "phrase_words",
    "token_precision",
    "token_recall",
    "token_f",
    "names_found",
    "names_taught",
    "name_par",
    "par_heard",
    "par_recognized",
    "chain",
    "log_joint",
    "seconds",
];

impl SegmentRow {
    /// The row's values, reals with `digits` decimals, in [`COLUMNS`] order.
    fn cells(&self, digits: usize) -> [String; 15] {
        let s = &self.scores;
        let real = |x: f64| format!("{x:.digits$}");
        [
            s.step.to_string(),
            s.words.to_string(),
            s.morphemes.to_string(),
            s.phrase_words.to_string(),
            real(s.token.precision),
            real(s.token.recall),
            real(s.token.f),
            s.names_found.to_string(),
            s.names_taught.to_string(),
            real(s.name_par),
            real(self.par_heard),
            real(self.par_recognized),
            (self.chain + 1).to_string(),
            format!("{:.1}", self.log_joint),
            real(self.seconds),
        ]
    }
}

/// Cells right-aligned in columns as wide as their names (shortened to 8).
fn table_line(cells: &[String; 15]) -> String {
    cells
        .iter()
        .zip(COLUMNS)
        .map(|(c, name)| format!("{c:>w$}", w = name.len().min(8)))
        .map(|c| c.chars().take(8).collect::<String>())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The per-step table as CSV.
pub fn segment_csv(rows: &[SegmentRow]) -> String {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.cells(6).join(","));
        out.push('\n');
    }
    out
}
