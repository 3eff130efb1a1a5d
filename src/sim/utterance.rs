//! What is said about a place, and what the robot hears: each utterance from its own
//! speech stream, teaching ones by step, test ones by place and name.

use super::scenario::Scenario;
use super::SimError;
use crate::rng::{stream, Channel};
use crate::session::UtteranceTruth;
use crate::speech::{hear, parse_romaji, Lattice, Phrase, TEST_PHRASE};
use rand::RngExt;

/// Stream index of the first test utterance; teaching steps use indices below it.
const QUERY_STREAM_BASE: u64 = 1 << 32;

/// When something is said about a place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occasion {
    /// At this teaching step (1-based): a carrier phrase from the scenario's set.
    Teaching(usize),
    /// A test utterance "{name} ni iqte"; the number tells a place's test utterances
    /// (one per name it bore) apart, each with its own stream.
    Test(u64),
}

/// What is said about place `place` with its name at `step`, and what is heard.
pub fn utterance(
    scenario: &Scenario,
    place: usize,
    step: usize,
    occasion: Occasion,
) -> Result<(Lattice, UtteranceTruth), SimError> {
    let places = scenario.world.places.len() as u64;
    let index = match occasion {
        Occasion::Teaching(step) => step as u64,
        Occasion::Test(query) => QUERY_STREAM_BASE + place as u64 + query * places,
    };
    let mut rng = stream(scenario.seed, Channel::Speech, index);
    let (phrase, teaching) = match occasion {
        Occasion::Teaching(step) => (
            scenario.phrases[rng.random_range(0..scenario.phrases.len())].clone(),
            Some(step),
        ),
        Occasion::Test(_) => (Phrase::parse(TEST_PHRASE)?, None),
    };
    let name = scenario.name_at(place, step);
    let syllables =
        parse_romaji(name).map_err(|e| SimError::Config(scenario.error("world", e.to_string())))?;
    let spoken = phrase.say(&syllables);
    let lattice = hear(&spoken.syllables, &scenario.speech.channel, &mut rng)?;
    let truth = UtteranceTruth {
        step: teaching,
        place: scenario.world.places[place].id.clone(),
        name: name.to_string(),
        phrase: phrase.template.clone(),
        held: None,
        spoken,
    };
    Ok((lattice, truth))
}
