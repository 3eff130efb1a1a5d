//! The `truth` row of a scorecard: the paper's model fitted to the ground truth, scored
//! through the same recognition and PRR rule as every learner. It shows what the model
//! itself can reach on a session — every method is read against it.
//!
//! Fitted: each event's concept C by its place's name and position distribution i by
//! its place (the truth labels of [`truth_labels`]); each utterance segmented into its
//! phrases, so each name is one word; the language model an NPYLM holding those
//! segmentations (hyperparameters resampled as the segmenter does after a step); Θ from
//! eqs. 18–23 on the true teaching positions with the events' image features.

use super::learning::{concept_scores, mean_par_heard, truth_labels, Scorecard};
use super::naming::naming_accuracy;
use super::place_recognition::{answers, recognition_rates};
use super::queries::explain_answers;
use super::segmentation::word_scores;
use super::shared_concepts::places_sharing_a_concept;
use crate::concepts::{ConceptParams, ConceptState, Event, Image};
use crate::engine::Method;
use crate::lexicon::{add_utterance, Npylm, OnlineOptions, Scales};
use crate::rng::{stream, Channel};
use crate::session::Session;
use crate::speech::{ids_to_romaji, parse_romaji, syllable_ids, SyllableError};
use std::time::Instant;

/// Hyperparameter resamplings of the fitted language model.
const RESAMPLINGS: usize = 10;

/// The `truth` scorecard of `session` ([`Method::Truth`]): its test utterances answered
/// with candidates drawn from `seed`'s first evaluation stream, as a learner's
/// max-weight particle's are. Fails only if a phrase word is not in the syllabary.
pub fn truth_scorecard(
    session: &Session,
    params: &ConceptParams,
    scales: Scales,
    seed: u64,
) -> Result<Scorecard, SyllableError> {
    let started = Instant::now();
    let (tc, ti) = truth_labels(session);
    let TruthModel {
        model,
        state,
        phrases,
    } = truth_model(session, seed)?;
    let mut rng = stream(seed, Channel::Evaluation, 0);
    let answered = answers(session, &model, &state, scales, params, &mut rng);
    let last_step = session.meta.steps;
    let rates = recognition_rates(session, last_step, &answered);
    let labels = state.assignments.clone();
    let names = state.names(&|w| ids_to_romaji(model.spelling(w)));
    let scores = concept_scores(&labels, &tc, &ti);
    let prr = rates.current.unwrap_or(0.0);
    Ok(Scorecard {
        navigation: None,
        drives: Vec::new(),
        navigation_at: Vec::new(),
        method: Method::Truth,
        best: scores,
        mean: scores,
        prr,
        prr_retired: rates.retired,
        recovery: Vec::new(),
        prr_mean: prr,
        naming: naming_accuracy(&session.truth.events, &tc, &names),
        shared_concepts: places_sharing_a_concept(&session.truth.events, &labels),
        queries: explain_answers(
            session, &model, &state, scales, params, &answered, last_step,
        ),
        words: word_scores(phrases.len(), &phrases, &session.truth.utterances, &|w| {
            model.id(w).is_some()
        }),
        par_recognized: None,
        par_heard: mean_par_heard(session),
        ate: 0.0,
        resamplings: 0,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The paper's model fitted to a session's ground truth.
#[derive(Debug, Clone)]
pub struct TruthModel {
    /// The language model of the phrase segmentations.
    pub model: Npylm,
    /// The concepts: every event under its true labels, with its phrase words, its true
    /// position and its image features.
    pub state: ConceptState,
    /// Each utterance's phrase words (spellings).
    pub phrases: Vec<Vec<Vec<u32>>>,
}

/// The model fitted to `session`'s ground truth (its language model's hyperparameters
/// resampled from `seed`'s evaluation streams).
pub fn truth_model(session: &Session, seed: u64) -> Result<TruthModel, SyllableError> {
    let (tc, ti) = truth_labels(session);
    let phrases: Vec<Vec<Vec<u32>>> = session
        .truth
        .utterances
        .iter()
        .map(|u| {
            u.spoken
                .phrase_words
                .iter()
                .map(|w| parse_romaji(w).map(|s| syllable_ids(&s)))
                .collect()
        })
        .collect::<Result<_, _>>()?;
    let (model, ids) = language_model(&phrases, seed);
    let mut state = ConceptState::default();
    let events = session.truth.events.iter().zip(session.teachings());
    for (t, (e, teaching)) in events.enumerate() {
        let image: Image = teaching.image.as_slice().into();
        let event = Event {
            position: [e.pose.x, e.pose.y],
            words: &ids[t],
            image: &image,
        };
        state.record_at(&event, tc[t], ti[t], None);
    }
    Ok(TruthModel {
        model,
        state,
        phrases,
    })
}

/// An NPYLM holding the segmentations `phrases` (spellings), its hyperparameters
/// resampled [`RESAMPLINGS`] times from `seed`'s evaluation streams; with the word ids
/// of each utterance.
fn language_model(phrases: &[Vec<Vec<u32>>], seed: u64) -> (Npylm, Vec<Vec<u32>>) {
    let options = OnlineOptions::syllables();
    let longest = phrases.iter().flatten().map(Vec::len).max().unwrap_or(0);
    let mut model = Npylm::new(
        options.chars,
        options.max_len.max(longest),
        options.char_order,
    );
    let mut rng = stream(seed, Channel::Evaluation, u64::MAX);
    let mut all = Vec::with_capacity(phrases.len());
    for words in phrases {
        let ids: Vec<u32> = words.iter().map(|w| model.intern(w)).collect();
        add_utterance(&mut model, &ids, &mut rng);
        all.push(ids);
    }
    for _ in 0..RESAMPLINGS {
        model.resample_hyperparameters(&mut rng);
    }
    (model, all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_language_model_knows_exactly_the_phrase_words() {
        let phrases = vec![vec![vec![1, 2], vec![3]], vec![vec![3], vec![1, 2, 4]]];
        let (model, ids) = language_model(&phrases, 1);
        assert_eq!(ids[0][1], ids[1][0], "one word, one id");
        let mut known: Vec<Vec<u32>> = model
            .known_words()
            .map(|(id, _)| model.spelling(id).to_vec())
            .collect();
        known.sort();
        assert_eq!(known, [vec![1, 2], vec![1, 2, 4], vec![3]]);
    }
}
