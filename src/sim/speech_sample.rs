//! Sample utterances of a scenario's speech channel, as said and as heard
//! (`spcoslam speech sample`).

use super::{utterance, Occasion, Scenario, SimError};
use crate::speech::{edit_distance, to_romaji};
use serde::Serialize;
use std::fmt;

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

/// Sample utterances of a channel, and the syllable error rate it was set to.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeechSamples {
    /// The utterances.
    pub samples: Vec<SpeechSample>,
    /// The channel's configured syllable error rate.
    pub configured_error_rate: f64,
}

impl SpeechSamples {
    /// Errors per syllable said, over every sample, of the counts `errors` gives.
    fn rate(&self, errors: fn(&SpeechSample) -> usize) -> f64 {
        let syllables: usize = self.samples.iter().map(|s| s.syllables).sum();
        self.samples.iter().map(errors).sum::<usize>() as f64 / syllables.max(1) as f64
    }
}

/// Each sample as said and as heard with its error rates, then the rates over them all.
impl fmt::Display for SpeechSamples {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.samples.iter().enumerate() {
            let per_syllable = |n: usize| n as f64 / s.syllables as f64;
            writeln!(f, "{:>4}  {:<14} said  {}", i + 1, s.place, s.said)?;
            writeln!(
                f,
                "      {:<14} heard {}   (SER {:.2}, oracle {:.2}, {} arcs)",
                "",
                s.heard,
                per_syllable(s.errors),
                per_syllable(s.oracle_errors),
                s.arcs
            )?;
        }
        write!(
            f,
            "{} utterances, {} syllables: 1-best SER {:.3} (configured {:.3}), lattice oracle error rate {:.3}",
            self.samples.len(),
            self.samples.iter().map(|s| s.syllables).sum::<usize>(),
            self.rate(|s| s.errors),
            self.configured_error_rate,
            self.rate(|s| s.oracle_errors)
        )
    }
}

/// `count` teaching utterances of `scenario`, about its places in turn, utterance i at
/// step i + 1 (the names of the last step after it).
pub fn speech_samples(scenario: &Scenario, count: usize) -> Result<SpeechSamples, SimError> {
    let places = scenario.world.places.len();
    let samples = (0..count)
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
        .collect::<Result<_, SimError>>()?;
    Ok(SpeechSamples {
        samples,
        configured_error_rate: scenario.speech.channel.error_rate,
    })
}
