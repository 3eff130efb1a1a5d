//! Word segmentation of heard speech against the truth of what was said.
//!
//! The heard syllables differ from the true ones, so a predicted word is placed on the
//! true syllables through a minimum-edit alignment: each heard position maps to the
//! stretch of true positions it aligns to (more than one where true syllables were
//! deleted), and a predicted boundary counts as a true boundary if one lies in its
//! stretch. A word is then correct iff both its edges are true boundaries and no true
//! boundary falls strictly inside it (Goldwater et al. 2009). With no recognition error
//! this is exactly the text metric.

use crate::lexicon::score::Prf;
use crate::speech::syllable_ids;

/// For each heard position `0..=heard.len()`, the `[first, last]` true positions a
/// minimum-edit alignment of `heard` to `truth` passes through with it.
pub fn align_positions<T: PartialEq>(heard: &[T], truth: &[T]) -> Vec<(usize, usize)> {
    let (n, m) = (heard.len(), truth.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let sub = d[i - 1][j - 1] + usize::from(heard[i - 1] != truth[j - 1]);
            d[i][j] = sub.min(d[i - 1][j] + 1).min(d[i][j - 1] + 1);
        }
    }
    // Trace back from (n, m), preferring diagonal moves.
    let mut range = vec![(usize::MAX, 0usize); n + 1];
    let (mut i, mut j) = (n, m);
    loop {
        let r = &mut range[i];
        r.0 = r.0.min(j);
        r.1 = r.1.max(j);
        if i == 0 && j == 0 {
            break;
        }
        if i > 0 && j > 0 && d[i][j] == d[i - 1][j - 1] + usize::from(heard[i - 1] != truth[j - 1])
        {
            i -= 1;
            j -= 1;
        } else if i > 0 && d[i][j] == d[i - 1][j] + 1 {
            i -= 1;
        } else {
            j -= 1;
        }
    }
    range
}

/// Token counts `(correct, predicted, true)` of one utterance: the predicted words (as
/// heard) against the true syllables split into words of `truth_lengths`.
pub fn token_counts<T: PartialEq>(
    predicted: &[Vec<T>],
    truth: &[T],
    truth_lengths: &[usize],
) -> (usize, usize, usize) {
    let heard: Vec<&T> = predicted.iter().flatten().collect();
    let truth_refs: Vec<&T> = truth.iter().collect();
    let range = align_positions(&heard, &truth_refs);
    let mut boundaries = vec![false; truth.len() + 1];
    let mut at = 0;
    boundaries[0] = true;
    for &k in truth_lengths {
        at += k;
        boundaries[at.min(truth.len())] = true;
    }
    let boundary_in = |(a, b): (usize, usize)| (a..=b).find(|&j| boundaries[j]);
    let mut correct = 0;
    let mut start = 0;
    for w in predicted {
        let end = start + w.len();
        if let (Some(s), Some(e)) = (boundary_in(range[start]), boundary_in(range[end])) {
            if s < e && !boundaries[s + 1..e].iter().any(|&b| b) {
                correct += 1;
            }
        }
        start = end;
    }
    (correct, predicted.len(), truth_lengths.len())
}

/// One utterance to score: predicted words (as heard), true symbols, true word lengths.
pub type ScoredUtterance<T> = (Vec<Vec<T>>, Vec<T>, Vec<usize>);

/// Token precision, recall and F over utterances.
pub fn token_scores<T: PartialEq>(utterances: &[ScoredUtterance<T>]) -> Prf {
    let (mut c, mut p, mut t) = (0, 0, 0);
    for (predicted, truth, lengths) in utterances {
        let (a, b, d) = token_counts(predicted, truth, lengths);
        c += a;
        p += b;
        t += d;
    }
    Prf::new(c, p, t)
}

/// Syllable accuracy `PAR = 1 − edit distance / reference length` (may be negative when
/// there are many insertions, as an accuracy is).
pub fn phoneme_accuracy<T: PartialEq>(recognized: &[T], truth: &[T]) -> f64 {
    if truth.is_empty() {
        return if recognized.is_empty() { 1.0 } else { 0.0 };
    }
    1.0 - crate::speech::edit_distance(recognized, truth) as f64 / truth.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::score::score;

    fn words(s: &str) -> Vec<Vec<char>> {
        s.split('|').map(|w| w.chars().collect()).collect()
    }

    #[test]
    fn without_errors_it_is_the_text_metric() {
        let truth: Vec<char> = "kokowakyuukeijodesu".chars().collect();
        let true_lengths = vec![6, 9, 4];
        for predicted in [
            "kokowa|kyuukeijo|desu",
            "koko|wa|kyuukeijo|desu",
            "kokowakyuu|keijodesu",
            "k|okowakyuukeijodes|u",
        ] {
            let p = words(predicted);
            let lengths: Vec<usize> = p.iter().map(|w| w.len()).collect();
            let text = score(&[(truth.clone(), lengths, true_lengths.clone())]).token;
            let ours = token_scores(&[(p, truth.clone(), true_lengths.clone())]);
            assert_eq!(ours, text, "{predicted}");
        }
    }

    #[test]
    fn errors_inside_a_word_keep_it_correct_and_deletions_at_a_boundary_are_forgiven() {
        let truth: Vec<char> = "abcdef".chars().collect();
        // Substitution inside the first word, deletion of the second word's first symbol.
        let (c, p, t) = token_counts(&words("axc|ef"), &truth, &[3, 3]);
        assert_eq!((c, p, t), (2, 2, 2));
        // An inserted symbol at the boundary, counted with the first word.
        let (c, _, _) = token_counts(&words("abcz|def"), &truth, &[3, 3]);
        assert_eq!(c, 2);
        // A boundary inside a true word is wrong both sides.
        let (c, _, _) = token_counts(&words("ab|cdef"), &truth, &[3, 3]);
        assert_eq!(c, 0);
    }

    #[test]
    fn phoneme_accuracy_is_one_minus_the_error_rate() {
        let t: Vec<char> = "kyuukeijo".chars().collect();
        assert_eq!(phoneme_accuracy(&t, &t), 1.0);
        let r: Vec<char> = "kyukeijo".chars().collect();
        assert!((phoneme_accuracy(&r, &t) - (1.0 - 1.0 / 9.0)).abs() < 1e-12);
    }
}

/// The predicted word overlapping the true span `[a, b)` the most (through the
/// alignment), if any overlaps it.
pub fn word_over<'w, T: PartialEq>(
    predicted: &'w [Vec<T>],
    truth: &[T],
    (a, b): (usize, usize),
) -> Option<&'w [T]> {
    let heard: Vec<&T> = predicted.iter().flatten().collect();
    let truth_refs: Vec<&T> = truth.iter().collect();
    let range = align_positions(&heard, &truth_refs);
    let mut best: Option<(usize, &[T])> = None;
    let mut start = 0;
    for w in predicted {
        let end = start + w.len();
        let (s, e) = (range[start].0, range[end].1);
        let overlap = e.min(b).saturating_sub(s.max(a));
        if overlap > 0 && best.is_none_or(|(o, _)| overlap > o) {
            best = Some((overlap, w));
        }
        start = end;
    }
    best.map(|(_, w)| w)
}

/// How a session's utterances are segmented at one teaching step.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WordScores {
    /// Teaching step (1-based): utterances `1..=step` are scored.
    pub step: usize,
    /// Words in the predicted segmentations.
    pub words: usize,
    /// Words in the morpheme segmentations of the truth.
    pub morphemes: usize,
    /// Words in the phrase segmentations of the truth (name, and the rest before and
    /// after it as one word each).
    pub phrase_words: usize,
    /// Token scores against the phrase segmentation.
    pub token: Prf,
    /// Distinct names taught so far that are a discovered word type.
    pub names_found: usize,
    /// Distinct names taught so far.
    pub names_taught: usize,
    /// Mean PAR of the word over each utterance's name against the name.
    pub name_par: f64,
}

/// Scores the predicted words of utterances `1..=step` (`predicted[t]`, symbols as
/// syllable indices) against their truth; `is_word` tells whether a spelling is a
/// discovered word type.
pub fn word_scores(
    step: usize,
    predicted: &[Vec<Vec<u32>>],
    truths: &[crate::session::UtteranceTruth],
    is_word: &dyn Fn(&[u32]) -> bool,
) -> WordScores {
    let mut scored = Vec::new();
    let (mut morphemes, mut phrase_words) = (0, 0);
    let mut names: Vec<&str> = Vec::new();
    let mut found: Vec<&str> = Vec::new();
    let mut name_par = 0.0;
    for (words, truth) in predicted.iter().zip(truths).take(step) {
        let spoken = &truth.spoken;
        let syllables = syllable_ids(&spoken.syllables);
        let [a, b] = spoken.name_span;
        let lengths: Vec<usize> = [a, b - a, syllables.len() - b]
            .into_iter()
            .filter(|&k| k > 0)
            .collect();
        morphemes += spoken.morphemes.len();
        phrase_words += lengths.len();
        let name = &syllables[a..b];
        if !names.contains(&truth.name.as_str()) {
            names.push(&truth.name);
        }
        if is_word(name) && !found.contains(&truth.name.as_str()) {
            found.push(&truth.name);
        }
        name_par += word_over(words, &syllables, (a, b)).map_or(0.0, |w| phoneme_accuracy(w, name));
        scored.push((words.clone(), syllables, lengths));
    }
    let n = scored.len();
    WordScores {
        step,
        words: scored.iter().map(|u| u.0.len()).sum(),
        morphemes,
        phrase_words,
        token: token_scores(&scored),
        names_found: found.len(),
        names_taught: names.len(),
        name_par: if n == 0 { 0.0 } else { name_par / n as f64 },
    }
}
