//! Lexical acquisition: unsupervised word segmentation with the nested Pitman-Yor
//! language model (a hierarchical Pitman-Yor word model over a character model), by
//! blocked Gibbs sampling with exact forward filtering and backward sampling.

pub mod chains;
pub mod corpus;
pub mod decode;
pub mod edit_channel;
pub mod hpylm;
pub mod npylm;
pub mod online;
pub mod restaurant;
pub mod saved;
pub mod score;
pub mod segment;
pub mod spans;
pub mod text;

pub use chains::{Chains, SEARCH_CHAINS};
pub use decode::{best_lattice, nbest_lattice, sample_lattice, Decoded};
pub use edit_channel::EditChannel;
pub use hpylm::Hpylm;
pub use npylm::{Npylm, BOS, EOS, EOS_BASE, UNKNOWN};
pub use online::{OnlineOptions, OnlineSegmenter};
pub use restaurant::Restaurant;
pub use saved::{SavedHpylm, SavedModelError, SavedNpylm, SavedRestaurant};
pub use segment::{
    add_utterance, add_utterance_scored, remove_utterance, sample_segmentation, words,
};
pub use spans::{Scales, Semiring};
pub use text::{
    log_joint, segment_chain, segment_text, ChainResult, SegmentOptions, SweepReport,
    TextSegmentation,
};
