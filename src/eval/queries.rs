//! The PRR broken down by test utterance: what a particle heard in each "{name} ni
//! iqte", which concept it took the words to name, where it answered and whether that
//! is right — so a user sees *why* a place was missed (a name the lexicon lacks, a
//! carrier heard as a concept's word, two places in one concept).

use super::place_recognition::answered_correctly;
use crate::concepts::{concept_posterior, recognize_words, ConceptState, WordChannel};
use crate::concepts::{ConceptParams, RECOGNITION_NBEST};
use crate::lexicon::{Npylm, Scales};
use crate::session::Session;
use crate::speech::ids_to_romaji;
use serde::{Deserialize, Serialize};

/// How many of a concept's words [`QueryAnswer::concept_words`] lists.
pub const CONCEPT_WORDS: usize = 3;

/// One test utterance and what the model made of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryAnswer {
    /// Id of the place meant.
    pub place: String,
    /// The name said.
    pub name: String,
    /// The words of the best recognition, in romaji.
    pub heard: Vec<String>,
    /// The concept the recognitions most probably name (`argmax_l P(C = l | S^(1:N), Θ)`),
    /// with that probability; `None` without concepts.
    pub concept: Option<(usize, f64)>,
    /// That concept's most frequent words with their counts.
    pub concept_words: Vec<(String, u32)>,
    /// The position answered.
    pub answer: Option<[f64; 2]>,
    /// Whether it lies in a rectangle of a place bearing the name (`None`: the query is
    /// not current at the step scored).
    pub correct: Option<bool>,
}

impl QueryAnswer {
    /// [`QueryAnswer::concept_words`] as text: `word count, word count, …`.
    pub fn concept_words_text(&self) -> String {
        let words: Vec<String> = self
            .concept_words
            .iter()
            .map(|(w, n)| format!("{w} {n}"))
            .collect();
        words.join(", ")
    }
}

/// Every test utterance of `session` as the particle with language model `model` and
/// concepts `state` answers it: `answers[q]` are its answers (from
/// [`super::place_recognition::answers`]), scored at step `step`.
pub fn explain_answers(
    session: &Session,
    model: &Npylm,
    state: &ConceptState,
    scales: Scales,
    params: &ConceptParams,
    answers: &[Option<[f64; 2]>],
    step: usize,
) -> Vec<QueryAnswer> {
    let spell = |id: u32| ids_to_romaji(model.spelling(id));
    session
        .queries
        .iter()
        .zip(&session.truth.queries)
        .zip(answers)
        .enumerate()
        .map(|(q, ((lattice, truth), answer))| {
            let hypotheses = recognize_words(model, lattice, scales, RECOGNITION_NBEST);
            let channel = WordChannel::for_query(model, lattice);
            let posterior = concept_posterior(state, &hypotheses, &channel, params.beta);
            let concept = posterior
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(l, ln_p)| (l, ln_p.exp()));
            let concept_words = concept
                .map(|(l, _)| {
                    let mut words: Vec<(u32, u32)> = state.concepts[l]
                        .words
                        .iter()
                        .map(|(&w, &n)| (w, n))
                        .collect();
                    words.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
                    let top = words.into_iter().take(CONCEPT_WORDS);
                    top.map(|(w, n)| (spell(w), n)).collect()
                })
                .unwrap_or_default();
            QueryAnswer {
                place: truth.place.clone(),
                name: truth.name.clone(),
                heard: hypotheses
                    .first()
                    .map(|h| h.spellings.iter().map(|s| ids_to_romaji(s)).collect())
                    .unwrap_or_default(),
                concept,
                concept_words,
                answer: *answer,
                correct: answered_correctly(session, step, q, answer),
            }
        })
        .collect()
}
