//! Issue 26 (real recognizer lattices): `segment --lattices DIR` reads lattices as Julius
//! and the authors' tools write them — OpenFst text in UTF-8, Shift-JIS or EUC-JP, kana
//! word labels, silences, costs or log-likelihoods — and segments them online. The
//! fixtures in `tests/fixtures/lattices` hold one hand-written set of six utterances in
//! three encodings and both weight conventions.

mod common;

use common::{bin, refused};
use spcoslam::experiment::{segment_lattices, Quiet, SegmentSessionParams};
use spcoslam::lexicon::OnlineOptions;
use spcoslam::speech::{read_lattice, Encoding, LatticeFormat, Weights};
use std::path::Path;

const FIXTURES: &str = "tests/fixtures/lattices";

fn format(encoding: Option<Encoding>, weights: Weights) -> LatticeFormat {
    LatticeFormat { encoding, weights }
}

fn params() -> SegmentSessionParams {
    SegmentSessionParams {
        options: OnlineOptions::session_search(),
        chains: 4,
        seed: 1,
        no_lm_update: false,
    }
}

#[test]
fn the_same_utterances_in_three_encodings_and_two_weight_conventions_read_and_segment_alike() {
    let sets = [
        ("utf8-cost", Encoding::Utf8, Weights::Cost),
        ("sjis-loglik", Encoding::ShiftJis, Weights::LogLik),
        ("eucjp-cost", Encoding::EucJp, Weights::Cost),
    ];
    let dir = |name: &str| Path::new(FIXTURES).join(name);
    for (name, encoding, weights) in sets {
        for k in 1..=6 {
            let file = format!("{k:02}.fst");
            let (want, _) =
                read_lattice(&dir("utf8-cost").join(&file), &format(None, Weights::Cost)).unwrap();
            let (given, _) =
                read_lattice(&dir(name).join(&file), &format(Some(encoding), weights)).unwrap();
            let (detected, found) =
                read_lattice(&dir(name).join(&file), &format(None, weights)).unwrap();
            assert_eq!(given, want, "{name}/{file}");
            assert_eq!((detected, found), (want, encoding), "{name}/{file}");
        }
    }
    let segmented: Vec<Vec<Vec<String>>> = sets
        .iter()
        .map(|(name, _, weights)| {
            let s =
                segment_lattices(&dir(name), &format(None, *weights), &params(), &Quiet).unwrap();
            assert_eq!(s.files.len(), 6);
            (0..6).map(|t| s.words(t)).collect()
        })
        .collect();
    assert_eq!(segmented[0], segmented[1]);
    assert_eq!(segmented[0], segmented[2]);
    // Silences leave no word, and the two names said three and three times are found.
    let s = segment_lattices(
        &dir("utf8-cost"),
        &format(None, Weights::Cost),
        &params(),
        &Quiet,
    )
    .unwrap();
    let lexicon: Vec<String> = s.lexicon().into_iter().map(|(w, _)| w).collect();
    assert!(lexicon.contains(&"kyuukeijo".to_string()), "{lexicon:?}");
    assert!(
        lexicon.iter().any(|w| w.starts_with("toire")),
        "{lexicon:?}"
    );
    assert!(lexicon.iter().all(|w| !w.contains('<')), "{lexicon:?}");
}

#[test]
fn the_cli_prints_the_segmentations_and_names_a_malformed_file_by_line() {
    let cwd = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = bin()
        .current_dir(cwd)
        .args([
            "segment",
            "--chains",
            "4",
            "--weights",
            "loglik",
            "--lattices",
        ])
        .arg(Path::new(FIXTURES).join("sjis-loglik"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("   1 01.fst: "), "{err}");
    assert!(err.contains("6 utterances (shift-jis)"), "{err}");
    assert!(
        err.contains("lexicon (word count, most frequent first): "),
        "{err}"
    );
    let fixtures = cwd.join(FIXTURES);
    refused(
        "segment --lattices malformed",
        &fixtures,
        "malformed/01.fst:4: osym: `0.3` differs from isym",
    );
    // Log-likelihoods read as costs are refused with the way out.
    refused(
        "segment --lattices sjis-loglik",
        &fixtures,
        "sjis-loglik/01.fst:2: cost: `-0.2` is negative, a probability above 1 (log-likelihoods? read them as such: --weights loglik)",
    );
    refused(
        "segment --lattices utf8-cost --encoding euc-jp",
        &fixtures,
        "utf8-cost/01.fst:2: encoding: not valid euc-jp",
    );
    refused(
        "segment --lattices .",
        &fixtures.join("utf8-cost/.."),
        "no lattice files (*.fst)",
    );
}
