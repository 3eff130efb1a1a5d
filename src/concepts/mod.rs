//! Spatial concepts (SpCoSLAM §III): the CRP prior of concept and position indices, the
//! word and image-feature multinomials, and Gaussian position distributions with a
//! Normal-inverse-Wishart prior; one particle's concept state with the joint sampling of
//! `(i_t, C_t)` (eq. 24) and the weight factors ω_f, ω_s (eq. 12).

pub mod crp;
pub mod multinomial;
pub mod niw;
pub mod params;
pub mod recognize;
pub mod state;
pub mod student_t;
pub mod unexplained;

pub use crp::{ln_prior, Choice, ConceptCounts};
pub use niw::{NiwPosterior, NiwPrior, PositionStats};
pub use recognize::{
    concept_posterior, hypotheses, locate, query_error_rate, recognize_place, recognize_words,
    Hypothesis, WordChannel, CANDIDATES_PER_POSITION, RECOGNITION_NBEST,
};
pub use state::{ln_words, Concept, ConceptParams, ConceptState, Event, Image, StepWeights};
pub use student_t::{StudentT2, StudentTError};
pub use unexplained::unexplained;
