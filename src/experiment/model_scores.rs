//! `eval model`: a saved model (`model.json`) scored on the session it was learned from.

use super::ExperimentError;
use crate::eval::learning::{score_labels, ConceptScores};
use crate::eval::place_recognition::{answers, recognition_rates};
use crate::eval::queries::{explain_answers, QueryAnswer};
use crate::report::{missed_query, ModelFile};
use crate::rng::{stream, Channel};
use crate::session::Session;
use std::path::Path;

/// The scores of a saved model.
#[derive(Debug, Clone)]
pub struct ModelScores {
    /// NMI, ARI, EAR of its assignments.
    pub concepts: ConceptScores,
    /// Its PRR at the last step.
    pub prr: f64,
    /// Every test utterance, as heard and answered.
    pub queries: Vec<QueryAnswer>,
}

/// The scores as `eval model` prints them: the clustering scores and PRR, then each
/// test utterance missed.
impl std::fmt::Display for ModelScores {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} PRR {:.2}", self.concepts, self.prr)?;
        for q in self.queries.iter().filter(|q| q.correct == Some(false)) {
            write!(f, "\nmissed {}", missed_query(q))?;
        }
        Ok(())
    }
}

/// Scores `model` (read from `path`, which errors name) on `session`: its assignments
/// against the true labels, and its answers to the test utterances, recognized with its
/// language model and settings as the scorecard's were ([`ModelFile::recognition_or`]),
/// the candidates drawn from `seed`'s evaluation stream if given. A model of spcoslam's
/// scores the scorecard's PRR and answers exactly.
pub fn score_model(
    session: &Session,
    model: &ModelFile,
    path: &Path,
    seed: Option<u64>,
) -> Result<ModelScores, ExperimentError> {
    let events = session.truth.events.len();
    if model.assignments.len() != events {
        return Err(ExperimentError::Invalid(format!(
            "{}: {} teaching events, but the session has {events}: not learned from this session",
            path.display(),
            model.assignments.len(),
        )));
    }
    let concepts = score_labels(session, &model.assignments);
    let lm = model
        .language_model()
        .map_err(|e| ExperimentError::Invalid(format!("{}: {e}", path.display())))?;
    let state = model.concept_state();
    let mut recognition = model.recognition_or(session.meta.seed);
    if let Some(seed) = seed {
        recognition.seed = seed;
    }
    let mut rng = stream(recognition.seed, Channel::Evaluation, recognition.stream);
    let scales = recognition.scales();
    let answered = answers(session, &lm, &state, scales, &model.params, &mut rng);
    let steps = session.meta.steps;
    let prr = recognition_rates(session, steps, &answered)
        .current
        .unwrap_or(0.0);
    let queries = explain_answers(
        session,
        &lm,
        &state,
        scales,
        &model.params,
        &answered,
        steps,
    );
    Ok(ModelScores {
        concepts,
        prr,
        queries,
    })
}
