//! The learners compared on one session (the paper's Table II, plus two ablations).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A learning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Method {
    /// (A) SpCoSLAM: concept weights ω_f·ω_s in the filter, the language model updated
    /// and used to recognise each lattice, image features; each utterance segmented
    /// once for all particles by a shared search over chains of the segmenter
    /// ([`super::EngineParams::lexicon_chains`]), whose most probable segmentation every
    /// particle adopts.
    A,
    /// (A) as the paper's Algorithm 1 writes it: every particle segments each lattice
    /// with its own segmenter under its own language model.
    APaper,
    /// (B) Online SpCoA with RBPF: ω_s in the filter, no LM update, no images.
    B,
    /// (C) Online SpCoA: concepts per particle, weights from SLAM alone, no LM update,
    /// no images.
    C,
    /// (D) Batch SpCoA: Gibbs sampling (weak limit, L = K = 100) on the final best
    /// trajectory, words segmented from the acoustic 1-best strings.
    D,
    /// (A) without image features.
    ANoImages,
    /// (A) without the LM update.
    ANoLmUpdate,
    /// (A+) for worlds that change: (A) with fixed-lag rejuvenation of the last LAG
    /// events' `(i, C)` and forgetting (each concept's words and image features count
    /// only its latest events).
    APlus,
    /// Not a learner: the ceiling row, the paper's model fitted to the ground truth
    /// ([`crate::eval::ceiling`]). Not in [`Method::ALL`] and not accepted by
    /// [`super::learn`].
    Truth,
}

/// What distinguishes the online methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Features {
    /// Image features enter the concepts (and ω_f the weights).
    pub images: bool,
    /// The learned language model recognises each lattice (otherwise only the lattice's
    /// acoustic 1-best string is segmented).
    pub lm_update: bool,
    /// The concept factors ω_s (and ω_f, with images) multiply the particle weights.
    pub concept_weights: bool,
    /// One shared search segments each utterance for all particles (otherwise each
    /// particle's own segmenter does).
    pub shared_lexicon: bool,
    /// The `(i, C)` of the last events are drawn again at every step.
    pub rejuvenation: bool,
    /// Concepts forget the words and images of all but their latest events.
    pub forgetting: bool,
}

impl Method {
    /// Every method, in scorecard order.
    pub const ALL: [Method; 8] = [
        Method::A,
        Method::APaper,
        Method::B,
        Method::C,
        Method::D,
        Method::ANoImages,
        Method::ANoLmUpdate,
        Method::APlus,
    ];

    /// The method's name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::A => "A",
            Method::APaper => "A-paper",
            Method::B => "B",
            Method::C => "C",
            Method::D => "D",
            Method::ANoImages => "A-no-images",
            Method::ANoLmUpdate => "A-no-lm-update",
            Method::APlus => "A+",
            Method::Truth => "truth",
        }
    }

    /// Whether the method records each teaching step as it learns (not the batch (D),
    /// nor the truth).
    pub fn online(self) -> bool {
        !matches!(self, Method::D | Method::Truth)
    }

    /// What the method uses.
    pub fn features(self) -> Features {
        let (images, lm_update, concept_weights) = match self {
            Method::A | Method::APaper | Method::APlus => (true, true, true),
            Method::B => (false, false, true),
            Method::C => (false, false, false),
            Method::D | Method::Truth => (true, false, false),
            Method::ANoImages => (false, true, true),
            Method::ANoLmUpdate => (true, false, true),
        };
        let changes = self == Method::APlus;
        Features {
            images,
            lm_update,
            concept_weights,
            // Only (A) and its variants with the LM update share one segmentation.
            shared_lexicon: lm_update && self != Method::APaper,
            rejuvenation: changes,
            forgetting: changes,
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown method name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown method `{0}`; valid: {valid}", valid = Method::ALL.map(Method::name).join(", "))]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_valid_ones() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!("a".parse::<Method>().unwrap(), Method::A);
        // The shared search is (A)'s and its variants' with the LM update; A-paper and
        // the methods that segment 1-best strings keep a segmenter per particle.
        let shared: Vec<&str> = Method::ALL
            .into_iter()
            .filter(|m| m.features().shared_lexicon)
            .map(Method::name)
            .collect();
        assert_eq!(shared, ["A", "A-no-images", "A+"]);
        let e = "E".parse::<Method>().unwrap_err().to_string();
        assert!(
            e.contains("`E`") && e.contains("A, A-paper, B, C, D, A-no-images"),
            "{e}"
        );
    }
}
