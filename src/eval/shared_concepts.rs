//! Places a learner cannot tell apart by their names: differently named places whose
//! teaching events fall mostly in one concept. Within a concept the words do not depend
//! on the position distribution (SpCoSLAM's model), so a test utterance naming either
//! place gets one answer for both: at most one of them is recognised.

use crate::session::TruthEvent;
use std::collections::BTreeMap;

/// The pairs `[p, q]` (`p < q`) of places, named differently at their last teaching
/// event, whose events' most frequent concept under `labels` (`labels[u]` = (concept,
/// position) of event `u`; ties to the lower concept) is the same.
pub fn places_sharing_a_concept(
    events: &[TruthEvent],
    labels: &[(usize, usize)],
) -> Vec<[String; 2]> {
    // Per place: its last name and its events' concept counts.
    let mut places: BTreeMap<&str, (&str, BTreeMap<usize, usize>)> = BTreeMap::new();
    for (e, &(concept, _)) in events.iter().zip(labels) {
        let entry = places.entry(&e.place).or_default();
        entry.0 = &e.name;
        *entry.1.entry(concept).or_default() += 1;
    }
    let majority: Vec<(&str, &str, usize)> = places
        .iter()
        .filter_map(|(place, (name, counts))| {
            // The most frequent concept, the lower one of equals.
            let most = counts
                .iter()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))?;
            Some((*place, *name, *most.0))
        })
        .collect();
    let mut pairs = Vec::new();
    for (i, &(p, name_p, lp)) in majority.iter().enumerate() {
        for &(q, name_q, lq) in &majority[i + 1..] {
            if lp == lq && name_p != name_q {
                pairs.push([p.to_string(), q.to_string()]);
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Pose2;

    fn event(step: usize, place: &str, name: &str) -> TruthEvent {
        TruthEvent {
            step,
            frame: step,
            place: place.to_string(),
            name: name.to_string(),
            category: String::new(),
            pose: Pose2::default(),
        }
    }

    #[test]
    fn differently_named_places_in_one_majority_concept_are_paired() {
        let events = [
            event(1, "office-a", "jimushitsu"),
            event(2, "office-b", "keNkyuushitsu"),
            event(3, "end-east", "ikidomari"),
            event(4, "end-west", "ikidomari"),
            event(5, "office-a", "jimushitsu"),
            event(6, "office-b", "keNkyuushitsu"),
            event(7, "kitchen", "daidokoro"),
            event(8, "kitchen", "daidokoro"),
        ];
        // The offices share concept 0 by majority (office-b once in concept 3); the dead
        // ends share concept 1 but one name; the kitchen ties between 2 and 0 → 0.
        let labels = [
            (0, 0),
            (0, 1),
            (1, 2),
            (1, 3),
            (0, 0),
            (3, 4),
            (2, 5),
            (0, 6),
        ];
        let pairs = places_sharing_a_concept(&events, &labels);
        let want = [
            ["kitchen", "office-a"],
            ["kitchen", "office-b"],
            ["office-a", "office-b"],
        ];
        assert_eq!(pairs, want.map(|p| p.map(String::from)));
        // Apart, nothing is shared.
        let apart = [
            (0, 0),
            (3, 1),
            (1, 2),
            (1, 3),
            (0, 0),
            (3, 4),
            (2, 5),
            (2, 6),
        ];
        assert!(places_sharing_a_concept(&events, &apart).is_empty());
    }
}
