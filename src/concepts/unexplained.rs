//! "Don't know": the probability that no learned word explains a test utterance.
//!
//! A heard spelling `u` the language model does not know is either a learned word `w`
//! misheard (the edit channel, [`WordChannel`]) or a word the robot has not learned. In
//! the word model's empty context these are its seated words and a new draw from the
//! base: `P(w) = (c_w − d·t_w) / (θ + c)` and `P(new) = (θ + d·t) / (θ + c)` (Teh 2006,
//! eq. 4), the new word spelled `u` with the base probability `G0(u)` (heard through the
//! channel the base stays about as it is: it spreads over spellings smoothly). So
//! `P(new | u) = P(new) G0(u) / (P(new) G0(u) + Σ_w P(w) P(u | w))`. A recognition
//! `S⁽ⁿ⁾` is unexplained if every word of it is new (none is when it holds a known
//! word), and `P(unexplained | y) = Σ_n P(S⁽ⁿ⁾ | y) Π_{u ∈ S⁽ⁿ⁾} P(new | u)`.

use super::recognize::{Hypothesis, WordChannel};
use crate::lexicon::{Npylm, UNKNOWN};
use crate::math::log_sum_exp;

/// `P(unexplained | y)` of the recognitions `hypotheses` with `model`, the learned words
/// heard through `words`.
pub fn unexplained(model: &Npylm, hypotheses: &[Hypothesis], words: &WordChannel) -> f64 {
    let root = model.word_model.restaurant(&[]);
    let (d, theta) = (model.word_model.discount(0), model.word_model.strength(0));
    let (c, t) = root.map_or((0.0, 0.0), |r| {
        (f64::from(r.customers()), f64::from(r.tables()))
    });
    let ln_new = ((theta + d * t) / (theta + c)).ln();
    let ln_seated = |w: u32| {
        let (cw, tw) = root.map_or((0, 0), |r| r.dish(w));
        ((f64::from(cw) - d * f64::from(tw)) / (theta + c)).ln()
    };
    // (A spelling no learned word can be heard as is new, whatever its base probability.)
    let ln_new_given = |u: &[u32]| {
        let known = words.ln_heard_from(u, ln_seated);
        if known == f64::NEG_INFINITY {
            return 0.0;
        }
        let new = ln_new + model.base(u).ln();
        new - log_sum_exp(new, known)
    };
    hypotheses
        .iter()
        .filter(|h| h.words.iter().all(|&w| w == UNKNOWN))
        .map(|h| {
            let ln_all_new: f64 = h.spellings.iter().map(|u| ln_new_given(u)).sum();
            (h.log_prob + ln_all_new).exp()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::{add_utterance, EditChannel};
    use crate::rng::{stream, Channel};

    /// A model over 6 symbols that has learned the words `[0, 1, 2]` (three times) and
    /// `[3, 4]` (once), each its own utterance.
    fn model() -> (Npylm, u32, u32) {
        let mut m = Npylm::new(6, 8, 3);
        let (a, b) = (m.intern(&[0, 1, 2]), m.intern(&[3, 4]));
        let mut rng = stream(1, Channel::Lexicon, 0);
        for w in [a, a, b, a] {
            add_utterance(&mut m, &[w], &mut rng);
        }
        (m, a, b)
    }

    fn heard(spellings: Vec<Vec<u32>>, words: Vec<u32>, log_prob: f64) -> Hypothesis {
        Hypothesis {
            words,
            spellings,
            log_prob,
        }
    }

    #[test]
    fn a_recognition_holding_a_learned_word_is_explained() {
        let (m, a, _) = model();
        let words = WordChannel::new(m.known_words().collect(), EditChannel::new(0.1, 6));
        let h = heard(vec![vec![0, 1, 2]], vec![a], 0.0);
        assert_eq!(unexplained(&m, &[h], &words), 0.0);
    }

    #[test]
    fn an_unknown_spelling_is_new_with_the_probability_the_formula_gives() {
        let (m, a, b) = model();
        let channel = EditChannel::new(0.1, 6);
        let words = WordChannel::new(m.known_words().collect(), channel);
        let u = vec![5, 5, 5, 5];
        // By hand: the empty context's seating and hyperparameters.
        let r = m.word_model.restaurant(&[]).unwrap();
        let (d, theta) = (m.word_model.discount(0), m.word_model.strength(0));
        let (c, t) = (f64::from(r.customers()), f64::from(r.tables()));
        let seated = |w: u32| (f64::from(r.dish(w).0) - d * f64::from(r.dish(w).1)) / (theta + c);
        let known: f64 = [a, b]
            .iter()
            .map(|&w| seated(w) * channel.ln_prob(&u, m.spelling(w)).exp())
            .sum();
        let new = (theta + d * t) / (theta + c) * m.base(&u);
        let want = new / (new + known);
        // Two recognitions: all-unknown with probability 0.6, one holding `a` with 0.4.
        let list = [
            heard(vec![u.clone()], vec![UNKNOWN], 0.6f64.ln()),
            heard(vec![vec![0, 1, 2]], vec![a], 0.4f64.ln()),
        ];
        let got = unexplained(&m, &list, &words);
        assert!((got - 0.6 * want).abs() < 1e-12, "{got} vs {}", 0.6 * want);
        assert!(want > 0.5, "a spelling far from every learned word: {want}");
        // A spelling one substitution from a learned word is that word misheard.
        let near = heard(vec![vec![0, 1, 3]], vec![UNKNOWN], 0.0);
        assert!(unexplained(&m, &[near], &words) < 0.5);
    }
}
