//! The learners compared on one session (the paper's Table II, plus two ablations).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A learning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Method {
    /// (A) SpCoSLAM: concept weights ω_f·ω_s in the filter, the language model updated
    /// and used to recognise each lattice, image features.
    A,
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
    /// The `(i, C)` of the last events are drawn again at every step.
    pub rejuvenation: bool,
    /// Concepts forget the words and images of all but their latest events.
    pub forgetting: bool,
}

impl Method {
    /// Every method, in scorecard order.
    pub const ALL: [Method; 7] = [
        Method::A,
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
            Method::B => "B",
            Method::C => "C",
            Method::D => "D",
            Method::ANoImages => "A-no-images",
            Method::ANoLmUpdate => "A-no-lm-update",
            Method::APlus => "A+",
        }
    }

    /// What the method uses.
    pub fn features(self) -> Features {
        let (images, lm_update, concept_weights) = match self {
            Method::A | Method::APlus => (true, true, true),
            Method::B => (false, false, true),
            Method::C => (false, false, false),
            Method::D => (true, false, false),
            Method::ANoImages => (false, true, true),
            Method::ANoLmUpdate => (true, false, true),
        };
        let changes = self == Method::APlus;
        Features {
            images,
            lm_update,
            concept_weights,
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
        let e = "E".parse::<Method>().unwrap_err().to_string();
        assert!(
            e.contains("`E`") && e.contains("A, B, C, D, A-no-images"),
            "{e}"
        );
    }
}
