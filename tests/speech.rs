//! Issue 3: the speech channel — calibration, lattice invariants, N-best, syllabary,
//! determinism.

mod common;
use spcoslam::math::log_sum_exp;
use spcoslam::rng::{stream, Channel};
use spcoslam::speech::{
    edit_distance, hear, parse_romaji, ChannelConfig, Lattice, Phrase, Syllable, DEFAULT_PHRASES,
    TABLE,
};
use spcoslam::speech::{parse_kana, to_kana, to_romaji};

const NAMES: [&str; 9] = [
    "ikidomari",
    "kyouiNkeNkyuushitsu",
    "kaigishitsu",
    "kyuukeijo",
    "jimushitsu",
    "daidokoro",
    "jiqkeNshitsu",
    "toire",
    "robii",
];

/// 1000 utterances: (truth, lattice) for the default phrases and the office names.
fn utterances(config: &ChannelConfig, seed: u64) -> Vec<(Vec<Syllable>, Lattice)> {
    let phrases: Vec<Phrase> = DEFAULT_PHRASES
        .iter()
        .map(|t| Phrase::parse(t).unwrap())
        .collect();
    (0..1000u64)
        .map(|k| {
            let name = parse_romaji(NAMES[k as usize % NAMES.len()]).unwrap();
            let truth = phrases[k as usize % phrases.len()].say(&name).syllables;
            let lattice = hear(&truth, config, &mut stream(seed, Channel::Speech, k)).unwrap();
            (truth, lattice)
        })
        .collect()
}

#[test]
fn one_best_error_rate_matches_the_configured_rate() {
    for rate in [0.1, 0.25, 0.4] {
        let config = ChannelConfig {
            error_rate: rate,
            ..ChannelConfig::default()
        };
        let all = utterances(&config, 17);
        let (edits, len) = all.iter().fold((0, 0), |(e, n), (truth, l)| {
            (e + edit_distance(&l.best_path(), truth), n + truth.len())
        });
        let ser = edits as f64 / len as f64;
        let oracle =
            all.iter().map(|(t, l)| l.oracle_distance(t)).sum::<usize>() as f64 / len as f64;
        eprintln!("rate {rate}: 1-best SER {ser:.4}, oracle {oracle:.4}");
        assert!(
            (ser - rate).abs() <= 0.03,
            "configured {rate}, measured {ser}"
        );
        assert!(
            oracle < ser,
            "the lattice should hold better paths than its best"
        );
        let with_truth = all
            .iter()
            .filter(|(t, l)| l.oracle_distance(t) == 0)
            .count();
        assert!(
            with_truth > 0 && with_truth < all.len(),
            "the true path is present only some of the time"
        );
    }
}

#[test]
fn lattices_are_acyclic_trim_and_normalized() {
    for (_, l) in utterances(&ChannelConfig::default(), 3).iter().take(200) {
        let alpha = l.forward();
        let beta = l.backward();
        let mut out = vec![f64::NEG_INFINITY; l.nodes()];
        for a in l.arcs() {
            assert!(a.from < a.to, "arcs go forward in the node numbering");
            // Every arc lies on a start-to-final path.
            assert!(alpha[a.from].is_finite() && beta[a.to].is_finite());
            out[a.from] = log_sum_exp(out[a.from], a.log_prob);
            assert!(a.log_prob <= 1e-12);
        }
        for (node, &o) in out.iter().enumerate().take(l.nodes() - 1) {
            assert!(
                o.abs() < 1e-9,
                "node {node}: outgoing probabilities sum to {}",
                o.exp()
            );
        }
        assert!(l.total_log_prob().abs() < 1e-9);
    }
}

#[test]
fn n_best_paths_are_distinct_sorted_and_start_with_the_best() {
    for (_, l) in utterances(&ChannelConfig::default(), 5).iter().take(100) {
        let nb = l.n_best(8);
        assert!(!nb.is_empty());
        assert_eq!(nb[0].0, l.best_path());
        for (i, (a, sa)) in nb.iter().enumerate() {
            for (b, sb) in &nb[i + 1..] {
                assert_ne!(a, b);
                assert!(sa >= sb);
            }
        }
        // No path outside the list scores above its last entry: each listed path's score
        // is a real path score, and the summed probability cannot exceed 1.
        let mass = nb
            .iter()
            .fold(f64::NEG_INFINITY, |m, (_, s)| log_sum_exp(m, *s));
        assert!(mass <= 1e-9);
    }
}

#[test]
fn same_seed_same_lattices() {
    let a = utterances(&ChannelConfig::default(), 9);
    let b = utterances(&ChannelConfig::default(), 9);
    let c = utterances(&ChannelConfig::default(), 10);
    assert!(a == b);
    assert!(a != c);
}

#[test]
fn romaji_and_kana_round_trip_for_all_115_syllables() {
    assert_eq!(TABLE.len(), 115);
    for s in Syllable::all() {
        let r = to_romaji(&[s]);
        let k = to_kana(&[s]);
        assert_eq!(parse_romaji(&r).unwrap(), vec![s]);
        assert_eq!(parse_kana(&k).unwrap(), vec![s]);
    }
}

#[test]
fn syllable_table_matches_the_julius_dictionary() {
    // The shared data sits beside the checkout in development and CI: missing, it fails.
    let path = std::path::Path::new("../shared/data/julius-syllables/syllables_115.tsv");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows: Vec<(String, String)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (kana, phonemes) = l.split_once('\t').unwrap();
            (kana.to_string(), phonemes.replace(' ', ""))
        })
        .collect();
    assert_eq!(rows.len(), 115);
    for ((kana, romaji), (k, r)) in rows.iter().zip(TABLE) {
        assert_eq!((kana.as_str(), romaji.as_str()), (k, r));
    }
}

#[test]
fn every_test_utterance_spells_its_name_without_errors_and_fewer_do_with_them() {
    use spcoslam::eval::place_recognition::names_heard_in_queries;
    let heard = |keys: &str| {
        let scenario = common::office_scenario(&format!("seed = 3\nsteps = 10\n{keys}"));
        names_heard_in_queries(&spcoslam::sim::simulate(&scenario, &|_, _, _| {}).unwrap())
    };
    let (clean, queries) = heard("[speech]\nerror_rate = 0.0\n");
    assert_eq!((clean, queries), (10, 10));
    // With errors and no detours spelling the truth back, some names are not in their
    // lattice at all.
    let (noisy, _) = heard("[speech]\nerror_rate = 0.5\nrecovery = 0.0\n");
    assert!(noisy < queries, "{noisy} of {queries}");
}

#[test]
fn the_default_sessions_names_and_those_their_lattices_outvote() {
    use spcoslam::eval::name_evidence::name_evidence;
    use spcoslam::sim::{simulate, Scenario};
    let evidence = |seed| {
        let mut scenario = Scenario::embedded("scenarios/office.toml").unwrap();
        scenario.seed = seed;
        name_evidence(&simulate(&scenario, &|_: &str, _: usize, _: usize| {}).unwrap())
    };
    let names = evidence(2017);
    assert_eq!(names.len(), 9);
    assert_eq!(names.iter().map(|n| n.lattices).sum::<usize>(), 50);
    let mut dead_ends = names
        .iter()
        .find(|n| n.name == "ikidomari")
        .unwrap()
        .places
        .clone();
    dead_ends.sort();
    assert_eq!(dead_ends, ["dead-end-east", "dead-end-west"]);
    assert!(names
        .iter()
        .all(|n| n.spelled <= n.lattices && !n.outvoted()));
    // Seed 2019: three names misheard alike more often than heard right, as a script
    // reading the session's files found independently (docs/experiments.md, "Names the
    // lattices outvote").
    let outvoted: Vec<(String, usize, String, usize)> = evidence(2019)
        .into_iter()
        .filter(|n| n.outvoted())
        .map(|n| {
            let (rival, count) = n.rival.unwrap();
            (n.name, n.spelled, rival, count)
        })
        .collect();
    let expected = [
        ("jiqkeNshitsu", 2, "chiqkeNshitsu", 3),
        ("kyuukeijo", 2, "kyuukeejo", 3),
        ("robii", 2, "robie", 3),
    ];
    let expected: Vec<(String, usize, String, usize)> = expected
        .iter()
        .map(|&(n, s, r, c)| (n.to_string(), s, r.to_string(), c))
        .collect();
    let mut outvoted = outvoted;
    outvoted.sort();
    assert_eq!(outvoted, expected);
}
