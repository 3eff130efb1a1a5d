//! Issue 5 (text part): segmentation scores on the Brent corpus, determinism, bad input.

use spcoslam::lexicon::corpus::Corpus;
use spcoslam::lexicon::score::score;
use spcoslam::lexicon::{log_joint, segment_chain, segment_text, Npylm, SegmentOptions};
use std::path::Path;

mod common;

/// The Brent corpus from `../shared` (beside the checkout in development and CI): a
/// missing file fails the test rather than skipping it.
fn brent() -> Corpus {
    let path = Path::new("../shared/data/brent/br-phono.txt");
    Corpus::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn scorer_reproduces_the_published_sanity_figures_on_brent() {
    let c = brent();
    assert_eq!(c.utterances.len(), 9790);
    assert_eq!(c.truth.iter().map(Vec::len).sum::<usize>(), 33399);
    let whole: Vec<_> = c
        .utterances
        .iter()
        .zip(&c.truth)
        .map(|(u, t)| (u.clone(), vec![u.len()], t.clone()))
        .collect();
    let chars: Vec<_> = c
        .utterances
        .iter()
        .zip(&c.truth)
        .map(|(u, t)| (u.clone(), vec![1; u.len()], t.clone()))
        .collect();
    let exact: Vec<_> = c
        .utterances
        .iter()
        .zip(&c.truth)
        .map(|(u, t)| (u.clone(), t.clone(), t.clone()))
        .collect();
    // Published: each utterance as one word 9.51, each phoneme a word 2.62 (token F, %).
    assert!(
        (100.0 * score(&whole).token.f - 9.51).abs() < 0.005,
        "{}",
        score(&whole).token.f
    );
    assert!(
        (100.0 * score(&chars).token.f - 2.62).abs() < 0.005,
        "{}",
        score(&chars).token.f
    );
    let perfect = score(&exact);
    assert_eq!(
        (perfect.token.f, perfect.boundary.f, perfect.lexicon.f),
        (1.0, 1.0, 1.0)
    );
}

fn small() -> Corpus {
    let mut text = String::new();
    for k in 0..120 {
        let lines = [
            "yu want tu si D6 bUk",
            "lUk D*z 6 b7",
            "&nd 6 dOgi",
            "yu want It",
            "lUk &t DIs",
        ];
        text.push_str(lines[k % lines.len()]);
        text.push('\n');
    }
    Corpus::parse(Path::new("small.txt"), &text).unwrap()
}

/// The plain sampler: no annealing, no rejuvenation.
fn plain(iterations: usize, seed: u64) -> SegmentOptions {
    SegmentOptions {
        iterations,
        seed,
        anneal: 0,
        rejuvenation: 0,
        chains: 1,
        ..SegmentOptions::default()
    }
}

#[test]
fn sweeps_improve_token_f_on_brent() {
    let c = brent();
    let mut f = Vec::new();
    segment_chain(&c, &plain(10, 2), 0, &mut |r| f.push(r.scores.token.f));
    // Far above the trivial segmentations (9.5 % and 2.6 %), and better after learning.
    assert!(f[0] > 0.4, "first sweep {}", f[0]);
    assert!(f[9] > f[0] + 0.02, "token F by sweep: {f:?}");
}

/// Rejuvenation redoes utterances segmented while the model was nearly empty. Measured
/// on the default first sweep (inverse temperature 4): seed 1 token F 0.688 without,
/// 0.789 with 2 per utterance; seed 2 0.707 and 0.734.
#[test]
fn rejuvenation_lifts_the_first_sweep_on_brent() {
    let c = brent();
    for seed in [1, 2] {
        let first = |rejuvenation| {
            let options = SegmentOptions {
                iterations: 1,
                seed,
                rejuvenation,
                ..SegmentOptions::default()
            };
            let mut f = 0.0;
            segment_chain(&c, &options, 0, &mut |r| f = r.scores.token.f);
            f
        };
        let (without, with) = (first(0), first(2));
        assert!(
            with > without + 0.02,
            "seed {seed}: {without} without, {with} with"
        );
    }
}

/// One utterance, one two-character word: under the empty model the word costs its
/// base probability `G0'(w)` and the end, with one customer at one table in the
/// unigram restaurant (d = 0.5, θ = 1), `(θ + d) / (θ + 1) · EOS_BASE`.
#[test]
fn the_log_joint_of_a_one_word_corpus_is_its_base_and_end() {
    let c = Corpus::parse(Path::new("one.txt"), "ab\n").unwrap();
    let options = SegmentOptions::default();
    let model = Npylm::new(c.alphabet.len() as u32, options.max_len, options.char_order);
    let expected = model.base(&c.utterances[0]).ln() + (0.75 * spcoslam::lexicon::EOS_BASE).ln();
    let got = log_joint(&c, &[vec![2]], &options);
    assert!((got - expected).abs() < 1e-12, "{got} against {expected}");
    // A word longer than the longest allowed has no probability.
    let long = Corpus::parse(Path::new("long.txt"), &format!("{}\n", "a".repeat(12))).unwrap();
    assert_eq!(log_joint(&long, &[vec![12]], &options), f64::NEG_INFINITY);
}

#[test]
fn same_seed_same_segmentation_and_the_most_probable_chain_is_reported() {
    let c = small();
    let options = SegmentOptions {
        iterations: 15,
        seed: 4,
        chains: 3,
        ..SegmentOptions::default()
    };
    let a = segment_text(&c, &options, &|_, _| {});
    let b = segment_text(&c, &options, &|_, _| {});
    assert_eq!(a, b);
    let other = segment_text(&c, &SegmentOptions { seed: 5, ..options }, &|_, _| {});
    assert_ne!(a.best().lengths, other.best().lengths);
    // Each chain is its own: a lone chain j reproduces chain j of the set.
    for (j, chain) in a.chains.iter().enumerate() {
        assert_eq!(segment_chain(&c, &options, j, &mut |_| {}), chain.lengths);
        assert_eq!(chain.log_joint, log_joint(&c, &chain.lengths, &options));
    }
    let one = segment_text(
        &c,
        &SegmentOptions {
            chains: 1,
            ..options
        },
        &|_, _| {},
    );
    assert_eq!(one.chains[0], a.chains[0]);
    let most = a
        .chains
        .iter()
        .map(|r| r.log_joint)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(a.best().log_joint, most);
    for (l, u) in a.best().lengths.iter().zip(&c.utterances) {
        assert_eq!(l.iter().sum::<usize>(), u.len());
        assert!(l.iter().all(|&k| k >= 1 && k <= options.max_len));
    }
}

#[test]
fn empty_lines_are_counted_and_an_empty_corpus_refused() {
    let c = Corpus::parse(Path::new("c.txt"), "a b\n\n   \nc d e\n").unwrap();
    assert_eq!(c.utterances.len(), 2);
    assert_eq!(c.skipped, vec![2, 3]);
    assert_eq!(c.truth, vec![vec![1, 1], vec![1, 1, 1]]);
    let e = Corpus::parse(Path::new("c.txt"), "\n \n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("c.txt:1") && e.contains("no non-empty line"),
        "{e}"
    );
}

mod session {
    use spcoslam::eval::segmentation::word_scores;
    use spcoslam::lexicon::{
        best_lattice, Chains, OnlineOptions, OnlineSegmenter, Scales, SEARCH_CHAINS,
    };
    use spcoslam::rng::{stream, Channel};
    use spcoslam::sim::simulate;
    use std::sync::Arc;

    use super::common;

    #[test]
    fn an_error_free_session_is_spelled_back_exactly_and_scored_consistently() {
        let scenario = common::office_scenario(
            "seed = 5\nsteps = 15\n[speech]\nerror_rate = 0.0\nalternatives = 0\n",
        );
        let session = simulate(&scenario, &|_, _, _| {}).unwrap();
        let lattices: Vec<_> = session
            .observations
            .iter()
            .filter_map(|o| o.teaching.as_ref())
            .map(|t| Arc::new(t.lattice.clone()))
            .collect();
        let truths = &session.truth.utterances;
        let run = || {
            let mut s = OnlineSegmenter::new(OnlineOptions::syllables());
            for (t, l) in lattices.iter().enumerate() {
                let recognized = best_lattice(s.model(), l, Scales::default()).words.concat();
                assert_eq!(
                    recognized,
                    l.best_path()
                        .iter()
                        .map(|s| u32::from(s.0))
                        .collect::<Vec<_>>()
                );
                s.observe(l.clone(), &mut stream(3, Channel::Lexicon, t as u64));
            }
            s
        };
        let (a, b) = (run(), run());
        assert_eq!(a.segmentations(), b.segmentations());
        let predicted: Vec<_> = (0..lattices.len()).map(|t| a.words(t)).collect();
        for (words, truth) in predicted.iter().zip(truths) {
            let truth: Vec<u32> = truth
                .spoken
                .syllables
                .iter()
                .map(|s| u32::from(s.0))
                .collect();
            assert_eq!(words.concat(), truth);
        }
        let model = a.model();
        let s = word_scores(15, &predicted, truths, &|w| model.known(w).is_some());
        assert_eq!(s.words, predicted.iter().map(Vec::len).sum::<usize>());
        assert_eq!(
            s.morphemes,
            truths
                .iter()
                .map(|t| t.spoken.morphemes.len())
                .sum::<usize>()
        );
        assert!(s.names_found <= s.names_taught && s.names_taught <= 9);
        // Every predicted word spells a discovered type.
        assert!(predicted.iter().flatten().all(|w| model.known(w).is_some()));
    }

    /// The default session (50 steps, syllable error rate 0.25) searched as
    /// `segment --session` does: the most probable of 16 chains finds whole names.
    /// Measured over seeds 1–8 (4 sweeps per step): 8 or 9 names; words −1 % to +16 % of
    /// the phrase segmentation; this is seed 4 (8 names, +7 %; +28 % with 2 sweeps),
    /// held to the goal (8 names, within 20 %).
    #[test]
    fn the_most_probable_chain_discovers_most_names() {
        let scenario = spcoslam::sim::Scenario::embedded_default().unwrap();
        let session = simulate(&scenario, &|_, _, _| {}).unwrap();
        let mut chains = Chains::new(OnlineOptions::session_search(), SEARCH_CHAINS, 4);
        for o in &session.observations {
            if let Some(t) = &o.teaching {
                chains.observe(Arc::new(t.lattice.clone()));
            }
        }
        let best = &chains.chains()[chains.best().0];
        let truths = &session.truth.utterances;
        let predicted: Vec<_> = (0..truths.len()).map(|t| best.words(t)).collect();
        let model = best.model();
        let s = word_scores(truths.len(), &predicted, truths, &|w| {
            model.known(w).is_some()
        });
        assert_eq!(s.names_taught, 9);
        assert!(s.names_found >= 8, "{} names", s.names_found);
        let ratio = s.words as f64 / s.phrase_words as f64;
        assert!(
            (0.8..=1.2).contains(&ratio),
            "{} words, phrases {}",
            s.words,
            s.phrase_words
        );
    }

    #[test]
    fn segment_session_writes_one_row_per_step() {
        let dir = tempfile::tempdir().unwrap();
        let scenario = common::office_scenario_file(dir.path(), "s.toml", "seed = 4\nsteps = 8\n");
        let session = dir.path().join("session");
        common::ok(
            common::bin()
                .args(["simulate", "--quiet", "--scenario"])
                .arg(&scenario)
                .arg("--out")
                .arg(&session),
        );
        let csv = dir.path().join("words.csv");
        common::ok(
            common::bin()
                .args(["segment", "--session"])
                .arg(&session)
                .arg("--out")
                .arg(&csv),
        );
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows.len(), 9);
        assert!(rows[0].starts_with("step,words,morphemes"));
        for (k, row) in rows[1..].iter().enumerate() {
            let fields: Vec<&str> = row.split(',').collect();
            assert_eq!(fields[0], (k + 1).to_string());
            assert!(fields.iter().all(|f| f.parse::<f64>().is_ok()), "{row}");
            // The reported chain, one of the default 16, and its log joint.
            let chain: usize = fields[12].parse().unwrap();
            assert!((1..=16).contains(&chain), "{row}");
            assert!(fields[13].parse::<f64>().unwrap() < 0.0, "{row}");
        }
    }
}
