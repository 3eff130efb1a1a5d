//! Why PRR stops short of 0.9 on `look-alike-offices` (issue 6). There the two offices
//! have different names but one scene category; under the model's own collapsed joint
//! probability, with every utterance segmented exactly into its phrases, labelling the
//! offices as one concept is more probable than the truth (one concept per name).
//! Within a concept p(x | S, Θ) does not tie a name to a position, so no inference,
//! online or batch, can answer both offices' test utterances right.

use spcoslam::concepts::multinomial::ln_dirichlet_multinomial;
use spcoslam::concepts::ConceptParams;
use spcoslam::session::Session;
use spcoslam::sim::{simulate, Scenario};
use statrs::function::gamma::ln_gamma;
use std::collections::BTreeMap;

/// `ln` of the Chinese restaurant process's probability of a partition with these
/// block sizes, at concentration `a`: `K ln a + Σ ln Γ(n_k) + ln Γ(a) − ln Γ(a + N)`.
fn ln_crp(sizes: &[usize], a: f64) -> f64 {
    let n: usize = sizes.iter().sum();
    sizes.len() as f64 * a.ln()
        + sizes.iter().map(|&s| ln_gamma(s as f64)).sum::<f64>()
        + ln_gamma(a)
        - ln_gamma(a + n as f64)
}

/// The terms of the collapsed joint that depend on the concept labels `concept` (one
/// per teaching event; the position distributions are the places, the same under
/// every labelling compared): the CRP over concepts (α), per concept the CRP of its
/// events over places (γ), and the Dirichlet-multinomial marginals of its words (β,
/// over the session's word types) and of its image counts (χ), in that order.
fn ln_joint(
    session: &Session,
    words: &[Vec<usize>],
    concept: &[usize],
    p: &ConceptParams,
) -> [f64; 4] {
    let vocabulary = words.iter().flatten().max().map_or(0, |&w| w + 1);
    let images: Vec<&[u32]> = session.teachings().map(|t| t.image.as_slice()).collect();
    let dims = images[0].len();
    let mut by_concept: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (t, &l) in concept.iter().enumerate() {
        by_concept.entry(l).or_default().push(t);
    }
    let sizes: Vec<usize> = by_concept.values().map(Vec::len).collect();
    let mut terms = [ln_crp(&sizes, p.alpha), 0.0, 0.0, 0.0];
    for events in by_concept.values() {
        let mut places: BTreeMap<&str, usize> = BTreeMap::new();
        let (mut w, mut f) = (vec![0u32; vocabulary], vec![0u32; dims]);
        for &t in events {
            *places.entry(&session.truth.events[t].place).or_default() += 1;
            for &word in &words[t] {
                w[word] += 1;
            }
            for (d, &n) in images[t].iter().enumerate() {
                f[d] += n;
            }
        }
        let place_sizes: Vec<usize> = places.into_values().collect();
        terms[1] += ln_crp(&place_sizes, p.gamma);
        terms[2] += ln_dirichlet_multinomial(&vec![0; vocabulary], &w, p.beta);
        terms[3] += ln_dirichlet_multinomial(&vec![0; dims], &f, p.chi);
    }
    terms
}

/// How much more probable, in nats, the labels of `session`'s events are with the two
/// offices in one concept than with one concept per name, every utterance segmented
/// exactly into its phrases (the names are words); printed by term.
fn gain_of_merging_the_offices(session: &Session, params: &ConceptParams) -> f64 {
    let offices = ["admin", "professor"];
    let mut ids: BTreeMap<&str, usize> = BTreeMap::new();
    let words: Vec<Vec<usize>> = session
        .truth
        .utterances
        .iter()
        .map(|u| {
            u.spoken
                .phrase_words
                .iter()
                .map(|w| {
                    let next = ids.len();
                    *ids.entry(w).or_insert(next)
                })
                .collect()
        })
        .collect();
    // The truth: one concept per name (the two dead ends share theirs).
    let mut names: BTreeMap<&str, usize> = BTreeMap::new();
    let truth: Vec<usize> = session
        .truth
        .events
        .iter()
        .map(|e| {
            let next = names.len();
            *names.entry(&e.name).or_insert(next)
        })
        .collect();
    let office_concept = session
        .truth
        .events
        .iter()
        .zip(&truth)
        .find(|(e, _)| e.place == offices[0])
        .map(|(_, &l)| l)
        .expect("the first office is taught");
    let merged: Vec<usize> = session
        .truth
        .events
        .iter()
        .zip(&truth)
        .map(|(e, &l)| {
            if offices.contains(&e.place.as_str()) {
                office_concept
            } else {
                l
            }
        })
        .collect();
    assert_ne!(truth, merged, "both offices are taught");
    let (m, t) = (
        ln_joint(session, &words, &merged, params),
        ln_joint(session, &words, &truth, params),
    );
    let by_term: Vec<String> = (0..4).map(|i| format!("{:+.1}", m[i] - t[i])).collect();
    let gain: f64 = m.iter().sum::<f64>() - t.iter().sum::<f64>();
    eprintln!(
        "{} seed {}: merging the offices changes ln p by {gain:+.1} \
         (concepts, places, words, images: {})",
        session.meta.scenario,
        session.meta.seed,
        by_term.join(", ")
    );
    gain
}

#[test]
fn the_models_joint_prefers_the_two_offices_in_one_concept_only_where_they_look_alike() {
    let params = ConceptParams::default();
    let session = |path: &str, seed: u64| {
        let scenario = Scenario::embedded(path).unwrap().with_seed(seed);
        simulate(&scenario, &|_, _, _| {}).unwrap()
    };
    // The ten sessions of the look-alike sweep: one scene category for both offices.
    for seed in 2017..=2026 {
        let alike = session("scenarios/look-alike-offices.toml", seed);
        let gain = gain_of_merging_the_offices(&alike, &params);
        assert!(
            gain > 0.0,
            "seed {seed}: merging the offices costs {gain} nats"
        );
    }
    // In the default world, where the professor's office has a category of its own,
    // the truth wins.
    for seed in 2017..=2019 {
        let distinct = session("scenarios/office.toml", seed);
        let gain = gain_of_merging_the_offices(&distinct, &params);
        assert!(
            gain < 0.0,
            "seed {seed}: merging distinct offices gains {gain} nats"
        );
    }
}

#[test]
fn the_crp_partition_probability_matches_sequential_seating() {
    // Customers seated one by one: the first at a new table; then an existing table
    // with weight n_k, a new one with weight a, over (n + a).
    let a = 2.5;
    let sizes = [3usize, 1, 2];
    let seq = [0usize, 0, 1, 2, 0, 2];
    let mut counts = vec![0usize; sizes.len()];
    let mut ln_p = 0.0;
    for (n, &k) in seq.iter().enumerate() {
        let weight = if counts[k] == 0 { a } else { counts[k] as f64 };
        ln_p += (weight / (n as f64 + a)).ln();
        counts[k] += 1;
    }
    assert!((ln_crp(&sizes, a) - ln_p).abs() < 1e-12);
}
