//! One particle's learner state beside its SLAM state: its word segmenter (its language
//! model LM) and its spatial concepts.

use super::method::Features;
use crate::concepts::{
    locate, ConceptParams, ConceptState, Event, Image, StepWeights, StudentTError,
};
use crate::lexicon::{OnlineSegmenter, Scales};
use crate::rng::{stream, Channel};
use crate::speech::{ids_to_romaji, Lattice};
use rand::rngs::ChaCha8Rng;
use std::sync::Arc;

/// What a particle's learner is taught at one event.
#[derive(Debug, Clone)]
pub struct Teaching<'a> {
    /// The particle's position at the event.
    pub position: [f64; 2],
    /// The utterance (its lattice, or its 1-best path without the LM update).
    pub utterance: Arc<Lattice>,
    /// The image-feature histogram (empty for methods without images).
    pub image: &'a Image,
    /// The words of every utterance so far, when all particles share one segmentation
    /// ([`super::EngineParams::lexicon_chains`]): the particle adopts it. `None`: the
    /// particle's own segmenter observes `utterance`.
    pub shared: Option<&'a OnlineSegmenter>,
}

/// The random streams of one particle at one teaching step.
#[derive(Debug)]
pub struct StepStreams {
    /// For word segmentation.
    pub lexicon: ChaCha8Rng,
    /// For the concept draw.
    pub concepts: ChaCha8Rng,
}

impl StepStreams {
    /// The streams of particle slot `particle` of `particles` at teaching step `step`.
    pub fn new(seed: u64, step: usize, particles: usize, particle: usize) -> Self {
        let index = (step * particles + particle) as u64;
        Self {
            lexicon: stream(seed, Channel::Lexicon, index),
            concepts: stream(seed, Channel::Concepts, index),
        }
    }
}

/// A particle's learner.
#[derive(Debug, Clone)]
pub struct Learner {
    /// Word segmentation and the language model.
    pub segmenter: OnlineSegmenter,
    /// Spatial concepts.
    pub concepts: ConceptState,
    /// The teaching positions on this particle's path, by step.
    pub positions: Vec<[f64; 2]>,
}

impl Learner {
    /// A learner that has heard nothing.
    pub fn new(segmenter: OnlineSegmenter) -> Self {
        Self {
            segmenter,
            concepts: ConceptState::default(),
            positions: Vec::new(),
        }
    }

    /// Algorithm 1, lines 17–21 for this particle at a teaching event: word
    /// segmentation of the utterance (`lexicon_rng`), then `(i_t, C_t)` drawn from eq. 24
    /// (`concept_rng`) after the weight factors ω_f, ω_s of eq. 12 are computed from
    /// the concepts before it; returns those factors. With `features.rejuvenation`,
    /// the `(i_τ, C_τ)` of the last `rejuvenation_lag` events are first drawn again
    /// (one Gibbs step each), so the factors are those of the rejuvenated state; with
    /// `params.memory`, concepts count the words and images of their latest events
    /// only.
    pub fn teach(
        &mut self,
        teaching: Teaching<'_>,
        features: Features,
        params: &ConceptParams,
        rejuvenation_lag: usize,
        streams: &mut StepStreams,
    ) -> Result<StepWeights, StudentTError> {
        let Teaching {
            position,
            utterance,
            image,
            shared,
        } = teaching;
        // The utterances whose words may have changed: counts follow S_{1:t}.
        let revised = match shared {
            // The most probable chain may be another one than at the step before.
            Some(segmenter) => {
                self.segmenter = segmenter.clone();
                0
            }
            // Only the window's (older utterances are frozen, so this is O(LAG)).
            None => {
                self.segmenter.observe(utterance, &mut streams.lexicon);
                self.segmenter.window_start()
            }
        };
        let words = self.segmenter.segmentations();
        let t = words.len() - 1;
        for (u, ws) in words.iter().enumerate().take(t).skip(revised) {
            self.concepts.revise_words(u, ws, params.memory);
        }
        let vocabulary = self.segmenter.model().known_words().count();
        if features.rejuvenation {
            for u in t.saturating_sub(rejuvenation_lag)..t {
                self.concepts
                    .resample_event(u, vocabulary, params, &mut streams.concepts)?;
            }
        }
        let event = Event {
            position,
            words: &words[t],
            image,
        };
        let (_, weights) =
            self.concepts
                .observe(&event, vocabulary, params, &mut streams.concepts)?;
        self.positions.push(position);
        Ok(weights)
    }

    /// Moves the teaching positions to `moved` (one per step so far), as the SLAM path
    /// was corrected at a loop's closure: the concepts' position distributions follow.
    pub fn move_positions(&mut self, moved: &[[f64; 2]]) {
        self.positions = moved.to_vec();
        self.concepts.move_positions(moved);
    }

    /// The positions this learner names for the test utterances `queries` (see
    /// [`crate::concepts::locate`]), candidates drawn from the stream of step `step`.
    pub fn answer(
        &self,
        queries: &[Lattice],
        scales: Scales,
        params: &ConceptParams,
        seed: u64,
        step: usize,
    ) -> Vec<Option<[f64; 2]>> {
        let mut rng = stream(seed, Channel::Answers, step as u64);
        let model = self.segmenter.model();
        queries
            .iter()
            .map(|q| locate(model, &self.concepts, q, scales, params, &mut rng))
            .collect()
    }

    /// Per concept, its name in romaji: its most informative word
    /// ([`ConceptState::names`]); `None` for a concept without words.
    pub fn concept_names(&self) -> Vec<Option<String>> {
        let model = self.segmenter.model();
        self.concepts.names(&|w| ids_to_romaji(model.spelling(w)))
    }

    /// The log factor this learner multiplies into its particle's weight.
    pub fn log_factor(weights: &StepWeights, features: Features) -> f64 {
        if !features.concept_weights {
            return 0.0;
        }
        weights.words + if features.images { weights.image } else { 0.0 }
    }
}
