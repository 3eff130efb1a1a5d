//! `eval model`: a saved model (`model.json`) scored on the session it was learned from.

use super::ExperimentError;
use crate::eval::learning::{score_labels, ConceptScores};
use crate::eval::place_recognition::{answers, recognition_rates};
use crate::eval::queries::{explain_answers, QueryAnswer};
use crate::lexicon::Scales;
use crate::report::ModelFile;
use crate::rng::{stream, Channel};
use crate::session::Session;
use std::path::Path;

/// The scores of a saved model.
#[derive(Debug, Clone)]
pub struct ModelScores {
    /// NMI, ARI, EAR of its assignments.
    pub concepts: ConceptScores,
    /// Its PRR at the last step, recognizing with the unigram language model saved
    /// with it.
    pub prr: f64,
    /// Every test utterance, as heard and answered.
    pub queries: Vec<QueryAnswer>,
}

/// Scores `model` (read from `path`, which errors name) on `session`: its assignments
/// against the true labels, and its answers to the test utterances, the candidates drawn
/// from `seed`'s evaluation stream as the scorecard's are. The saved language model is
/// the lexicon's unigram counts (`model.json` does not hold the full model), so PRR can
/// differ from the scorecard's, which recognizes with the particle's whole model.
pub fn score_model(
    session: &Session,
    model: &ModelFile,
    path: &Path,
    seed: u64,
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
    let lm = model.language_model();
    let state = model.concept_state();
    let mut rng = stream(seed, Channel::Evaluation, 0);
    let scales = Scales::default();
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
