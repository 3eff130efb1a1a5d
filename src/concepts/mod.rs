//! Spatial concepts (SpCoSLAM §III): the CRP prior of concept and position indices, the
//! word and image-feature multinomials, and Gaussian position distributions with a
//! Normal-inverse-Wishart prior. The joint sampling of eq. 24 and the engine follow.

pub mod crp;
pub mod multinomial;
pub mod niw;
pub mod student_t;

pub use crp::{ln_prior, Choice, ConceptCounts};
pub use niw::{NiwPosterior, NiwPrior, PositionStats};
pub use student_t::{StudentT2, StudentTError};
