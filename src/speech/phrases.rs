//! Carrier phrases: what the person says at a teaching event, with the place's name in
//! it, written with morpheme boundaries (`koko|wa|{name}|desu`), and the ground truth of
//! one utterance.

use super::syllabary::{parse_romaji, to_romaji, SyllableError};
use super::Syllable;
use serde::{Deserialize, Serialize};

/// The placeholder for the place's name in a phrase template.
pub const NAME: &str = "{name}";

/// The built-in phrase set (the first four are the paper's Table III).
pub const DEFAULT_PHRASES: [&str; 12] = [
    "kono|basho|no|namae|wa|{name}",
    "{name}|ni|ki|mashi|ta",
    "koko|wa|{name}|desu",
    "{name}|wa|kochira|desu",
    "koko|ga|{name}|da|yo",
    "{name}|ni|tsu|ki|mashi|ta",
    "{name}|desu",
    "kochira|ga|{name}|desu",
    "koko|wa|{name}|to|i|i|masu",
    "mi|te|koko|ga|{name}|desu",
    "{name}|ni|i|ma|su",
    "koko|ga|{name}|de|su|yo",
];

/// The template of the place-recognition test utterance, "go to {name}".
pub const TEST_PHRASE: &str = "{name}|ni|iq|te";

/// One part of a phrase.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    /// A morpheme of the carrier phrase.
    Morpheme(Vec<Syllable>),
    /// The place's name.
    Name,
}

/// A parsed phrase template.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Phrase {
    /// The template as written.
    pub template: String,
    /// Its parts in order.
    pub parts: Vec<Part>,
}

/// A template that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PhraseError {
    /// The template lacks `{name}` or has it twice.
    #[error("`{0}` must contain `{{name}}` exactly once")]
    Name(String),
    /// A morpheme is empty or not syllables.
    #[error("morpheme {index} of `{template}`: {error}")]
    Morpheme {
        /// The template.
        template: String,
        /// 1-based morpheme index.
        index: usize,
        /// What is wrong.
        error: SyllableError,
    },
}

impl Phrase {
    /// Parses `a|b|{name}|c`.
    pub fn parse(template: &str) -> Result<Self, PhraseError> {
        let mut parts = Vec::new();
        for (i, m) in template.split('|').enumerate() {
            if m == NAME {
                parts.push(Part::Name);
                continue;
            }
            let syllables = parse_romaji(m).map_err(|error| PhraseError::Morpheme {
                template: template.to_string(),
                index: i + 1,
                error,
            })?;
            if syllables.is_empty() {
                return Err(PhraseError::Morpheme {
                    template: template.to_string(),
                    index: i + 1,
                    error: SyllableError {
                        text: m.into(),
                        rest: String::new(),
                        position: 1,
                    },
                });
            }
            parts.push(Part::Morpheme(syllables));
        }
        if parts.iter().filter(|p| **p == Part::Name).count() != 1 {
            return Err(PhraseError::Name(template.to_string()));
        }
        Ok(Self {
            template: template.to_string(),
            parts,
        })
    }

    /// The truth of this phrase said with `name`.
    pub fn say(&self, name: &[Syllable]) -> Spoken {
        let mut syllables = Vec::new();
        let mut morphemes = Vec::new();
        let mut name_span = [0, 0];
        for part in &self.parts {
            match part {
                Part::Morpheme(m) => {
                    syllables.extend_from_slice(m);
                    morphemes.push(to_romaji(m));
                }
                Part::Name => {
                    name_span = [syllables.len(), syllables.len() + name.len()];
                    syllables.extend_from_slice(name);
                    morphemes.push(to_romaji(name));
                }
            }
        }
        let [a, b] = name_span;
        let phrase_words: Vec<String> = [&syllables[..a], &syllables[a..b], &syllables[b..]]
            .iter()
            .filter(|s| !s.is_empty())
            .map(|s| to_romaji(s))
            .collect();
        Spoken {
            syllables,
            morphemes,
            phrase_words,
            name_span,
        }
    }
}

/// The truth of one utterance.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Spoken {
    /// The true syllables (romaji in files).
    #[serde(with = "romaji_string")]
    pub syllables: Vec<Syllable>,
    /// Morpheme segmentation (romaji words).
    pub morphemes: Vec<String>,
    /// Phrase segmentation: the name as one word, the rest before and after it as one
    /// word each (the paper's "Phrase" row).
    pub phrase_words: Vec<String>,
    /// Syllable indices `[start, end)` of the name.
    pub name_span: [usize; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_phrases_parse_and_place_the_name() {
        let name = parse_romaji("kyuukeijo").unwrap();
        for t in DEFAULT_PHRASES.iter().chain([&TEST_PHRASE]) {
            let p = Phrase::parse(t).unwrap();
            let s = p.say(&name);
            assert_eq!(&s.syllables[s.name_span[0]..s.name_span[1]], &name[..]);
            assert_eq!(s.morphemes.concat(), to_romaji(&s.syllables));
            assert_eq!(s.phrase_words.concat(), to_romaji(&s.syllables));
            assert!(s.phrase_words.contains(&"kyuukeijo".to_string()));
        }
        let s = Phrase::parse("koko|wa|{name}|desu").unwrap().say(&name);
        assert_eq!(s.phrase_words, ["kokowa", "kyuukeijo", "desu"]);
        assert_eq!(s.morphemes, ["koko", "wa", "kyuukeijo", "desu"]);
    }

    #[test]
    fn bad_templates_are_explained() {
        let e = Phrase::parse("koko|wx|{name}").unwrap_err().to_string();
        assert!(e.contains("morpheme 2") && e.contains("`wx`"), "{e}");
        assert!(matches!(
            Phrase::parse("koko|desu"),
            Err(PhraseError::Name(_))
        ));
        assert!(matches!(
            Phrase::parse("{name}|{name}"),
            Err(PhraseError::Name(_))
        ));
    }
}

/// Serde of a syllable sequence as one romaji string (unambiguous, see `parse_romaji`).
mod romaji_string {
    use super::{parse_romaji, to_romaji, Syllable};
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &[Syllable], ser: S) -> Result<S::Ok, S::Error> {
        ser.serialize_str(&to_romaji(s))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<Vec<Syllable>, D::Error> {
        let text = String::deserialize(de)?;
        parse_romaji(&text).map_err(serde::de::Error::custom)
    }
}
