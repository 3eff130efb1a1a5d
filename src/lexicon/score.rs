//! Segmentation scores (Goldwater, Griffiths & Johnson 2009): token, boundary and
//! lexicon precision, recall and F. A predicted word is correct iff both its edges are
//! true boundaries (utterance edges count) and no true boundary falls inside; boundary
//! scores use utterance-internal boundaries only; lexicon scores compare word types.

use serde::Serialize;
use std::collections::HashSet;

/// Precision, recall and F.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Prf {
    /// Precision.
    pub precision: f64,
    /// Recall.
    pub recall: f64,
    /// F1.
    pub f: f64,
}

impl Prf {
    /// From counts of correct, predicted and true items (0 where a count is 0).
    pub fn new(correct: usize, predicted: usize, truth: usize) -> Self {
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let (p, r) = (ratio(correct, predicted), ratio(correct, truth));
        Self {
            precision: p,
            recall: r,
            f: if p + r > 0.0 {
                2.0 * p * r / (p + r)
            } else {
                0.0
            },
        }
    }
}

/// The three scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentationScores {
    /// Word tokens.
    pub token: Prf,
    /// Utterance-internal boundaries.
    pub boundary: Prf,
    /// Word types.
    pub lexicon: Prf,
}

/// Scores predicted against true segmentations: per utterance, its symbols and the
/// word lengths of each segmentation.
///
/// ```
/// use spcoslam::lexicon::score::score;
/// let utterance: Vec<char> = "adog".chars().collect();
/// let s = score(&[(utterance, vec![1, 3], vec![1, 3])]);
/// assert_eq!(s.token.f, 1.0);
/// ```
pub fn score<T: Eq + std::hash::Hash + Clone>(
    utterances: &[(Vec<T>, Vec<usize>, Vec<usize>)],
) -> SegmentationScores {
    let (mut tok_c, mut tok_p, mut tok_t) = (0, 0, 0);
    let (mut b_c, mut b_p, mut b_t) = (0, 0, 0);
    let mut lex_p: HashSet<Vec<T>> = HashSet::new();
    let mut lex_t: HashSet<Vec<T>> = HashSet::new();
    for (symbols, predicted, truth) in utterances {
        let spans = |lengths: &[usize]| {
            let mut s = 0;
            lengths
                .iter()
                .map(|&k| {
                    s += k;
                    (s - k, s)
                })
                .collect::<Vec<_>>()
        };
        let (ps, ts) = (spans(predicted), spans(truth));
        let true_words: HashSet<(usize, usize)> = ts.iter().copied().collect();
        tok_c += ps.iter().filter(|w| true_words.contains(w)).count();
        tok_p += ps.len();
        tok_t += ts.len();
        let inner = |spans: &[(usize, usize)]| {
            spans
                .iter()
                .map(|w| w.1)
                .filter(|&e| e < symbols.len())
                .collect::<HashSet<_>>()
        };
        let (pb, tb) = (inner(&ps), inner(&ts));
        b_c += pb.intersection(&tb).count();
        b_p += pb.len();
        b_t += tb.len();
        lex_p.extend(ps.iter().map(|&(a, b)| symbols[a..b].to_vec()));
        lex_t.extend(ts.iter().map(|&(a, b)| symbols[a..b].to_vec()));
    }
    SegmentationScores {
        token: Prf::new(tok_c, tok_p, tok_t),
        boundary: Prf::new(b_c, b_p, b_t),
        lexicon: Prf::new(lex_p.intersection(&lex_t).count(), lex_p.len(), lex_t.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_cases() {
        // "the dog" "a dog": truth [3,3], [1,3].
        let u = vec![
            ("thedog".chars().collect::<Vec<_>>(), vec![6], vec![3, 3]),
            ("adog".chars().collect::<Vec<_>>(), vec![1, 3], vec![1, 3]),
        ];
        let s = score(&u);
        // Predicted words: thedog (wrong), a, dog (right): P 2/3, R 2/4.
        assert!((s.token.precision - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.token.recall - 0.5).abs() < 1e-12);
        // Internal boundaries: predicted {1 in "adog"}, true {3 in thedog, 1 in adog}.
        assert!((s.boundary.precision - 1.0).abs() < 1e-12);
        assert!((s.boundary.recall - 0.5).abs() < 1e-12);
        // Types: predicted {thedog, a, dog}, true {the, dog, a}: 2 shared.
        assert!((s.lexicon.precision - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.lexicon.recall - 2.0 / 3.0).abs() < 1e-12);
    }
}
