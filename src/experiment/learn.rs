//! One method learning one session, scored; and the `truth` row beside it.

use super::{ExperimentError, Observer};
use crate::engine::{learn_watched, EngineParams, Learned, Method, UpdateView};
use crate::eval::ceiling::truth_scorecard;
use crate::eval::learning::{score_learning, Scorecard, StepScores};
use crate::session::Session;

/// What one method learned from a session, with its scores.
#[derive(Debug, Clone)]
pub struct Scored {
    /// What was learned.
    pub learned: Learned,
    /// The scorecard.
    pub card: Scorecard,
    /// Per teaching step, the scores of the max-weight particle.
    pub steps: Vec<StepScores>,
}

/// Learns `session` with `method` (progress and every filter update shown to
/// `observer`) and scores it against the session's truth.
pub fn learn_and_score(
    session: &Session,
    method: Method,
    params: &EngineParams,
    observer: &dyn Observer,
) -> Result<Scored, ExperimentError> {
    let total = session.observations.len();
    let progress = |done: usize, _: usize| {
        observer.progress(method, done, total);
        std::ops::ControlFlow::Continue(())
    };
    let watch = |view: &UpdateView<'_>| observer.update(method, params, view);
    let learned = learn_watched(session, method, params, &progress, &watch)
        .map_err(|source| ExperimentError::Learn { method, source })?;
    observer.progress(method, total, total);
    Ok(score(session, learned, params))
}

/// What `learned` (from `session`, with `params`) scores against the session's truth.
pub fn score(session: &Session, learned: Learned, params: &EngineParams) -> Scored {
    let (card, steps) = score_learning(
        session,
        &learned,
        &params.concepts,
        params.lexicon.scales,
        params.seed,
    );
    Scored {
        learned,
        card,
        steps,
    }
}

/// The `truth` row: the model fitted to `session`'s ground truth, scored as the learners
/// are ([`truth_scorecard`]).
pub fn truth_card(session: &Session, params: &EngineParams) -> Result<Scorecard, ExperimentError> {
    truth_scorecard(
        session,
        &params.concepts,
        params.lexicon.scales,
        params.seed,
    )
    .map_err(ExperimentError::Truth)
}

/// Checks that every step of `snapshots` (to draw or to drive at) is a teaching step of
/// a session of `steps` teaching steps.
pub fn check_snapshots(steps: usize, snapshots: &[usize]) -> Result<(), ExperimentError> {
    match snapshots.iter().find(|&&s| s == 0 || s > steps) {
        Some(s) => Err(ExperimentError::Invalid(format!(
            "snapshots (--snapshots, --nav-steps): step {s} is outside the session's teaching steps 1..={steps}"
        ))),
        None => Ok(()),
    }
}
