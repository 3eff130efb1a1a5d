//! The harness the integration tests share: the binary, temporary work directories and
//! small scenarios on the shipped office world. Each test file compiles this module on
//! its own and uses part of it, so the rest is unused there.
#![allow(dead_code)]

use spcoslam::sim::Scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `spcoslam` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spcoslam"))
}

/// Runs `cmd`, asserts that it succeeded (showing its stderr if not); its stdout.
pub fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs the binary with `args` (split at whitespace) in `cwd`: whether it succeeded, and
/// its stderr.
pub fn spcoslam(args: &str, cwd: &Path) -> (bool, String) {
    let out = bin()
        .args(args.split_whitespace())
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the binary with `args` in `cwd` and asserts that it fails, without panicking,
/// with an error containing `needle`: the error.
pub fn refused(args: &str, cwd: &Path, needle: &str) -> String {
    let (ok, err) = spcoslam(args, cwd);
    assert!(
        !ok && !err.contains("panicked") && err.contains(needle),
        "{args}: {err}"
    );
    err
}

/// A temporary directory holding `files` (name, text).
pub fn workdir(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

/// Writes `dir/name` as a scenario on the shipped office world with `keys` (TOML, after
/// `world = …`); its path.
pub fn office_scenario_file(dir: &Path, name: &str, keys: &str) -> PathBuf {
    let world = std::fs::canonicalize("worlds/office.toml").unwrap();
    let path = dir.join(name);
    std::fs::write(&path, format!("world = \"{}\"\n{keys}", world.display())).unwrap();
    path
}

/// A scenario on the shipped office world with `keys`, loaded.
pub fn office_scenario(keys: &str) -> Scenario {
    let tmp = tempfile::tempdir().unwrap();
    Scenario::load(&office_scenario_file(tmp.path(), "scenario.toml", keys)).unwrap()
}

/// Whether `end` lies in the teaching positions, up to step `step` and grown by 0.5 m, of
/// a place named `name`: the PRR rule, computed here from the session's truth.
pub fn stops_in_a_place_named(
    truth: &spcoslam::session::GroundTruth,
    name: &str,
    [x, y]: [f64; 2],
    step: usize,
) -> bool {
    truth.queries.iter().filter(|u| u.name == name).any(|u| {
        let at: Vec<_> = truth
            .events
            .iter()
            .filter(|e| e.place == u.place && e.step <= step)
            .collect();
        let lo_x = at.iter().map(|e| e.pose.x).fold(f64::INFINITY, f64::min);
        let hi_x = at
            .iter()
            .map(|e| e.pose.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let lo_y = at.iter().map(|e| e.pose.y).fold(f64::INFINITY, f64::min);
        let hi_y = at
            .iter()
            .map(|e| e.pose.y)
            .fold(f64::NEG_INFINITY, f64::max);
        !at.is_empty() && x >= lo_x - 0.5 && x <= hi_x + 0.5 && y >= lo_y - 0.5 && y <= hi_y + 0.5
    })
}

/// `run --method METHODS --particles 3 --keep-session` of a `steps`-step office scenario
/// (seed 3) into `dir/run`; that run directory.
pub fn kept_run(dir: &Path, methods: &str, steps: usize) -> PathBuf {
    kept_run_of(dir, methods, &format!("seed = 3\nsteps = {steps}\n"))
}

/// [`kept_run`] of the office scenario with `keys`.
pub fn kept_run_of(dir: &Path, methods: &str, keys: &str) -> PathBuf {
    let scenario = office_scenario_file(dir, "kept.toml", keys);
    let run = dir.join("run");
    ok(bin()
        .args(["run", "--method", methods, "--particles", "3", "--quiet"])
        .arg("--keep-session")
        .arg("--scenario")
        .arg(&scenario)
        .arg("--out")
        .arg(&run));
    run
}

/// Every file and directory under `dir`, at any depth.
pub fn entries_under(dir: &Path) -> Vec<PathBuf> {
    let mut entries = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            entries.extend(entries_under(&path));
        }
        entries.push(path);
    }
    entries
}

/// Waits until `ready` holds while `child` runs (failing with `ended` if it stops
/// first; no time limit: a child that never gets ready ends, and fails here), then
/// stops it with SIGINT, as Ctrl-C would: its exit status code.
#[cfg(unix)]
pub fn interrupt_when(
    child: &mut std::process::Child,
    ready: impl Fn() -> bool,
    ended: &str,
) -> Option<i32> {
    while !ready() {
        assert!(child.try_wait().unwrap().is_none(), "{ended}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait().unwrap().code()
}
