//! A language model as plain data, for files (`model.json`): every restaurant's seating,
//! the hyperparameters and the spellings, so that a model read back predicts exactly as
//! the learner's did. Reading checks each part ([`super::Npylm::restored`]) and names the field
//! of the first that no learner could have left.

use serde::{Deserialize, Serialize};

/// One restaurant: its context and, per dish (in dish order), its tables' sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedRestaurant {
    /// The context (oldest symbol first).
    pub context: Vec<u32>,
    /// `(dish, customers at each of its tables)`.
    pub dishes: Vec<(u32, Vec<u32>)>,
}

/// An HPYLM ([`super::Hpylm`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedHpylm {
    /// Order n (contexts of up to n − 1 symbols).
    pub order: usize,
    /// Discount `d_m` per depth.
    pub discount: Vec<f64>,
    /// Strength `θ_m` per depth.
    pub strength: Vec<f64>,
    /// Restaurants in context order.
    pub restaurants: Vec<SavedRestaurant>,
}

/// An NPYLM ([`super::Npylm`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedNpylm {
    /// Character symbols.
    pub chars: u32,
    /// Longest word, in characters.
    pub max_len: usize,
    /// Spelling of word id `i + 2`, for every id interned (ids 0 and 1 are the utterance
    /// start and end).
    pub spellings: Vec<Vec<u32>>,
    /// λ of the Poisson word lengths.
    pub lambda: f64,
    /// `P_char(k)`, `k = 0 ..= max_len`, as last computed.
    pub length_mass: Vec<f64>,
    /// Words drawn from the base, and their summed lengths minus one.
    pub base_draws: (u64, u64),
    /// Base draws added or removed since `length_mass` was computed.
    pub stale_draws: u64,
    /// The character model.
    pub char_model: SavedHpylm,
    /// The word model.
    pub word_model: SavedHpylm,
}

/// A part of a saved model that no learner could have left.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SavedModelError {
    /// The field, e.g. `word_model.restaurants[3].dishes[0]`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl SavedModelError {
    /// The error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error inside `outer` (`outer.field`).
    pub fn within(self, outer: &str) -> Self {
        Self {
            field: format!("{outer}.{}", self.field),
            message: self.message,
        }
    }
}
