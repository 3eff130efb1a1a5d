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

    /// The utterances segmented into words of `lengths` (per utterance), one utterance
    /// per line, words separated by spaces: the corpus's own format.
    pub fn segmented_text(&self, lengths: &[Vec<usize>]) -> String {
        let mut text = String::new();
        for (chars, l) in self.utterances.iter().zip(lengths) {
            let mut start = 0;
            let words: Vec<String> = l
                .iter()
                .map(|&k| {
                    let word = &chars[start..start + k];
                    start += k;
                    word.iter().map(|&c| self.alphabet[c as usize]).collect()
                })
                .collect();
            text.push_str(&words.join(" "));
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::Corpus;
    use std::path::Path;

    #[test]
    fn the_true_lengths_write_the_corpus_back_as_it_was_spaced() {
        let text = "ju st\n\n  a  test here\nx\n";
        let corpus = Corpus::parse(Path::new("c.txt"), text).unwrap();
        assert_eq!(
            corpus.segmented_text(&corpus.truth),
            "ju st\na test here\nx\n"
        );
        let joined: Vec<Vec<usize>> = corpus.utterances.iter().map(|u| vec![u.len()]).collect();
        assert_eq!(corpus.segmented_text(&joined), "just\natesthere\nx\n");
    }
}
