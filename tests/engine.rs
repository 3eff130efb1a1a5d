//! Issue 6: the learner on a small scenario — it learns, it is reproducible, and each
//! particle's learner follows its own path through resampling.

use spcoslam::engine::{learn, EngineParams, Method};
use spcoslam::eval::learning::score_learning;
use spcoslam::sim::simulate;

mod common;

fn small_session() -> spcoslam::session::Session {
    let scenario = common::office_scenario("seed = 11\nsteps = 16\n");
    simulate(&scenario, &|_, _, _| {}).unwrap()
}

fn params() -> EngineParams {
    let mut p = EngineParams::with_seed(5);
    p.slam.particles = 8;
    p.lexicon_chains = 3;
    p
}

#[test]
fn method_a_learns_and_the_same_seed_gives_the_same_scorecard() {
    let session = small_session();
    let p = params();
    let run = || {
        let learned = learn(&session, Method::A, &p, &|_, _| {}).unwrap();
        let (card, steps) = score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
        (learned, card, steps)
    };
    let (learned, a, steps) = run();
    let (_, b, _) = run();
    let strip = |mut c: spcoslam::eval::learning::Scorecard| {
        c.seconds = 0.0;
        c
    };
    assert_eq!(strip(a.clone()), strip(b));
    assert_eq!(steps.len(), 16);
    assert!(a.best.nmi_i >= 0.7, "NMI(i) {}", a.best.nmi_i);
    assert!(a.ate < 0.3, "ATE {}", a.ate);
    // The per-query breakdown is the PRR: one entry per test utterance, its verdicts
    // averaging to the rate, each naming a concept of the saved particle with its words.
    assert_eq!(a.queries.len(), session.queries.len());
    let verdicts: Vec<bool> = a.queries.iter().filter_map(|q| q.correct).collect();
    let rate = verdicts.iter().filter(|&&c| c).count() as f64 / verdicts.len() as f64;
    assert!((rate - a.prr).abs() < 1e-12, "{rate} vs PRR {}", a.prr);
    let concepts = learned.learners[learned.best].concepts.concepts.len();
    for q in &a.queries {
        let (l, p) = q.concept.expect("a concept");
        assert!(l < concepts && p > 0.0 && p <= 1.0 + 1e-12, "{q:?}");
        assert!(!q.heard.is_empty() && !q.concept_words.is_empty(), "{q:?}");
        let counts: Vec<u32> = q.concept_words.iter().map(|w| w.1).collect();
        assert!(counts.windows(2).all(|w| w[0] >= w[1]), "{counts:?}");
    }
    // Every particle's learner has seen every step.
    for l in &learned.learners {
        assert_eq!(l.concepts.assignments.len(), 16);
        assert_eq!(l.segmenter.segmentations().len(), 16);
    }
}

#[test]
fn method_a_learns_most_names_of_a_small_tour() {
    // Three places, each named five times, on four session seeds (a loose bound: 8 of
    // the 12 names were found and the naming accuracy averaged 0.58 when this was
    // written; 15 steps leave the search little beyond its 5-step burn-in).
    let (mut found, mut taught, mut naming) = (0, 0, 0.0);
    for seed in 3..7 {
        let scenario = common::office_scenario(&format!(
            "seed = {seed}\nsteps = 15\ntour = [\"kitchen\", \"toilet\", \"meeting\"]\n"
        ));
        let session = simulate(&scenario, &|_, _, _| {}).unwrap();
        let mut p = params();
        p.lexicon_chains = 8;
        let learned = learn(&session, Method::A, &p, &|_, _| {}).unwrap();
        let (card, _) = score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
        found += card.words.names_found;
        taught += card.words.names_taught;
        naming += card.naming.expect("concepts of five events") / 4.0;
    }
    assert_eq!(taught, 12);
    assert!(found > taught / 2, "{found} of {taught} names found");
    assert!(naming >= 0.5, "naming accuracy {naming}");
}

#[test]
fn the_learner_gives_the_same_result_on_one_and_two_threads() {
    // Each particle draws from its own streams, so the parallel stages (particles,
    // the lexicon search's chains, the batch sampler's segmentation) must not depend
    // on how many threads run them: A+ (rejuvenation and forgetting, with the shared
    // search), D (batch) and A-paper (a segmenter per particle), each in a pool of one
    // thread and of two.
    let session = small_session();
    let mut batch = params();
    batch.batch.iterations = 10;
    batch.batch.segment_sweeps = 10;
    batch.batch.truncation = 30;
    for (method, p) in [
        (Method::APlus, params()),
        (Method::D, batch),
        (Method::APaper, params()),
    ] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let learned = learn(&session, method, &p, &|_, _| {}).unwrap();
                let (mut card, steps) =
                    score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
                card.seconds = 0.0;
                let best = &learned.learners[learned.best];
                let model = (
                    best.concepts.assignments.clone(),
                    best.segmenter.segmentations().to_vec(),
                    learned.path.clone(),
                );
                let prr: Vec<Option<f64>> = steps.iter().map(|s| s.prr).collect();
                (card, model, prr)
            })
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.0, two.0, "{method}: scorecards differ");
        assert!(one.1 == two.1, "{method}: learned models differ");
        assert_eq!(one.2, two.2, "{method}: per-step PRR differs");
    }
}

#[test]
fn learners_follow_their_particles_through_resampling() {
    let session = small_session();
    let p = params();
    let learned = learn(&session, Method::A, &p, &|_, _| {}).unwrap();
    assert!(
        learned.resamplings > 0,
        "no resampling happened: the test proves nothing"
    );
    assert_taught_where_the_best_path_is(&session, &learned);
}

/// The best particle's path at each teaching frame is where its learner was taught;
/// returns the number of teaching steps.
fn assert_taught_where_the_best_path_is(
    session: &spcoslam::session::Session,
    learned: &spcoslam::engine::Learned,
) -> usize {
    let best = &learned.learners[learned.best];
    let frames: Vec<usize> = session
        .observations
        .iter()
        .filter(|o| o.teaching.is_some())
        .map(|o| o.frame)
        .collect();
    for (t, frame) in frames.iter().enumerate() {
        let pose = learned
            .path
            .iter()
            .find(|(f, _)| f == frame)
            .map(|(_, p)| *p)
            .expect("a teaching event is a filter update");
        assert_eq!(best.positions[t], [pose.x, pose.y], "step {}", t + 1);
    }
    frames.len()
}

#[test]
fn the_batch_baseline_labels_every_event() {
    let session = small_session();
    let mut p = params();
    p.batch.iterations = 20;
    p.batch.segment_sweeps = 20;
    p.batch.truncation = 30;
    let learned = learn(&session, Method::D, &p, &|_, _| {}).unwrap();
    let (card, steps) = score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
    assert_eq!(learned.learners[0].concepts.assignments.len(), 16);
    assert!(card.best.nmi_i > 0.5, "NMI(i) {}", card.best.nmi_i);
    // One record, at the end, and no online path to score (it was drawn at 0 m).
    assert_eq!(steps.len(), 1);
    assert_eq!(steps[0].ate_online, None);
}

#[test]
fn the_methods_without_images_learn_places_too() {
    let session = small_session();
    // Over four learner seeds: on one 16-step session of 8 particles a single seed's
    // EAR(K) ranges over 0.5–1.0 (learner seeds 1–8, 2026-12-25).
    for method in [Method::B, Method::C] {
        let mut ear_k = Vec::new();
        for seed in 1..=4 {
            let p = EngineParams { seed, ..params() };
            let learned = learn(&session, method, &p, &|_, _| {}).unwrap();
            let (card, _) = score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
            assert!(
                card.best.nmi_i >= 0.7,
                "{method}, seed {seed}: NMI(i) {}",
                card.best.nmi_i
            );
            ear_k.push(card.best.ear_k);
        }
        let mean = ear_k.iter().sum::<f64>() / ear_k.len() as f64;
        assert!(mean > 0.6, "{method}: EAR(K) {ear_k:?}");
    }
}

#[test]
fn a_shared_lexicon_search_gives_every_particle_the_most_probable_chain() {
    use spcoslam::engine::lexicon_search_options;
    use spcoslam::lexicon::Chains;
    use std::sync::Arc;
    let session = small_session();
    let p = params();
    let learned = learn(&session, Method::A, &p, &|_, _| {}).unwrap();
    // The same search run alone over the session's lattices.
    let mut chains = Chains::new(
        lexicon_search_options(p.lexicon.scales),
        p.lexicon_chains,
        p.seed,
    );
    for o in &session.observations {
        if let Some(t) = &o.teaching {
            chains.observe(Arc::new(t.lattice.clone()));
        }
    }
    let best = &chains.chains()[chains.best().0];
    for l in &learned.learners {
        assert_eq!(l.segmenter.segmentations(), best.segmentations());
        // The concepts count each event's current words (the chain reported may have
        // changed from step to step, and with it earlier utterances' words).
        let mut counted = std::collections::BTreeMap::new();
        for (&(c, _), words) in l.concepts.assignments.iter().zip(best.segmentations()) {
            for &w in words {
                *counted.entry((c, w)).or_insert(0u32) += 1;
            }
        }
        let held: std::collections::BTreeMap<(usize, u32), u32> = l
            .concepts
            .concepts
            .iter()
            .enumerate()
            .flat_map(|(c, concept)| concept.words.iter().map(move |(&w, &n)| ((c, w), n)))
            .filter(|&(_, n)| n > 0)
            .collect();
        assert_eq!(held, counted);
    }
    let (card, _) = score_learning(&session, &learned, &p.concepts, p.lexicon.scales, 5);
    assert!(card.best.nmi_i >= 0.7, "NMI(i) {}", card.best.nmi_i);
}

#[test]
fn the_truth_row_is_the_model_fitted_to_the_true_labels_words_and_positions() {
    use spcoslam::eval::ceiling::{truth_model, truth_scorecard};
    use spcoslam::speech::ids_to_romaji;
    use std::collections::BTreeMap;
    let session = small_session();
    let p = params();
    let fitted = truth_model(&session, p.seed).unwrap();
    let (model, state) = (&fitted.model, &fitted.state);
    // Independently: per place (numbered by first appearance) its true positions, and
    // per name its phrase words with their counts.
    let mut places: Vec<&str> = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    let mut sums: BTreeMap<usize, ([f64; 2], u32)> = BTreeMap::new();
    let mut words: BTreeMap<usize, BTreeMap<String, u32>> = BTreeMap::new();
    for (e, u) in session.truth.events.iter().zip(&session.truth.utterances) {
        if !places.contains(&e.place.as_str()) {
            places.push(&e.place);
        }
        if !names.contains(&e.name.as_str()) {
            names.push(&e.name);
        }
        let k = places.iter().position(|&p| p == e.place).unwrap();
        let l = names.iter().position(|&n| n == e.name).unwrap();
        let s = sums.entry(k).or_default();
        s.0[0] += e.pose.x;
        s.0[1] += e.pose.y;
        s.1 += 1;
        for w in &u.spoken.phrase_words {
            *words.entry(l).or_default().entry(w.clone()).or_default() += 1;
        }
    }
    // μ_k: the NIW posterior mean (Σ x + κ0 m0) / (n + κ0) of eq. 19.
    let niw = &p.concepts.niw;
    assert_eq!(state.positions.len(), sums.len());
    for (&k, &(sum, n)) in &sums {
        let mean = niw.posterior(&state.positions[k]).mean;
        for d in 0..2 {
            let expected = (sum[d] + niw.kappa * niw.mean[d]) / (f64::from(n) + niw.kappa);
            assert!((mean[d] - expected).abs() < 1e-9, "place {k}: {mean:?}");
        }
    }
    // W_l's counts: the phrase words of the concept's events.
    assert_eq!(state.concepts.len(), words.len());
    for (&l, expected) in &words {
        let held: BTreeMap<String, u32> = state.concepts[l]
            .words
            .iter()
            .filter(|(_, &n)| n > 0)
            .map(|(&w, &n)| (ids_to_romaji(model.spelling(w)), n))
            .collect();
        assert_eq!(&held, expected, "concept {l}");
    }
    // Its scorecard: the true labels, every name a word, scored by the same PRR rule.
    let card = truth_scorecard(&session, &p.concepts, p.lexicon.scales, p.seed).unwrap();
    assert_eq!(card.best.values(), [1.0; 6]);
    assert_eq!(card.words.names_found, card.words.names_taught);
    assert_eq!(card.words.token.f, 1.0);
    let verdicts: Vec<bool> = card.queries.iter().filter_map(|q| q.correct).collect();
    let rate = verdicts.iter().filter(|&&c| c).count() as f64 / verdicts.len() as f64;
    assert_eq!(rate, card.prr);
    assert_eq!(
        card,
        truth_scorecard(&session, &p.concepts, p.lexicon.scales, p.seed)
            .map(|c| spcoslam::eval::learning::Scorecard {
                seconds: card.seconds,
                ..c
            })
            .unwrap()
    );
}

/// Issue 25: learning in the loop — each frame handed to the online learners as the
/// simulator produces it, no session held with its scans — learns and scores exactly as
/// learning from the session simulated and saved first; the batch method (D) learns from
/// the session afterwards.
#[test]
fn learning_in_the_loop_equals_learning_from_the_saved_session() {
    use spcoslam::experiment::{learn_and_score, score, simulate_and_learn, Quiet};
    let scenario = common::office_scenario("seed = 12\nsteps = 6\n");
    let mut p = params();
    p.slam.particles = 4;
    let methods = [Method::A, Method::C, Method::D];
    let (live, learned) = simulate_and_learn(&scenario, &methods, &p, false, &Quiet).unwrap();
    // D needs the scans afterwards, so they were kept; without D they are not.
    assert!(live.observations.iter().all(|o| !o.ranges.is_empty()));
    let online = [Method::A, Method::C];
    let (lean, _) = simulate_and_learn(&scenario, &online, &p, false, &Quiet).unwrap();
    assert!(lean.observations.iter().all(|o| o.ranges.is_empty()));
    let saved = simulate(&scenario, &|_, _, _| {}).unwrap();
    assert_eq!(
        live, saved,
        "the session of the loop, scans kept, is the saved one"
    );
    assert_eq!(lean.truth, saved.truth);
    assert_eq!(learned.len(), 2, "one per online method");
    let strip = |mut s: spcoslam::experiment::Scored| {
        s.card.seconds = 0.0;
        for step in &mut s.steps {
            step.seconds = 0.0;
        }
        (s.card, s.steps, s.learned.weights, s.learned.path)
    };
    for (method, l) in learned {
        let in_loop = strip(score(&lean, l, &p));
        let from_saved = strip(learn_and_score(&saved, method, &p, &Quiet).unwrap());
        assert_eq!(in_loop, from_saved, "{method}");
    }
}

#[test]
fn learners_follow_the_path_a_loop_closure_corrects() {
    // The ring's biased odometry drifts metres a lap; with the odometry fits and the
    // loop search (the defaults), the filter corrects its best path when it comes round.
    let scenario =
        spcoslam::sim::Scenario::load(std::path::Path::new("scenarios/ring.toml")).unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let mut p = params();
    // Seed 2 with 8 particles closes one loop (seeds 1–7: 4 of 7 do).
    p.seed = 2;
    let learned = learn(&session, Method::A, &p, &|_, _| {}).unwrap();
    assert!(
        learned.loop_closures > 0,
        "no loop was closed: the test proves nothing"
    );
    let steps = assert_taught_where_the_best_path_is(&session, &learned);
    let best = &learned.learners[learned.best];
    // The position distributions hold the moved positions: each one's sum is that of
    // the events assigned to it.
    let concepts = &best.concepts;
    for (k, stats) in concepts.positions.iter().enumerate() {
        let members: Vec<usize> = (0..steps)
            .filter(|&t| concepts.assignments[t].1 == k)
            .collect();
        assert_eq!(stats.n as usize, members.len());
        for axis in 0..2 {
            let sum: f64 = members.iter().map(|&t| best.positions[t][axis]).sum();
            assert!(
                (stats.sum[axis] - sum).abs() < 1e-9,
                "k {k}: {stats:?} vs {sum}"
            );
        }
    }
}
