//! The camera, as image-feature histograms.

use crate::config::{ConfigError, SourceFile};
use serde::{Deserialize, Serialize};

/// Image-feature histograms (bag-of-features counts, like a Places205 CNN's classes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionConfig {
    /// Feature dimensions.
    pub dimensions: usize,
    /// Counts per image (the multinomial's number of trials).
    pub counts: u32,
    /// Per-dimension concentration of the symmetric Dirichlet that draws each scene
    /// category's prototype (small: peaked, distinct prototypes).
    pub prototype_concentration: f64,
    /// Total concentration of the Dirichlet around the prototype that draws each view
    /// (large: views close to their prototype).
    pub view_concentration: f64,
}

impl Default for VisionConfig {
    fn default() -> Self {
        Self {
            dimensions: 205,
            counts: 100,
            prototype_concentration: 0.2,
            view_concentration: 50.0,
        }
    }
}

impl VisionConfig {
    /// Fails, naming the field and its value in `src`, unless every field is usable.
    pub fn validate(&self, src: &SourceFile) -> Result<(), ConfigError> {
        let why =
            "a CNN's classes number hundreds to thousands; the concepts' cost grows with them";
        src.check_count("vision.dimensions", self.dimensions, (1, 100_000), why)?;
        let counts = usize::try_from(self.counts).unwrap_or(usize::MAX);
        let why = "draws per image; each is sampled";
        src.check_count("vision.counts", counts, (1, 1_000_000), why)?;
        let why = "a Dirichlet concentration";
        for (field, value) in [
            (
                "vision.prototype_concentration",
                self.prototype_concentration,
            ),
            ("vision.view_concentration", self.view_concentration),
        ] {
            src.check_within(field, value, (0.0, 1e6), true, why)?;
        }
        Ok(())
    }
}
