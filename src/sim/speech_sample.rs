//! Sample utterances of a scenario's speech channel, as said and as heard
//! (`spcoslam speech sample`).

use super::{utterance, Occasion, Scenario, SimError};
use crate::speech::{edit_distance, to_romaji};
use serde::Serialize;

/// Alternatives listed per sample.
const N_BEST: usize = 3;

/// One utterance as said and as heard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeechSample {
    /// The place talked about.
    pub place: String,
    /// Its name.
    pub name: String,
    /// The phrase as said, morphemes `|`-separated.
    pub said: String,
    /// The lattice's best path.
    pub heard: String,
    /// The lattice's best paths with their probabilities.
    pub n_best: Vec<(String, f64)>,
    /// Syllables said.
    pub syllables: usize,
    /// Syllable edit distance of the best path from what was said.
    pub errors: usize,
    /// The smallest edit distance of any path of the lattice.
    pub oracle_errors: usize,
    /// Arcs of the lattice.
    pub arcs: usize,
}

/// `count` teaching utterances of `scenario`, about its places in turn, utterance i at
/// step i + 1 (the names of the last step after it).
pub fn speech_samples(scenario: &Scenario, count: usize) -> Result<Vec<SpeechSample>, SimError> {
    let places = scenario.world.places.len();
    (0..count)
        .map(|i| {
            let step = i + 1;
            let occasion = Occasion::Teaching(step);
            let (lattice, truth) =
                utterance(scenario, i % places, step.min(scenario.steps), occasion)?;
            let heard = lattice.best_path();
            let n_best = lattice.n_best(N_BEST).into_iter();
            Ok(SpeechSample {
                place: truth.place,
                name: truth.name,
                said: truth.spoken.morphemes.join("|"),
                heard: to_romaji(&heard),
                n_best: n_best.map(|(s, p)| (to_romaji(&s), p)).collect(),
                syllables: truth.spoken.syllables.len(),
                errors: edit_distance(&heard, &truth.spoken.syllables),
                oracle_errors: lattice.oracle_distance(&truth.spoken.syllables),
                arcs: lattice.arcs().len(),
            })
        })
        .collect()
}
