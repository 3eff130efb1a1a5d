//! How strongly a session's teaching lattices attest each place name, against the
//! spellings one syllable away.
//!
//! The speech channel makes the heard sequence each lattice's best path, and puts most
//! substitutions on the nearest syllables (`speech::channel`). So a name can be misheard
//! the same way in more of its utterances than it is heard right: `robie` spelled by 3 of
//! the lobby's lattices, `robii` by 2. A learner that names a concept by the spelling its
//! lattices best agree on then names it wrong, however well it segments. Counting the
//! names so *outvoted* tells how much naming accuracy a session's lattices allow.
//!
//! A rival is the name with one syllable substituted anywhere, or one deleted or
//! inserted inside it. A deletion at either end leaves a part of the name, which every
//! lattice spelling the name spells too; insertions at the ends are left out with them.

use crate::session::Session;
use crate::speech::{syllable_ids, to_romaji, Lattice, Syllable};
use std::collections::BTreeSet;

/// The syllables fit the bits of a `u128` mask.
const _: () = assert!(crate::speech::COUNT <= 128);

/// One name as the teaching lattices of its place(s) attest it.
#[derive(Debug, Clone, PartialEq)]
pub struct NameEvidence {
    /// The name (romaji).
    pub name: String,
    /// Ids of the places taught under it, in the order first taught (two dead ends may
    /// share a name, and then a concept).
    pub places: Vec<String>,
    /// The teaching utterances of the name.
    pub lattices: usize,
    /// Of them, those with a path spelling the name.
    pub spelled: usize,
    /// The rival that most of them spell (the first in syllable order of equals), and
    /// how many; `None` when none spells a rival.
    pub rival: Option<(String, usize)>,
}

impl NameEvidence {
    /// The rival and its count, if it is spelled by more of the lattices than the name.
    pub fn outvoted_by(&self) -> Option<(&str, usize)> {
        let (rival, count) = self.rival.as_ref()?;
        (*count > self.spelled).then_some((rival.as_str(), *count))
    }

    /// Whether a rival is spelled by more of the lattices than the name.
    pub fn outvoted(&self) -> bool {
        self.outvoted_by().is_some()
    }
}

/// Every name taught in `session`, in the order first taught.
pub fn name_evidence(session: &Session) -> Vec<NameEvidence> {
    struct Taught<'s> {
        name: &'s str,
        places: Vec<String>,
        syllables: Vec<Syllable>,
        lattices: Vec<&'s Lattice>,
    }
    let mut names: Vec<Taught> = Vec::new();
    for (teaching, truth) in session.teachings().zip(&session.truth.utterances) {
        let index = match names.iter().position(|n| n.name == truth.name) {
            Some(i) => i,
            None => {
                let [a, b] = truth.spoken.name_span;
                names.push(Taught {
                    name: &truth.name,
                    places: Vec::new(),
                    syllables: truth.spoken.syllables[a..b].to_vec(),
                    lattices: Vec::new(),
                });
                names.len() - 1
            }
        };
        let taught = &mut names[index];
        if !taught.places.contains(&truth.place) {
            taught.places.push(truth.place.clone());
        }
        taught.lattices.push(&teaching.lattice);
    }
    names
        .into_iter()
        .map(|n| {
            let (spelled, rival) = attestation(&n.syllables, &n.lattices);
            NameEvidence {
                name: n.name.to_string(),
                places: n.places,
                lattices: n.lattices.len(),
                spelled,
                rival: rival.map(|(r, count)| (to_romaji(&r), count)),
            }
        })
        .collect()
}

/// How many of `lattices` spell `name`, and the rival most of them spell, with its count.
fn attestation(
    name: &[Syllable],
    lattices: &[&Lattice],
) -> (usize, Option<(Vec<Syllable>, usize)>) {
    // A spelling can be on a lattice's path only if each of its syllables is an arc's.
    let masks: Vec<u128> = lattices
        .iter()
        .map(|l| mask(l.arcs().iter().map(|a| a.syllable)))
        .collect();
    let heard = masks.iter().fold(0, |a, m| a | m);
    let spelling = |s: &[Syllable]| {
        let (needed, ids) = (mask(s.iter().copied()), syllable_ids(s));
        lattices
            .iter()
            .zip(&masks)
            .filter(|(l, m)| needed & !**m == 0 && l.contains_spelling(&ids))
            .count()
    };
    let mut best: Option<(Vec<Syllable>, usize)> = None;
    for rival in rivals(name, heard) {
        let count = spelling(&rival);
        if count > best.as_ref().map_or(0, |b| b.1) {
            best = Some((rival, count));
        }
    }
    (spelling(name), best)
}

/// The set of `syllables` as bits (there are fewer than 128).
fn mask(syllables: impl Iterator<Item = Syllable>) -> u128 {
    syllables.fold(0, |m, s| m | 1 << s.0)
}

/// The spellings one syllable away from `name` (see the module's doc) whose new
/// syllable, if any, is in `heard`, in syllable order, each once.
fn rivals(name: &[Syllable], heard: u128) -> BTreeSet<Vec<Syllable>> {
    let candidates = || Syllable::all().filter(move |t| heard & 1 << t.0 != 0);
    let mut out = BTreeSet::new();
    for p in 0..name.len() {
        for t in candidates().filter(|&t| t != name[p]) {
            let mut v = name.to_vec();
            v[p] = t;
            out.insert(v);
        }
    }
    for p in 1..name.len() {
        if p + 1 < name.len() {
            let mut v = name.to_vec();
            v.remove(p);
            out.insert(v);
        }
        for t in candidates() {
            let mut v = name.to_vec();
            v.insert(p, t);
            out.insert(v);
        }
    }
    out.remove(name);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::{parse_romaji, Arc};

    fn heard(romaji: &str) -> Lattice {
        Lattice::from_sequence(&parse_romaji(romaji).unwrap()).unwrap()
    }

    #[test]
    fn a_name_misheard_alike_more_often_than_heard_right_is_outvoted() {
        let name = parse_romaji("robii").unwrap();
        let (right, wrong) = (heard("kokowarobiidesu"), heard("robieniimasu"));
        let lattices = [&right, &wrong, &wrong];
        let (spelled, rival) = attestation(&name, &lattices);
        assert_eq!(spelled, 1);
        assert_eq!(rival, Some((parse_romaji("robie").unwrap(), 2)));
        // Heard right twice, the name holds.
        let lattices = [&right, &right, &wrong];
        assert_eq!(
            attestation(&name, &lattices),
            (2, Some((parse_romaji("robie").unwrap(), 1)))
        );
    }

    #[test]
    fn a_lattice_with_both_spellings_counts_for_both() {
        // ro bi, then i or e.
        let s = |r: &str| parse_romaji(r).unwrap()[0];
        let arc = |from, to, syllable, p: f64| Arc {
            from,
            to,
            syllable,
            log_prob: p.ln(),
        };
        let both = Lattice::new(
            4,
            vec![
                arc(0, 1, s("ro"), 1.0),
                arc(1, 2, s("bi"), 1.0),
                arc(2, 3, s("e"), 0.6),
                arc(2, 3, s("i"), 0.4),
            ],
        )
        .unwrap();
        let name = parse_romaji("robii").unwrap();
        let (spelled, rival) = attestation(&name, &[&both]);
        assert_eq!(spelled, 1);
        // The one rival it spells, once.
        assert_eq!(rival, Some((parse_romaji("robie").unwrap(), 1)));
    }

    #[test]
    fn the_rivals_are_the_one_syllable_edits_but_those_at_the_ends_that_shorten_or_lengthen() {
        let name = parse_romaji("kaigi").unwrap();
        let rivals = rivals(&name, u128::MAX);
        let all = Syllable::all().count();
        // 3 positions × (all − 1) substitutes, 1 interior deletion, 2 gaps × all insertions,
        // less the spellings two edits make alike.
        assert!(rivals.len() <= 3 * (all - 1) + 1 + 2 * all);
        assert!(rivals.contains(&parse_romaji("kagi").unwrap()));
        assert!(!rivals.contains(&parse_romaji("kaigii").unwrap()));
        assert!(!rivals.contains(&parse_romaji("igi").unwrap()));
        assert!(!rivals.contains(&name));
        assert!(rivals.contains(&parse_romaji("kaiji").unwrap()));
        assert!(rivals.contains(&parse_romaji("kaiigi").unwrap()));
    }
}
