//! Text corpora for segmentation: one utterance per line, words separated by spaces; the
//! spaces are the truth and are removed before segmenting.

use crate::io::FileError;
use std::collections::HashMap;
use std::path::Path;

/// A corpus with its characters as ids and its true segmentations.
#[derive(Debug, Clone)]
pub struct Corpus {
    /// Characters, by id.
    pub alphabet: Vec<char>,
    /// Each utterance's characters (ids), spaces removed.
    pub utterances: Vec<Vec<u32>>,
    /// Each utterance's true word lengths.
    pub truth: Vec<Vec<usize>>,
    /// 1-based line numbers of lines skipped as empty.
    pub skipped: Vec<usize>,
}

impl Corpus {
    /// Parses the text of a corpus.
    pub fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        let mut ids: HashMap<char, u32> = HashMap::new();
        let mut alphabet = Vec::new();
        let mut utterances = Vec::new();
        let mut truth = Vec::new();
        let mut skipped = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let words: Vec<&str> = line.split_whitespace().collect();
            if words.is_empty() {
                skipped.push(k + 1);
                continue;
            }
            let mut chars = Vec::new();
            for w in &words {
                for c in w.chars() {
                    let next = alphabet.len() as u32;
                    let id = *ids.entry(c).or_insert_with(|| {
                        alphabet.push(c);
                        next
                    });
                    chars.push(id);
                }
            }
            truth.push(words.iter().map(|w| w.chars().count()).collect());
            utterances.push(chars);
        }
        if utterances.is_empty() {
            return Err(FileError::parse(
                path,
                1,
                "utterances",
                "the corpus has no non-empty line",
            ));
        }
        Ok(Self {
            alphabet,
            utterances,
            truth,
            skipped,
        })
    }

    /// Reads a corpus file.
    pub fn read(path: &Path) -> Result<Self, FileError> {
        Self::parse(path, &crate::io::read_text(path)?)
    }
}
