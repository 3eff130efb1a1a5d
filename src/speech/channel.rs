//! The acoustic channel: what a syllable recognizer makes of an utterance.
//!
//! 1. Errors: each true syllable is, with probability `error_rate`, substituted (by a
//!    phonetically close syllable, `P(t | s) ∝ exp(−λ·d(s, t))`), deleted (ん, っ and
//!    devoiced u/i more often) or preceded by an inserted syllable (a short vowel — often
//!    the previous vowel again, a lengthening — or っ). One error is one edit, so the
//!    expected syllable error rate of the heard sequence is `error_rate`.
//! 2. The lattice: the heard sequence is its best path (score 0 before normalisation);
//!    each heard arc has `alternatives` competitors of lower score, closer syllables
//!    scoring higher; each run of errors is, with probability `recovery`, bridged by a
//!    detour spelling the truth, scoring just below the heard path. The true path is in
//!    the lattice only when every run is bridged (or a competitor happens to restore it).
//! 3. The lattice is normalised (see [`Lattice`]'s probability convention).

use super::builder::LatticeBuilder;
use super::lattice::{Lattice, LatticeError};
use super::phonetics::{distance, is_fragile};
use super::Syllable;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp1};
use serde::{Deserialize, Serialize};

/// Sharpness λ of the confusion distribution over phonetic distance.
const CONFUSION_SHARPNESS: f64 = 2.5;
/// Relative frequencies of substitutions, deletions and insertions among errors.
const SUBSTITUTION: f64 = 0.6;
const DELETION: f64 = 0.25;
const INSERTION: f64 = 0.15;
/// How much less often a sturdy syllable is deleted than a fragile one.
const STURDY_DELETION: f64 = 0.3;

/// Parameters of the channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelConfig {
    /// Expected syllable error rate of the 1-best path, in [0, 1).
    pub error_rate: f64,
    /// Competing arcs per heard syllable (the lattice's size).
    pub alternatives: usize,
    /// Probability that a run of errors is bridged by a path spelling the truth.
    pub recovery: f64,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        Self {
            error_rate: 0.25,
            alternatives: 3,
            recovery: 0.5,
        }
    }
}

/// A syllable drawn from `P(t | s) ∝ exp(−λ·d(s, t))`, `t ≠ s`, excluding `exclude`.
pub fn confuse<R: Rng + ?Sized>(
    s: Syllable,
    exclude: &[Syllable],
    rng: &mut R,
) -> Option<Syllable> {
    let weights: Vec<(Syllable, f64)> = Syllable::all()
        .filter(|&t| t != s && !exclude.contains(&t))
        .map(|t| (t, (-CONFUSION_SHARPNESS * distance(s, t)).exp()))
        .collect();
    let total: f64 = weights.iter().map(|(_, w)| w).sum();
    let mut u = rng.random::<f64>() * total;
    for (t, w) in &weights {
        if u < *w {
            return Some(*t);
        }
        u -= w;
    }
    weights.last().map(|(t, _)| *t)
}

/// One position of the alignment between truth and what was heard.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slot {
    heard: Option<Syllable>,
    truth: Option<Syllable>,
}

fn vowel_syllable(v: char) -> Syllable {
    Syllable::from_romaji(&v.to_string()).unwrap_or(Syllable(0))
}

fn inserted<R: Rng + ?Sized>(previous: Option<Syllable>, rng: &mut R) -> Syllable {
    if let Some(v) = previous
        .and_then(|p| p.vowel())
        .filter(|_| rng.random_bool(0.5))
    {
        return vowel_syllable(v);
    }
    let choices = ["a", "i", "u", "e", "o", "q"];
    Syllable::from_romaji(choices[rng.random_range(0..choices.len())]).unwrap_or(Syllable(0))
}

fn corrupt<R: Rng + ?Sized>(truth: &[Syllable], error_rate: f64, rng: &mut R) -> Vec<Slot> {
    let mut slots = Vec::with_capacity(truth.len() + 2);
    for &t in truth {
        if !rng.random_bool(error_rate) {
            slots.push(Slot {
                heard: Some(t),
                truth: Some(t),
            });
            continue;
        }
        let deletion = DELETION * if is_fragile(t) { 1.0 } else { STURDY_DELETION };
        let u = rng.random::<f64>() * (SUBSTITUTION + deletion + INSERTION);
        if u < SUBSTITUTION {
            slots.push(Slot {
                heard: confuse(t, &[], rng),
                truth: Some(t),
            });
        } else if u < SUBSTITUTION + deletion {
            slots.push(Slot {
                heard: None,
                truth: Some(t),
            });
        } else {
            let previous = slots.iter().rev().find_map(|s: &Slot| s.heard);
            slots.push(Slot {
                heard: Some(inserted(previous, rng)),
                truth: None,
            });
            slots.push(Slot {
                heard: Some(t),
                truth: Some(t),
            });
        }
    }
    if slots.iter().all(|s| s.heard.is_none()) {
        // Nothing heard at all: a recognizer always outputs something; keep one syllable
        // as a substitution instead of a deletion.
        if let Some(first) = slots.first_mut() {
            first.heard = first.truth.and_then(|t| confuse(t, &[], rng));
        }
    }
    slots
}

/// The lattice the recognizer outputs for the true syllables `truth`; fails only for
/// an empty `truth`.
pub fn hear<R: Rng + ?Sized>(
    truth: &[Syllable],
    config: &ChannelConfig,
    rng: &mut R,
) -> Result<Lattice, LatticeError> {
    let slots = corrupt(truth, config.error_rate, rng);
    let mut b = LatticeBuilder::new();
    // Backbone: node k after k heard syllables; `at[i]` is the node before slot i.
    let mut nodes = vec![b.node(0.0)];
    let mut at = Vec::with_capacity(slots.len() + 1);
    for slot in &slots {
        at.push(nodes.len() - 1);
        if let Some(h) = slot.heard {
            let from = *nodes.last().unwrap_or(&0);
            let to = b.node(nodes.len() as f64);
            b.arc(from, to, h, 0.0);
            let mut taken = vec![h];
            for _ in 0..config.alternatives {
                if let Some(t) = confuse(h, &taken, rng) {
                    taken.push(t);
                    let margin = 0.5 + 0.5 * distance(h, t) + {
                        let e: f64 = Exp1.sample(rng);
                        e
                    };
                    b.arc(from, to, t, -margin);
                }
            }
            nodes.push(to);
        }
    }
    at.push(nodes.len() - 1);
    for (first, last) in error_runs(&slots) {
        if !rng.random_bool(config.recovery) {
            continue;
        }
        let (first, last) = widen(&slots, first, last);
        let spelled: Vec<Syllable> = slots[first..=last].iter().filter_map(|s| s.truth).collect();
        let margin = 0.3
            + 0.5 * {
                let e: f64 = Exp1.sample(rng);
                e
            };
        b.chain(nodes[at[first]], nodes[at[last + 1]], &spelled, -margin);
    }
    b.build().map(|l| l.normalized())
}

/// Maximal runs `[first, last]` of slots that are not matches.
fn error_runs(slots: &[Slot]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < slots.len() {
        if slots[i].heard == slots[i].truth {
            i += 1;
            continue;
        }
        let first = i;
        while i + 1 < slots.len() && slots[i + 1].heard != slots[i + 1].truth {
            i += 1;
        }
        runs.push((first, i));
        i += 1;
    }
    runs
}

/// Grows a run by neighbouring matches until it has both a true and a heard syllable, so
/// that a detour spelling its truth can join two distinct backbone nodes.
fn widen(slots: &[Slot], mut first: usize, mut last: usize) -> (usize, usize) {
    let has = |f: usize, l: usize, pick: fn(&Slot) -> bool| slots[f..=l].iter().any(pick);
    while !(has(first, last, |s| s.truth.is_some()) && has(first, last, |s| s.heard.is_some())) {
        if last + 1 < slots.len() {
            last += 1;
        } else if first > 0 {
            first -= 1;
        } else {
            break;
        }
    }
    (first, last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Channel};
    use crate::speech::{edit_distance, parse_romaji};

    #[test]
    fn error_free_channel_hears_the_truth() {
        let truth = parse_romaji("kokowakyuukeijodesu").unwrap();
        let config = ChannelConfig {
            error_rate: 0.0,
            ..ChannelConfig::default()
        };
        let l = hear(&truth, &config, &mut stream(1, Channel::Speech, 0)).unwrap();
        assert_eq!(l.best_path(), truth);
        assert_eq!(l.oracle_distance(&truth), 0);
    }

    #[test]
    fn one_error_is_one_edit_in_expectation() {
        let truth = parse_romaji("konobashononamaewakyouiNkeNkyuushitsu").unwrap();
        let mut rng = stream(2, Channel::Speech, 0);
        let (mut edits, mut ops) = (0, 0);
        for _ in 0..300 {
            let slots = corrupt(&truth, 0.3, &mut rng);
            let heard: Vec<Syllable> = slots.iter().filter_map(|s| s.heard).collect();
            edits += edit_distance(&heard, &truth);
            ops += slots.iter().filter(|s| s.heard != s.truth).count();
        }
        assert!(edits <= ops);
        assert!(edits as f64 > 0.9 * ops as f64, "edits {edits} ops {ops}");
    }
}
