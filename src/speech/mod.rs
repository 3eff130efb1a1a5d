//! The speech channel: the Japanese syllabary, carrier phrases with place names,
//! a noisy acoustic channel producing syllable lattices, and lattice I/O.
//!
//! The learner never hears words, only [`Lattice`]s; the truth of each utterance
//! ([`Spoken`]) goes to the ground truth.

pub mod builder;
pub mod channel;
pub mod config;
pub mod edit;
pub mod fst;
pub mod lattice;
pub mod phonetics;
pub mod phrases;
pub mod recognizer_fst;
pub mod syllabary;

pub use builder::LatticeBuilder;
pub use channel::{confuse, hear, ChannelConfig};
pub use config::SpeechConfig;
pub use edit::edit_distance;
pub use fst::{parse_fst_text, parse_fst_weighted, read_fst, to_fst_text, Script, Weights};
pub use lattice::{Arc, Lattice, LatticeError, MAX_UTTERANCE_SYLLABLES};
pub use phonetics::{distance, is_fragile};
pub use phrases::{Part, Phrase, PhraseError, Spoken, DEFAULT_PHRASES, NAME, TEST_PHRASE};
pub use recognizer_fst::{parse_lattice, read_lattice, Encoding, LatticeFormat};
pub use syllabary::{
    ids_to_romaji, parse_kana, parse_romaji, parse_syllables, syllable_ids, to_kana, to_romaji,
    Syllable, SyllableError, COUNT, TABLE,
};
