//! Issue 27: every reader, fed mutations of the files the project ships or writes, gives
//! a value or an error — never a panic. The mutations (proptest, on stable Rust: byte
//! edits, deleted and repeated runs, numbers replaced by extremes, truncations) start
//! from a corpus of real files: the shipped worlds and scenarios, the lattice fixtures, a
//! CARMEN log's head, and a session, model and labels file written here. Each reader
//! runs `FUZZ_CASES` cases (default 64 here; a long run by hand:
//! `FUZZ_CASES=100000 FUZZ_SEED=7 cargo test --release --test fuzz -- --nocapture`),
//! drawn from the stream of `FUZZ_SEED` (default 0, so CI runs the same cases each
//! time). A failing case is shrunk by proptest and printed.

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use spcoslam::config::SourceFile;
use spcoslam::sim::{Scenario, World};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Numbers a hostile file might hold.
const EXTREMES: [&str; 12] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999",
    "-0",
    "0.000000001",
];

/// One edit of a file's bytes, at a position given as a fraction of its length.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the byte there.
    Byte(f64, u8),
    /// Delete up to this many bytes from there.
    Delete(f64, usize),
    /// Insert a copy of the run of this many bytes from there, after it.
    Repeat(f64, usize),
    /// Replace the number there (the digits around the position) with an extreme.
    Number(f64, usize),
    /// Cut the file there.
    Truncate(f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0.0..1.0f64;
    prop_oneof![
        (at.clone(), any::<u8>()).prop_map(|(a, b)| Edit::Byte(a, b)),
        (at.clone(), 1..64usize).prop_map(|(a, n)| Edit::Delete(a, n)),
        (at.clone(), 1..256usize).prop_map(|(a, n)| Edit::Repeat(a, n)),
        (at.clone(), 0..EXTREMES.len()).prop_map(|(a, k)| Edit::Number(a, k)),
        at.prop_map(Edit::Truncate),
    ]
}

/// A seed file (by index into the corpus) and the edits made to it.
fn mutation(seeds: usize) -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (0..seeds, prop::collection::vec(edit(), 1..6))
}

/// `bytes` with `edits` made, in order.
fn mutated(bytes: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for e in edits {
        let at = |f: f64| ((f * b.len() as f64) as usize).min(b.len());
        match *e {
            Edit::Byte(f, x) if !b.is_empty() => {
                let i = at(f).min(b.len() - 1);
                b[i] = x;
            }
            Edit::Byte(..) => {}
            Edit::Delete(f, n) => {
                let i = at(f);
                b.drain(i..(i + n).min(b.len()));
            }
            Edit::Repeat(f, n) => {
                let i = at(f);
                let run = b[i..(i + n).min(b.len())].to_vec();
                b.splice(i..i, run);
            }
            Edit::Number(f, k) => {
                let i = at(f);
                let digit = |c: &u8| c.is_ascii_digit() || *c == b'.' || *c == b'-';
                let start = b[..i].iter().rposition(|c| !digit(c)).map_or(0, |p| p + 1);
                let end = b[i..]
                    .iter()
                    .position(|c| !digit(c))
                    .map_or(b.len(), |p| i + p);
                b.splice(start..end, EXTREMES[k].bytes());
            }
            Edit::Truncate(f) => b.truncate(at(f)),
        }
    }
    b
}

/// Cases per reader.
fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

/// Runs `read` on `cases()` mutations of `corpus`; a panic fails the test with the
/// shrunk case. `read` says whether it accepted the file; how many were is printed
/// (`--nocapture`), to show how deep the mutations reach.
fn fuzz(reader: &str, corpus: &[(String, Vec<u8>)], read: impl Fn(usize, &[u8]) -> bool) {
    assert!(!corpus.is_empty(), "an empty corpus");
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    };
    // A fixed stream, so that CI runs the same cases each time; `FUZZ_SEED` picks another.
    let seed: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &bytes);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let (tried, accepted) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let result = runner.run(&mutation(corpus.len()), |(k, edits)| {
        tried.fetch_add(1, Ordering::Relaxed);
        if read(k, &mutated(&corpus[k].1, &edits)) {
            accepted.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (tried, accepted) = (tried.into_inner(), accepted.into_inner());
    eprintln!("{reader}: {accepted} of {tried} mutated files accepted");
}

/// The files of `dir` whose names end with `suffix`, as a corpus.
fn files(dir: &Path, suffix: &str) -> Vec<(String, Vec<u8>)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect();
    paths.sort();
    let named = |p: PathBuf| (p.display().to_string(), std::fs::read(&p).unwrap());
    paths.into_iter().map(named).collect()
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn world_files() {
    let corpus = files(&repo("worlds"), ".toml");
    fuzz("worlds", &corpus, |k, bytes| {
        World::from_source(&SourceFile::from_text(&corpus[k].0, text(bytes))).is_ok()
    });
}

#[test]
fn scenario_files() {
    let corpus = files(&repo("scenarios"), ".toml");
    let worlds = repo("scenarios");
    fuzz("scenarios", &corpus, |k, bytes| {
        let scenario = SourceFile::from_text(&corpus[k].0, text(bytes));
        // The world the shipped file names, unchanged (the world's own fuzzing is above).
        let named = std::str::from_utf8(&corpus[k].1)
            .ok()
            .and_then(|t| t.lines().find(|l| l.starts_with("world")))
            .and_then(|l| l.split('"').nth(1))
            .unwrap_or("../worlds/office.toml");
        let world = SourceFile::read(&worlds.join(named)).unwrap();
        Scenario::from_sources(scenario, world).is_ok()
    });
}

#[test]
fn lattice_files() {
    use spcoslam::speech::{parse_lattice, LatticeFormat, Weights};
    let mut corpus = Vec::new();
    for dir in ["utf8-cost", "sjis-loglik", "eucjp-cost", "malformed"] {
        corpus.extend(files(&repo("tests/fixtures/lattices").join(dir), ".fst"));
    }
    corpus.extend(files(&session().join("lattices"), ".fst"));
    fuzz("lattices", &corpus, |k, bytes| {
        let path = Path::new(&corpus[k].0);
        let mut read = 0;
        for weights in [Weights::Cost, Weights::LogLik] {
            let format = LatticeFormat {
                encoding: None,
                weights,
            };
            read += usize::from(parse_lattice(path, bytes, &format).is_ok());
        }
        read += usize::from(spcoslam::speech::parse_fst_text(path, &text(bytes)).is_ok());
        read > 0
    });
}

/// The first `lines` lines of the file at `path`, as a corpus entry named by its
/// extension.
fn head(path: &Path, lines: usize) -> (String, Vec<u8>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head = text
        .lines()
        .take(lines)
        .flat_map(|l| format!("{l}\n").into_bytes());
    let name = format!("head.{}", path.extension().unwrap().to_string_lossy());
    (name, head.collect())
}

#[test]
fn carmen_logs_tum_trajectories_and_relations() {
    // Short heads (a few kilobytes, as fuzzers prefer): a mutation then lands in the
    // structure of a line more often than in one more run of ranges.
    let shared = |file: &str| repo("../shared/data").join(file);
    let corpus = vec![
        head(&shared("mit-csail/mit-csail.clf"), 8),
        head(&shared("mit-killian/mit-killian.clf"), 6),
        head(&shared("mit-csail/mit-csail.relations"), 40),
        head(&session().join("truth/poses.tum"), 40),
    ];
    fuzz(
        "CARMEN logs, TUM trajectories, relations",
        &corpus,
        |k, bytes| {
            let (path, t) = (Path::new(&corpus[k].0), text(bytes));
            let log = spcoslam::io::carmen::parse_log(path, &t).is_ok();
            let tum = spcoslam::io::tum::parse_trajectory(path, &t).is_ok();
            let relations = spcoslam::eval::relations::parse_relations(path, &t).is_ok();
            log || tum || relations
        },
    );
}

/// A small session written once for the session, model and labels readers: 6 steps of
/// the office seen by a 36-beam lidar at 2 Hz (small files, so that a case costs
/// little), learned by (A) with 3 particles (model.json, labels.json).
fn session() -> &'static Path {
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, run) = RUN.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let keys = "seed = 3\nsteps = 6\n[lidar]\nbeams = 36\nrate_hz = 2.0\n";
        let run = common::kept_run_of(tmp.path(), "A", keys);
        (tmp, run)
    });
    // `kept_run` writes the session into the run.
    static SESSION: OnceLock<PathBuf> = OnceLock::new();
    SESSION.get_or_init(|| run.join("session"))
}

#[test]
fn session_directories() {
    let dir = session();
    let names = [
        "session.json",
        "observations.jsonl",
        "scans.npy",
        "odometry.npy",
        "truth/poses.tum",
        "truth/teaching.jsonl",
        "truth/utterances.jsonl",
        "truth/queries.jsonl",
        "lattices/step-1.fst",
    ];
    let corpus: Vec<(String, Vec<u8>)> = names
        .iter()
        .filter_map(|n| Some((n.to_string(), std::fs::read(dir.join(n)).ok()?)))
        .collect();
    assert!(corpus.len() >= 8, "the session's files: {corpus:?}");
    // One copy of the session, each case's file written into it and put back after; in
    // memory (tmpfs) where the machine has it, since a case is mostly file system calls.
    let shm = Path::new("/dev/shm");
    let copy = if shm.is_dir() {
        tempfile::tempdir_in(shm)
    } else {
        tempfile::tempdir()
    };
    let copy = copy.unwrap();
    copy_dir(dir, copy.path());
    fuzz("sessions", &corpus, |k, bytes| {
        let (name, original) = &corpus[k];
        let path = copy.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let read = spcoslam::session::load_session(copy.path()).is_ok();
        std::fs::write(&path, original).unwrap();
        read
    });
}

fn copy_dir(from: &Path, to: &Path) {
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            std::fs::create_dir_all(&target).unwrap();
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

#[test]
fn model_and_labels_files() {
    let run = session().parent().unwrap();
    let session = spcoslam::session::load_session(&run.join("session")).unwrap();
    let corpus = vec![
        (
            "model.json".to_string(),
            std::fs::read(run.join("A/model.json")).unwrap(),
        ),
        (
            "labels.json".to_string(),
            std::fs::read(run.join("A/labels.json")).unwrap(),
        ),
    ];
    fuzz("model.json, labels.json", &corpus, |k, bytes| {
        let (path, t) = (Path::new(&corpus[k].0), text(bytes));
        let model = spcoslam::report::parse_model(path, &t);
        if let Ok(model) = &model {
            // A model that reads must also answer and score.
            let _ = spcoslam::experiment::score_model(&session, model, path, None);
        }
        let labels = spcoslam::eval::labels::parse_labels(path, &t, &session);
        model.is_ok() || labels.is_ok()
    });
}

#[test]
#[should_panic(expected = "length changed")]
fn the_harness_reports_a_reader_that_panics() {
    let corpus = vec![("x".to_string(), b"steps = 12\nname = \"a\"\n".to_vec())];
    fuzz("harness", &corpus, |_, bytes| {
        assert!(bytes.len() == corpus[0].1.len(), "length changed");
        true
    });
}
