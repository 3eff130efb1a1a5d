//! Issue 2: malformed or inconsistent worlds and scenarios give errors naming file, line,
//! column and field — never a panic.

mod common;

use common::{bin, refused, spcoslam, workdir};
use spcoslam::io::npy;
use spcoslam::sim::Scenario;

const WORLD: &str = r#"name = "tiny"
[bounds]
min = [0.0, 0.0]
max = [10.0, 6.0]
[[walls]]
from = [5.0, 0.0]
to = [5.0, 4.0]
[[places]]
id = "a"
name = "koko"
category = "room"
center = [2.0, 3.0]
size = [1.0, 1.0]
[[places]]
id = "b"
name = "soko"
category = "room"
center = [8.0, 3.0]
size = [1.0, 1.0]
"#;

const SCENARIO: &str = "world = \"world.toml\"\nseed = 1\nsteps = 4\n";

/// Writes the world and scenario into a fresh directory and loads the scenario.
fn load(world: &str, scenario: &str) -> Result<Scenario, String> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("world.toml"), world).unwrap();
    std::fs::write(dir.path().join("scenario.toml"), scenario).unwrap();
    Scenario::load(&dir.path().join("scenario.toml")).map_err(|e| {
        // Paths are temporary: keep the file name only.
        e.to_string()
            .replace(&format!("{}/", dir.path().display()), "")
    })
}

fn expect_error(world: &str, scenario: &str, prefix: &str, needle: &str) {
    let Err(err) = load(world, scenario) else {
        panic!("the input should be rejected with `{prefix}`")
    };
    assert!(
        err.starts_with(prefix),
        "error `{err}` should start with `{prefix}`"
    );
    assert!(
        err.contains(needle),
        "error `{err}` should mention `{needle}`"
    );
}

#[test]
fn the_valid_base_case_loads() {
    let s = load(WORLD, SCENARIO).unwrap();
    assert_eq!(s.world.places.len(), 2);
    assert_eq!(s.steps, 4);
}

#[test]
fn unknown_keys_are_named_with_their_position() {
    let world = WORLD.replace(
        "category = \"room\"\ncenter = [8.0",
        "colour = \"red\"\ncategory = \"room\"\ncenter = [8.0",
    );
    expect_error(
        &world,
        SCENARIO,
        "world.toml:17:1: places[1].colour:",
        "unknown field `colour`",
    );
    let scenario = format!("{SCENARIO}[lidar]\nbeam = 3\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:5:1: lidar.beam:",
        "unknown field `beam`",
    );
}

#[test]
fn speech_settings_are_checked() {
    assert!(load(WORLD, &format!("{SCENARIO}[speech]\nerror_rate = 0.1\n")).is_ok());
    let cases = [
        (
            "[speech]\nerror = 0.25\n",
            "scenario.toml:5:1: speech.error:",
            "unknown field",
        ),
        (
            "[speech]\nerror_rate = 1.0\n",
            "scenario.toml:5:14: speech.error_rate:",
            "[0, 1)",
        ),
        (
            "[speech]\nerror_rate = -0.1\n",
            "scenario.toml:5:14: speech.error_rate:",
            "[0, 1)",
        ),
        (
            "[speech]\nrecovery = 2.0\n",
            "scenario.toml:5:12: speech.recovery:",
            "[0, 1]",
        ),
        (
            "[speech]\nphrases = []\n",
            "scenario.toml:5:11: speech.phrases:",
            "at least one",
        ),
        (
            "[speech]\nphrases = [\"koko|wa|{name}\", \"koko|xa|{name}\"]\n",
            "scenario.toml:5:30: speech.phrases[1]:",
            "morpheme 2 of `koko|xa|{name}`: `xa`: no syllable at `xa` (character 1)",
        ),
        (
            "[speech]\nphrases = [\"koko|desu\"]\n",
            "scenario.toml:5:12: speech.phrases[0]:",
            "{name}",
        ),
    ];
    for (table, prefix, needle) in cases {
        expect_error(WORLD, &format!("{SCENARIO}{table}"), prefix, needle);
    }
}

#[test]
fn names_must_be_syllables() {
    let world = WORLD.replace("name = \"soko\"", "name = \"sokx\"");
    expect_error(
        &world,
        SCENARIO,
        "world.toml:16:8: places[1].name:",
        "no syllable at `kx` (character 3)",
    );
    let scenario = format!("{SCENARIO}[[rename]]\nstep = 2\nplace = \"a\"\nname = \"kyuukeijx\"\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:7:8: rename[0].name:",
        "no syllable at `jx`",
    );
}

#[test]
fn syntax_errors_and_wrong_types_point_into_the_file() {
    expect_error(
        WORLD,
        "world = \"world.toml\"\nseed = \n",
        "scenario.toml:2:",
        "",
    );
    expect_error(
        WORLD,
        "world = \"world.toml\"\nseed = \"one\"\n",
        "scenario.toml:2:8: seed:",
        "",
    );
}

#[test]
fn unknown_place_ids_are_rejected() {
    let scenario = format!("{SCENARIO}tour = [\"a\", \"c\"]\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:4:14: tour[1]:",
        "unknown place id `c`",
    );
    let scenario = format!("{SCENARIO}[[rename]]\nstep = 2\nplace = \"z\"\nname = \"asoko\"\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:6:9: rename[0].place:",
        "unknown place id `z`",
    );
    let scenario = format!("{SCENARIO}[[rename]]\nstep = 9\nplace = \"a\"\nname = \"asoko\"\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:5:8: rename[0].step:",
        "outside 1..=4",
    );
    let rename = "[[rename]]\nstep = 2\nplace = \"a\"\nname = \"asoko\"\n";
    let scenario = format!("{SCENARIO}{rename}{}", rename.replace("asoko", "doko"));
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:8:1: rename[1]:",
        "rename[0] already renames `a` at step 2",
    );
    let scenario = format!("{SCENARIO}[[category]]\nplace = \"c\"\ncategory = \"hall\"\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:5:9: category[0].place:",
        "unknown place id `c`",
    );
    let scenario = format!("{SCENARIO}[[category]]\nplace = \"a\"\ncategory = \" \"\n");
    expect_error(
        WORLD,
        &scenario,
        "scenario.toml:6:12: category[0].category:",
        "must not be empty",
    );
}

#[test]
fn a_scenario_sets_a_places_scene_category() {
    let scenario = format!("{SCENARIO}[[category]]\nplace = \"b\"\ncategory = \"hall\"\n");
    let s = load(WORLD, &scenario).unwrap();
    let categories: Vec<&str> = s.world.places.iter().map(|p| p.category.as_str()).collect();
    assert_eq!(categories, ["room", "hall"]);
}

#[test]
fn walls_and_boxes_outside_the_bounds_or_at_no_angle_are_rejected() {
    let long = WORLD.replace("to = [5.0, 4.0]", "to = [50.0, 4.0]");
    expect_error(
        &long,
        SCENARIO,
        "world.toml:7:6: walls[0].to:",
        "[50.0, 4.0] lies outside the bounds [0.0, 0.0] to [10.0, 6.0]",
    );
    let with_box =
        |keys: &str| WORLD.replace("[[walls]]", &format!("[[boxes]]\n{keys}\n[[walls]]"));
    expect_error(
        &with_box("center = [18.0, 5.5]\nsize = [0.5, 0.5]"),
        SCENARIO,
        "world.toml:6:10: boxes[0].center:",
        "lies outside the bounds",
    );
    expect_error(
        &with_box("center = [8.0, 5.5]\nsize = [0.5, 0.5]\nangle_deg = inf"),
        SCENARIO,
        "world.toml:8:13: boxes[0].angle_deg:",
        "must be a finite number",
    );
}

#[test]
fn inconsistent_places_are_rejected() {
    let overlapping = WORLD.replace("center = [8.0, 3.0]", "center = [2.5, 3.0]");
    expect_error(
        &overlapping,
        SCENARIO,
        "world.toml:14:1: places[1]:",
        "overlaps place `a`",
    );
    let in_wall = WORLD.replace("center = [8.0, 3.0]", "center = [5.0, 3.0]");
    expect_error(
        &in_wall,
        SCENARIO,
        "world.toml:14:1: places[1]:",
        "overlaps a wall",
    );
    let outside = WORLD.replace("center = [8.0, 3.0]", "center = [9.8, 3.0]");
    expect_error(
        &outside,
        SCENARIO,
        "world.toml:14:1: places[1]:",
        "outside the bounds",
    );
    let duplicate = WORLD.replace("id = \"b\"", "id = \"a\"");
    expect_error(
        &duplicate,
        SCENARIO,
        "world.toml:15:6: places[1].id:",
        "duplicate place id",
    );
    let not_romaji = WORLD.replace("name = \"soko\"", "name = \"so ko\"");
    expect_error(
        &not_romaji,
        SCENARIO,
        "world.toml:16:8: places[1].name:",
        "not syllable romaji",
    );
}

#[test]
fn unreachable_places_are_rejected() {
    // Close the gap above the wall: place b is sealed off from the start at place a.
    let sealed = WORLD.replace("to = [5.0, 4.0]", "to = [5.0, 6.0]");
    expect_error(
        &sealed,
        SCENARIO,
        "world.toml:14:1: places[1]:",
        "cannot be reached",
    );
    // A gap narrower than the robot (0.6 m with the default margin) is sealed too.
    let narrow = WORLD.replace("to = [5.0, 4.0]", "to = [5.0, 5.55]");
    expect_error(
        &narrow,
        SCENARIO,
        "world.toml:14:1: places[1]:",
        "cannot be reached",
    );
    // ... while a wide one is fine.
    assert!(load(
        &WORLD.replace("to = [5.0, 4.0]", "to = [5.0, 4.9]"),
        SCENARIO
    )
    .is_ok());
}

#[test]
fn non_positive_counts_and_rates_are_rejected() {
    let cases = [
        (
            "[lidar]\nrate_hz = 0.0\n",
            "scenario.toml:5:11: lidar.rate_hz:",
            "must be in (0, 100]",
        ),
        (
            "[lidar]\nbeams = 0\n",
            "scenario.toml:5:9: lidar.beams:",
            "must be in 1..=4096",
        ),
        (
            "[lidar]\ndropout = 1.0\n",
            "scenario.toml:5:11: lidar.dropout:",
            "[0, 1)",
        ),
        (
            "[lidar]\nfov_deg = 400.0\n",
            "scenario.toml:5:11: lidar.fov_deg:",
            "must be in (0, 360]",
        ),
        (
            "[lidar]\nrange_sigma = -0.1\n",
            "scenario.toml:5:15: lidar.range_sigma:",
            "must be in [0, 1]",
        ),
        (
            "[vision]\ncounts = 0\n",
            "scenario.toml:5:10: vision.counts:",
            "must be in 1..=1000000",
        ),
        (
            "[vision]\nview_concentration = -1.0\n",
            "scenario.toml:5:22: vision.view_concentration:",
            "must be in (0, 1000000]",
        ),
        (
            "[robot]\nradius = -0.2\n",
            "scenario.toml:5:10: robot.radius:",
            "must be in (0, 5]",
        ),
        (
            "[odometry]\nsrr = -1.0\n",
            "scenario.toml:5:7: odometry.srr:",
            "must be in [0, 10]",
        ),
    ];
    for (table, prefix, needle) in cases {
        expect_error(WORLD, &format!("{SCENARIO}{table}"), prefix, needle);
    }
    expect_error(
        WORLD,
        "world = \"world.toml\"\nseed = 1\nsteps = 0\n",
        "scenario.toml:3:9: steps:",
        "must be in 1..=100000",
    );
    let bad_size = WORLD.replace("size = [1.0, 1.0]", "size = [0.0, 1.0]");
    expect_error(
        &bad_size,
        SCENARIO,
        "world.toml:13:8: places[0].size:",
        "must be positive",
    );
    let bad_wall = WORLD.replace("to = [5.0, 4.0]", "to = [5.0, 4.0]\nthickness = 0.0");
    expect_error(
        &bad_wall,
        SCENARIO,
        "world.toml:8:13: walls[0].thickness:",
        "must be positive",
    );
}

#[test]
fn a_missing_world_file_is_named() {
    expect_error(
        WORLD,
        "world = \"nowhere.toml\"\nseed = 1\n",
        "scenario.toml:1:9: world:",
        "nowhere.toml",
    );
}

/// Runs the binary with whitespace-separated `args` in `cwd`: (success, stderr).
/// A temporary directory holding `files` (name, text): where the binary is run.
#[test]
fn the_command_line_reports_errors_without_panicking() {
    let bad = format!("{SCENARIO}[lidar]\nrate_hz = -1.0\n");
    let dir = workdir(&[("world.toml", WORLD), ("scenario.toml", &bad)]);
    let cwd = dir.path();
    let (ok, err) = spcoslam("simulate --scenario scenario.toml --quiet", cwd);
    assert!(!ok);
    assert!(
        err.starts_with("error: ") && err.contains("scenario.toml:5:11: lidar.rate_hz"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    std::fs::write(cwd.join("scenario.toml"), SCENARIO).unwrap();
    std::fs::create_dir(cwd.join("full")).unwrap();
    std::fs::write(cwd.join("full/x"), "keep").unwrap();
    refused(
        "simulate --scenario scenario.toml --out full --quiet",
        cwd,
        "--force",
    );
    let (ok, err) = spcoslam(
        "simulate --scenario scenario.toml --out full --force --quiet",
        cwd,
    );
    assert!(ok, "{err}");
    assert!(cwd.join("full/session.json").exists() && !cwd.join("full/x").exists());
    // An output that is an input, or holds one, is refused even with --force (it
    // would be deleted before the output replaced it).
    refused(
        "learn --session full --out full --force",
        cwd,
        "full: is an input, which writing the output here would destroy",
    );
    assert!(cwd.join("full/session.json").exists());
    refused(
        "simulate --scenario scenario.toml --out . --force --quiet",
        cwd,
        ".: holds the input scenario.toml",
    );
    assert!(cwd.join("world.toml").exists());
    // Nor may an output be an input file, or lie inside an input directory (issue 27:
    // each of these used to destroy its input and exit 0).
    let world = std::fs::read(cwd.join("world.toml")).unwrap();
    for (args, says) in [
        (
            "world render world.toml --png world.toml",
            "world.toml: is an input",
        ),
        (
            "world render world.toml --scenario scenario.toml --png scenario.toml",
            "scenario.toml: is an input",
        ),
        (
            "segment --session full --out full/observations.jsonl",
            "lies inside the input full",
        ),
        (
            "learn --session full --out full/lattices --force",
            "lies inside the input full",
        ),
        (
            "slam --session full --out full/truth --force",
            "lies inside the input full",
        ),
    ] {
        refused(args, cwd, says);
    }
    assert_eq!(std::fs::read(cwd.join("world.toml")).unwrap(), world);
    assert!(cwd.join("full/observations.jsonl").exists());
    assert!(cwd.join("full/truth/poses.tum").exists());
    let lattices = std::fs::read_dir(cwd.join("full/lattices"))
        .unwrap()
        .count();
    assert!(lattices > 0);
    // `run` checks its output directory before it simulates anything.
    let err = refused("run --scenario scenario.toml --out full", cwd, "--force");
    assert!(!err.contains("simulated"), "{err}");

    refused(
        "world render missing.toml --png w.png",
        cwd,
        "missing.toml: cannot read",
    );
    let (ok, err) = spcoslam(
        "world render world.toml --png w.png --scenario scenario.toml",
        cwd,
    );
    assert!(ok, "{err}");
    let png = std::fs::read(cwd.join("w.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // Into a directory not there yet, as --out directories are.
    let (ok, err) = spcoslam("world render world.toml --png pictures/w.png", cwd);
    assert!(ok && cwd.join("pictures/w.png").exists(), "{err}");

    // Counts that must be at least 1 are refused by name before anything runs
    // (`--max-len 0` used to panic in the segmenter).
    std::fs::write(cwd.join("corpus.txt"), "a b\nc\n").unwrap();
    // The remaining writers pointed at their inputs: refused, the inputs as they were.
    for (args, says) in [
        (
            "segment --text corpus.txt --out corpus.txt",
            "corpus.txt: is an input",
        ),
        (
            "sweep --scenario scenario.toml --trials 1 --out .",
            "holds the input",
        ),
        ("merge full --out full", "full: is an input"),
    ] {
        refused(args, cwd, says);
    }
    assert_eq!(std::fs::read(cwd.join("corpus.txt")).unwrap(), b"a b\nc\n");
    assert!(cwd.join("full/session.json").exists());
    for args in [
        "segment --text corpus.txt --max-len 0",
        "sweep --scenario scenario.toml --trials 0",
        "sweep --scenario scenario.toml --parallel 0",
        "run --scenario scenario.toml --memory 0",
        "run --scenario scenario.toml --lexicon-chains 0",
        "run --scenario scenario.toml --lag 0",
        "speech sample -n 0",
    ] {
        let (ok, err) = spcoslam(args, cwd);
        let option = args.split_whitespace().rev().nth(1).unwrap();
        assert!(!ok && !err.contains("panicked"), "{args}: {err}");
        assert!(
            err.contains(&format!("'0' for '{option} ")) && err.contains("must be at least 1"),
            "{err}"
        );
    }
    // Snapshot steps must be teaching steps of the session (none were drawn).
    refused(
        "run --scenario scenario.toml --snapshots 2,9 --out snap",
        cwd,
        "snapshots (--snapshots, --nav-steps): step 9 is outside the session's teaching steps 1..=4",
    );
    assert!(!cwd.join("snap").exists());
    // And reals that must be positive (`--max-range nan` used to run, every update a
    // fallback to odometry).
    for (args, value) in [
        (
            "slam --log bad.clf --out o --max-range nan",
            "'nan' for '--max-range ",
        ),
        (
            "run --scenario scenario.toml --acoustic-scale 0",
            "'0' for '--acoustic-scale ",
        ),
        (
            "segment --text corpus.txt --anneal-from inf",
            "'inf' for '--anneal-from ",
        ),
    ] {
        let (ok, err) = spcoslam(args, cwd);
        assert!(
            !ok && err.contains(value) && err.contains("must be a positive number"),
            "{args}: {err}"
        );
    }
}

#[test]
fn malformed_laser_logs_are_reported_by_line_or_skipped_when_lenient() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let good = "FLASER 4 1.0 1.1 1.2 1.3 0 0 0 0 0 0 1.0 h 1.0\nFLASER 4 1.0 1.1 1.2 1.3 0.1 0 0 0.1 0 0 2.0 h 2.0\n";
    let bad = format!("{good}FLASER 4 1.0 1.1 x 1.3 0.2 0 0 0.2 0 0 3.0 h 3.0\nFLASER 4 1.0\n");
    std::fs::write(cwd.join("bad.clf"), bad).unwrap();
    refused(
        "slam --log bad.clf --out out --quiet",
        cwd,
        "bad.clf:3: range[2]: `x` is not",
    );
    let (ok, err) = spcoslam(
        "slam --log bad.clf --out out --quiet --lenient --particles 2",
        cwd,
    );
    assert!(ok, "{err}");
    assert!(err.contains("skipped 2 malformed lines"), "{err}");
    assert!(cwd.join("out/scans.tum").exists());
    refused(
        "slam --log bad.clf --out out2 --quiet --lenient --particles 0",
        cwd,
        "particles",
    );
    std::fs::write(
        cwd.join("nan.clf"),
        format!("{good}FLASER 4 1.0 nan 1.2 1.3 0 0 0 0 0 0 3.0 h 3.0\n"),
    )
    .unwrap();
    refused(
        "slam --log nan.clf --out out3 --quiet",
        cwd,
        "nan.clf:3: range[1]: `NaN` is not a range",
    );
}

#[test]
fn a_slam_run_is_scored_only_against_its_own_session() {
    let short = SCENARIO.replace("steps = 4", "steps = 2");
    let dir = workdir(&[
        ("world.toml", WORLD),
        ("long.toml", SCENARIO),
        ("short.toml", &short),
    ]);
    let cwd = dir.path();
    for name in ["long", "short"] {
        let (ok, err) = spcoslam(
            &format!("simulate --scenario {name}.toml --out {name} --quiet"),
            cwd,
        );
        assert!(ok, "{err}");
    }
    let (ok, err) = spcoslam("slam --session short --out run --particles 2 --quiet", cwd);
    assert!(ok, "{err}");
    let (ok, err) = spcoslam("eval slam --session short --run run", cwd);
    assert!(ok, "{err}");
    // The short session's frame times are a prefix of the long one's.
    let err = refused(
        "eval slam --session long --run run",
        cwd,
        "poses, but long has",
    );
    assert!(err.contains("a run of another session?"), "{err}");
}

#[test]
fn relations_that_match_no_pose_of_the_trajectory_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    std::fs::write(cwd.join("t.tum"), "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n").unwrap();
    std::fs::write(cwd.join("r.txt"), "1.0 2.0 1 0 0 0 0 0\n").unwrap();
    let (ok, err) = spcoslam("eval relations --trajectory t.tum --relations r.txt", cwd);
    assert!(ok, "{err}");
    std::fs::write(cwd.join("other.txt"), "5.0 6.0 1 0 0 0 0 0\n").unwrap();
    let err = refused(
        "eval relations --trajectory t.tum --relations other.txt",
        cwd,
        "t.tum: none of the 1 relations of other.txt",
    );
    assert!(err.contains("t = 1.000 … 2.000 s"), "{err}");
}

#[test]
fn values_that_would_exhaust_memory_or_time_are_refused_before_any_work() {
    // World bounds: far from the origin, or a raster of 1e10 cells.
    let bounds = |max: &str| WORLD.replace("max = [10.0, 6.0]", &format!("max = {max}"));
    expect_error(
        &bounds("[1e308, 14.0]"),
        SCENARIO,
        "world.toml:4:",
        "bounds.max: must be in [-10000, 10000]",
    );
    let huge = bounds("[5000.0, 5000.0]");
    expect_error(
        &huge,
        SCENARIO,
        "world.toml:",
        "bounds: 5000 × 5000 m is 2.5e7 m²; at most 2.5e5",
    );
    // A place name of 10,000 characters; a start heading that is no number.
    let long = WORLD.replace(
        "name = \"koko\"",
        &format!("name = \"{}\"", "ka".repeat(5000)),
    );
    expect_error(
        &long,
        SCENARIO,
        "world.toml:",
        "places[0].name: 5000 syllables; a name has at most 32",
    );
    let nan = format!("{WORLD}[start]\nposition = [2.0, 3.0]\nheading_deg = nan\n");
    expect_error(
        &nan,
        SCENARIO,
        "world.toml:",
        "start.heading_deg: must be in [-360, 360]",
    );
    // Counts and rates of the scenario.
    let cases = [
        ("steps = 10000000000000", "steps: must be in 1..=100000"),
        (
            "[lidar]\nrate_hz = 1e308",
            "lidar.rate_hz: must be in (0, 100]",
        ),
        (
            "[lidar]\nbeams = 1000000000",
            "lidar.beams: must be in 1..=4096",
        ),
        (
            "[lidar]\nmax_range = 1e308",
            "lidar.max_range: must be in (0, 1000]",
        ),
        (
            "[lidar]\nrange_sigma = 1e308",
            "lidar.range_sigma: must be in [0, 1]",
        ),
        (
            "[robot]\nmax_linear = 1e-300",
            "robot.max_linear: must be in [0.01, 10]",
        ),
        (
            "[vision]\ndimensions = 100000000",
            "vision.dimensions: must be in 1..=100000",
        ),
        (
            "[speech]\nalternatives = 1000000",
            "speech.alternatives: must be in 0..=20",
        ),
        (
            "[odometry]\nsrr = 1e308",
            "odometry.srr: must be in [0, 10]",
        ),
        (
            "[odometry]\nrotation_bias = 1e308",
            "odometry.rotation_bias: must be in [-1, 1]",
        ),
        (
            "name = \"../../escape\"",
            "name: `../../escape`: a name is 1 to 100 letters",
        ),
        ("name = \"\"", "name: ``: a name is 1 to 100 letters"),
    ];
    for (keys, needle) in cases {
        let scenario = if keys.starts_with("steps") {
            SCENARIO.replace("steps = 4", keys)
        } else if keys.starts_with("name") {
            format!("{keys}\n{SCENARIO}")
        } else {
            format!("{SCENARIO}{keys}\n")
        };
        expect_error(WORLD, &scenario, "scenario.toml:", needle);
    }
    // Removing a wall that is not there, adding one that stands.
    let door = "[[walls]]\nid = \"door\"\nfrom = [0.0, 5.0]\nto = [1.0, 5.0]\npresent = false\n";
    let remove = format!("{SCENARIO}{door}[[change]]\nstep = 2\nremove = [\"door\"]\n");
    expect_error(
        WORLD,
        &remove,
        "scenario.toml:",
        "change[0].remove[0]: `door` is not there before step 2",
    );
    let twice = format!("{SCENARIO}{door}[[change]]\nstep = 2\nadd = [\"door\"]\n[[change]]\nstep = 3\nadd = [\"door\"]\n");
    expect_error(
        WORLD,
        &twice,
        "scenario.toml:",
        "change[1].add[0]: `door` already stands before step 3",
    );
    // A tour too long to simulate is refused from its plan, before a frame is made.
    let slow = format!(
        "{}[robot]\nmax_linear = 0.01\n[lidar]\nrate_hz = 100\nbeams = 4096\n",
        SCENARIO.replace("steps = 4", "steps = 2000")
    );
    let scenario = load(WORLD, &slow).unwrap();
    let e = spcoslam::sim::simulate(&scenario, &|_, _, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("steps: the tour drives") && e.contains("above the memory budget of"),
        "{e}"
    );
    // The command line: a map resolution or particle count beyond memory, too many samples.
    let dir = workdir(&[("slam.toml", "resolution = 1e-9\n")]);
    let cwd = dir.path();
    refused(
        "slam --session nowhere --resolution 0.000001 --out o",
        cwd,
        "slam parameter `resolution` = 0.000001: must be in [0.005, 10]",
    );
    refused(
        "slam --session nowhere --particles 10000000 --out o",
        cwd,
        "slam parameter `particles` = 10000000: must be at most 10000",
    );
    refused(
        "run --slam-params slam.toml --out o",
        cwd,
        "`resolution` = 0.000000001",
    );
    refused(
        "speech sample -n 1000000000",
        cwd,
        "-n 1000000000: at most 1000000 utterances",
    );
}

#[test]
fn what_outgrows_the_memory_budget_is_refused_with_its_estimate_and_leaves_nothing() {
    let dir = workdir(&[]);
    let cwd = dir.path();
    // The default session's frames, at least 17.2 MiB, against 10 MiB: refused from the
    // plan, before a frame is simulated.
    let e = refused(
        "simulate --max-memory 10M --out s",
        cwd,
        "steps: the tour drives 1129 m, at least 1.13e4 frames of 360 beams",
    );
    assert!(
        e.contains("MiB (estimated), above the memory budget of 10.0 MiB (--max-memory"),
        "{e}"
    );
    // The SLAM particles' maps are counted as they grow, and stop the filter at the
    // update where they pass the budget (MIT-CSAIL's pass 16 MiB near update 73).
    let log = std::fs::canonicalize("../shared/data/mit-csail/mit-csail.clf").unwrap();
    let e = refused(
        &format!("slam --log {} --max-memory 16M --out m", log.display()),
        cwd,
        "the maps after filter update ",
    );
    assert!(e.contains("above the memory budget of 16.0 MiB"), "{e}");
    // A world's rasters are estimated from its bounds before any is made: 400 m × 400 m
    // is 6.4·10⁷ cells of 5 cm, 2.4 GiB.
    let world = "name = \"big\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [400.0, 400.0]\n[[places]]\nid = \"a\"\nname = \"toire\"\ncategory = \"a\"\ncenter = [5.0, 5.0]\nsize = [1.0, 1.0]\n";
    std::fs::write(cwd.join("big.toml"), world).unwrap();
    std::fs::write(
        cwd.join("big-tour.toml"),
        "world = \"big.toml\"\nseed = 1\nsteps = 2\n",
    )
    .unwrap();
    refused(
        "simulate --scenario big-tour.toml --max-memory 1G --out s",
        cwd,
        "big.toml:2:1: bounds: the world's 1 layout(s) rasterised at 0.05 m (6.40e7 cells each): 2.4 GiB (estimated), above the memory budget of 1.0 GiB",
    );
    std::fs::remove_file(cwd.join("big.toml")).unwrap();
    std::fs::remove_file(cwd.join("big-tour.toml")).unwrap();
    // A file larger than the budget is refused by its length, before it is read.
    std::fs::write(cwd.join("long.tum"), "0 0 0 0 0 0 0 1\n".repeat(2000)).unwrap();
    std::fs::write(cwd.join("r.relations"), "").unwrap();
    refused(
        "eval relations --trajectory long.tum --relations r.relations --max-memory 16K",
        cwd,
        "long.tum: the file, read whole: 31.2 KiB, above the memory budget of 16.0 KiB",
    );
    let office = std::fs::canonicalize("scenarios/office.toml").unwrap();
    let e = refused(
        &format!(
            "simulate --scenario {} --max-memory 2K --out s",
            office.display()
        ),
        cwd,
        "office.toml: cannot read: the file, read whole: ",
    );
    assert!(e.contains("KiB, above the memory budget of 2.0 KiB"), "{e}");
    std::fs::remove_file(cwd.join("long.tum")).unwrap();
    std::fs::remove_file(cwd.join("r.relations")).unwrap();
    refused("simulate --max-memory 4Q --out s", cwd, "unknown unit `Q`");
    refused("simulate --max-memory 0 --out s", cwd, "at least one byte");
    // Neither left an output behind, staged or not.
    let left: Vec<_> = std::fs::read_dir(cwd).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

/// The small scenario simulated and written to `session/` in a fresh directory.
fn small_session() -> (tempfile::TempDir, Scenario, spcoslam::session::Session) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("world.toml"), WORLD).unwrap();
    std::fs::write(tmp.path().join("s.toml"), SCENARIO).unwrap();
    let scenario = Scenario::load(&tmp.path().join("s.toml")).unwrap();
    let session = spcoslam::sim::simulate(&scenario, &|_, _, _| {}).unwrap();
    spcoslam::session::write_session(&session, &tmp.path().join("session"), false).unwrap();
    (tmp, scenario, session)
}

#[test]
fn sessions_and_models_of_another_format_version_are_refused_by_name() {
    let (tmp, _, _) = small_session();
    let dir = tmp.path().join("session");
    assert!(spcoslam::session::load_session(&dir).is_ok());
    let meta = dir.join("session.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    let old = format!("\"format_version\": {}", spcoslam::session::FORMAT_VERSION);
    assert!(text.contains(&old), "{text}");
    std::fs::write(&meta, text.replace(&old, "\"format_version\": 99")).unwrap();
    let e = spcoslam::session::load_session(&dir)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("session.json") && e.contains("format_version") && e.contains("99"),
        "{e}"
    );
    assert!(
        e.contains("scans.npy") && e.contains("simulate it again"),
        "{e}"
    );

    let model = tmp.path().join("model.json");
    std::fs::write(&model, "{\"format_version\": 7}").unwrap();
    let e = spcoslam::report::read_model(&model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("model.json") && e.contains("format 7"), "{e}");
    std::fs::write(&model, "{\"format_version\": 1, \"method\": \"A\"").unwrap();
    let e = spcoslam::report::read_model(&model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("model.json:1"), "{e}");
}

#[test]
fn sessions_whose_files_disagree_with_session_json_are_refused_by_line() {
    let (tmp, scenario, session) = small_session();
    let (frames, beams) = (session.observations.len(), session.meta.lidar.beams);
    let dir = tmp.path().join("session");
    let edited = |file: &str, edit: &dyn Fn(String) -> String| {
        let copy = tmp.path().join("copy");
        let _ = std::fs::remove_dir_all(&copy);
        std::fs::create_dir_all(copy.join("truth")).unwrap();
        for entry in common::entries_under(&dir)
            .into_iter()
            .filter(|e| e.is_file())
        {
            let to = copy.join(entry.strip_prefix(&dir).unwrap());
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            std::fs::copy(&entry, &to).unwrap();
        }
        let path = copy.join(file);
        if file.ends_with(".npy") {
            // An array edited as numbers: each value through `edit` as text.
            let wide = npy::read_npy::<f64>(&path);
            let narrow = || {
                npy::read_npy::<f32>(&path)
                    .map(|(s, v)| (s, v.into_iter().map(f64::from).collect()))
            };
            let (shape, values): ((usize, usize), Vec<f64>) = wide.or_else(|_| narrow()).unwrap();
            let text: Vec<String> = values.iter().map(f64::to_string).collect();
            let edited: Vec<f64> = edit(text.join(" "))
                .split(' ')
                .map(|v| v.parse().unwrap())
                .collect();
            let bytes = if file == "scans.npy" {
                npy::to_npy(shape.0, shape.1, edited.into_iter().map(|v| v as f32))
            } else {
                npy::to_npy(shape.0, shape.1, edited.into_iter())
            };
            std::fs::write(&path, bytes).unwrap();
        } else {
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(&path, edit(text)).unwrap();
        }
        spcoslam::session::load_session(&copy)
            .unwrap_err()
            .to_string()
    };
    let json = |from: String, to: String| {
        move |t: String| {
            assert!(t.contains(&from), "{from}");
            t.replacen(&from, &to, 1)
        }
    };
    let steps = format!("\"steps\": {}", scenario.steps);
    let e = edited("session.json", &json(steps, "\"steps\": 9".into()));
    let tail = format!(
        "observations.jsonl:{frames}: teaching steps: 4 teaching steps; session.json declares 9"
    );
    assert!(e.ends_with(&tail), "{e}");
    let e = edited(
        "session.json",
        &json(format!("\"beams\": {beams}"), "\"beams\": 7".into()),
    );
    let tail = format!(
        "scans.npy:1: shape: ({frames}, {beams}); session.json says {frames} frames of lidar.beams = 7"
    );
    assert!(e.ends_with(&tail), "{e}");
    let e = edited(
        "session.json",
        &json("\"dimensions\": 205".into(), "\"dimensions\": 3".into()),
    );
    assert!(
        e.contains("teaching.image: 205 image dimensions; session.json says vision.dimensions = 3"),
        "{e}"
    );
    let drop_line = |n: usize| {
        move |t: String| {
            let lines: Vec<&str> = t.lines().collect();
            [&lines[..n - 1], &lines[n..]].concat().join("\n")
        }
    };
    let e = edited("observations.jsonl", &drop_line(3));
    assert!(
        e.ends_with("observations.jsonl:3: frame: frame 3 where frame 2 was due"),
        "{e}"
    );
    let e = edited("truth/teaching.jsonl", &drop_line(2));
    assert!(
        e.ends_with(
            "teaching.jsonl:3: teaching events: 3 teaching events; session.json declares 4"
        ),
        "{e}"
    );
    // Values no sensor reads: an odometry of 1e308, a negative range, time going back.
    let line = |n: usize, edit: &'static dyn Fn(&str) -> String| {
        move |t: String| {
            let mut lines: Vec<String> = t.lines().map(String::from).collect();
            lines[n - 1] = edit(&lines[n - 1]);
            lines.join("\n") + "\n"
        }
    };
    // The arrays: the value at `index` (row-major) made `to`.
    let value = |index: usize, to: &'static str| {
        move |t: String| {
            let mut values: Vec<&str> = t.split(' ').collect();
            values[index] = to;
            values.join(" ")
        }
    };
    let e = edited("odometry.npy", &value(3, "1e308"));
    assert!(e.contains("odometry.npy:1: [1]: (1e308, "), "{e}");
    assert!(e.ends_with("a reading must be finite, within 1e6 m"), "{e}");
    let e = edited("scans.npy", &value(3 * beams, "-5"));
    assert!(
        e.ends_with("scans.npy:1: [3, 0]: -5: ranges lie in [0, lidar.max_range = 12]"),
        "{e}"
    );
    let e = edited(
        "observations.jsonl",
        &line(5, &|l| l.replacen("\"time\":0.8", "\"time\":0.1", 1)),
    );
    assert!(
        e.contains("observations.jsonl:5: time: 0.1, not after the frame before's 0.6"),
        "{e}"
    );
    assert!(e.ends_with("times must be finite and increase"), "{e}");
    // A test utterance far longer than speech (its 10-best search would not end).
    let query = spcoslam::session::query_file(0, session.queries.len());
    let e = edited(&query, &|_| {
        let arcs: String = (0..300)
            .map(|k| format!("{k} {} ka ka 0.1\n", k + 1))
            .collect();
        arcs + "300\n"
    });
    assert!(
        e.contains("300 syllable positions: a test utterance has at most 256"),
        "{e}"
    );
    let e = edited("truth/poses.tum", &|t: String| {
        t.lines().take(10).collect::<Vec<_>>().join("\n")
    });
    assert!(
        e.contains("poses.tum:10: poses:")
            && e.ends_with(&format!("session.json declares {frames}")),
        "{e}"
    );
}

/// A hand-made model: concept 0 with the word `toire` and two positions in
/// distribution 0; distribution 1 left without events (as when its events were moved).
fn small_model() -> spcoslam::report::ModelFile {
    use spcoslam::concepts::{ConceptParams, PositionStats};
    use spcoslam::report::{ConceptEntry, ModelFile, MODEL_FORMAT_VERSION};
    let mut used = PositionStats::default();
    used.add([1.0, 2.0]);
    used.add([1.5, 2.5]);
    let mut model = ModelFile {
        format_version: MODEL_FORMAT_VERSION,
        generator: "test".into(),
        method: spcoslam::engine::Method::A,
        params: ConceptParams::default(),
        lexicon: vec![("toire".into(), 2)],
        concepts: vec![ConceptEntry {
            n: 2,
            words: vec![(0, 2)],
            image: vec![3, 1],
            positions: vec![(0, 2)],
        }],
        positions: vec![used, PositionStats::default()],
        assignments: vec![(0, 0), (0, 0)],
        estimates: Default::default(),
        language_model: None,
        recognition: None,
    };
    let state = model.concept_state();
    model.estimates = spcoslam::report::estimates(&state, &model.params, 1, &|_| "toire".into());
    model
}

#[test]
fn a_model_with_an_empty_position_distribution_is_written_and_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("model.json");
    let model = small_model();
    // Σ_k's posterior mean V_k / (ν_k − 3) exists only with events: null, not NaN.
    assert!(model.estimates.positions[0].covariance.is_some());
    assert_eq!(model.estimates.positions[1].covariance, None);
    spcoslam::report::write_model(&path, &model).unwrap();
    let back = spcoslam::report::read_model(&path).unwrap();
    assert_eq!(back, model);
    let (ok, err) = spcoslam("ask --model model.json toireniiqte", tmp.path());
    assert!(ok, "{err}");
}

#[test]
fn models_whose_parameters_or_counts_cannot_be_are_refused_by_field() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("model.json");
    type Edit = dyn Fn(&mut spcoslam::report::ModelFile);
    let refused = |edit: &Edit| {
        let mut model = small_model();
        edit(&mut model);
        spcoslam::report::write_model(&path, &model).unwrap();
        spcoslam::report::read_model(&path).unwrap_err().to_string()
    };
    let cases: [(&Edit, &str); 9] = [
        (
            &|m| m.params.alpha = 0.0,
            "params.alpha: must be positive, got 0",
        ),
        (
            &|m| m.params.beta = -0.2,
            "params.beta: must be positive, got -0.2",
        ),
        (
            &|m| m.params.niw.nu = 1.0,
            "params.niw.nu: must exceed d − 1 = 1, got 1",
        ),
        (
            &|m| m.params.niw.kappa = 0.0,
            "params.niw.kappa: must be positive, got 0",
        ),
        (
            &|m| m.params.niw.scale = [[1.0, 2.0], [2.0, 1.0]],
            "params.niw.scale[1][1]: V0 must be positive definite, got 1",
        ),
        (
            &|m| m.concepts[0].n = 3,
            "concepts[0].n: 3 events, but 2 assignments name concept 0",
        ),
        (
            &|m| m.concepts[0].positions = vec![(0, 1), (1, 1)],
            "concepts[0].positions: are not the assignments' position distributions",
        ),
        (
            &|m| m.positions[1].n = 1,
            "positions[1].n: 1 positions, but 0 assignments",
        ),
        (
            &|m| m.positions[0].scatter = [[0.0, 0.0], [0.0, 0.0]],
            "positions[0].scatter: scatter is not the Σ x xᵀ",
        ),
    ];
    for (edit, needle) in cases {
        let e = refused(edit);
        assert!(
            e.starts_with(&format!("{}: ", path.display())) && e.contains(needle),
            "{e}"
        );
    }
    let e = refused(&|m| {
        let mut other = m.concepts[0].clone();
        other.image = vec![1, 1, 1];
        m.concepts.push(other);
        m.assignments.extend([(1, 0), (1, 0)]);
        m.positions[0].add([1.0, 2.0]);
        m.positions[0].add([1.5, 2.5]);
    });
    assert!(
        e.contains("concepts[1].image: 3 dimensions; concepts[0] has 2"),
        "{e}"
    );
}

#[test]
fn world_changes_are_checked() {
    let change = |keys: &str| format!("{SCENARIO}{keys}");
    expect_error(
        WORLD,
        &change("[[change]]\nstep = 2\nremove = [\"nope\"]\n"),
        "scenario.toml:",
        "change[0].remove[0]: no wall or box has id `nope`",
    );
    expect_error(
        WORLD,
        &change("[[change]]\nstep = 9\n"),
        "scenario.toml:",
        "change[0].step: step 9 is outside 1..=4",
    );
    let gated = WORLD.replace(
        "from = [5.0, 0.0]\nto = [5.0, 4.0]",
        "id = \"gate\"\nfrom = [5.0, 0.0]\nto = [5.0, 6.0]",
    );
    expect_error(
        &gated,
        &change("[[walls]]\nid = \"gate\"\nfrom = [1.0, 5.5]\nto = [2.0, 5.5]\n"),
        "scenario.toml:",
        "walls[0].id: duplicate wall or box id `gate`",
    );
    // Place b lies behind the gate until step 3: a tour asking for it at step 2 is
    // refused, one asking for it from step 3 on is fine.
    let opens = "[[change]]\nstep = 3\nremove = [\"gate\"]\n";
    expect_error(
        &gated,
        &change(&format!("tour = [\"a\", \"b\"]\n{opens}")),
        "scenario.toml:",
        "step 2: place `b` cannot be reached then",
    );
    let fine = SCENARIO.replace(
        "steps = 4\n",
        "steps = 4\ntour = [\"a\", \"a\", \"b\", \"a\"]\n",
    );
    assert!(load(&gated, &format!("{fine}{opens}")).is_ok());
    // Without the change, b can never be reached.
    expect_error(&gated, SCENARIO, "world.toml:", "cannot be reached");
}

#[test]
fn filter_parameter_files_are_checked_by_name_and_used_by_the_learner() {
    let dir = workdir(&[
        ("world.toml", WORLD),
        ("scenario.toml", SCENARIO),
        ("key.toml", "srr = 0.05\n"),
        ("value.toml", "hit_sigma = -1.0\n[motion]\nsrr = 0.05\n"),
    ]);
    let cwd = dir.path();
    let expected = [
        ("key.toml", "key.toml:1:1: srr: unknown field"),
        (
            "value.toml",
            "value.toml:1:13: hit_sigma: slam parameter `hit_sigma` = -1",
        ),
    ];
    for command in ["run", "sweep --trials 1"] {
        for (file, message) in expected {
            let (ok, err) = spcoslam(
                &format!("{command} --scenario scenario.toml --slam-params {file} --out o"),
                cwd,
            );
            assert!(!ok && err.contains(message), "{command}: {err}");
            assert!(!err.contains("panicked"), "{err}");
            assert!(
                !cwd.join("o").exists(),
                "{command} wrote output before failing"
            );
        }
    }
    // With the resampling threshold at 0 (N_eff < 0 · R never holds) the learner's
    // filter never resamples.
    std::fs::write(cwd.join("never.toml"), "resample_threshold = 0.0\n").unwrap();
    let (ok, err) = spcoslam("simulate --scenario scenario.toml --out s --quiet", cwd);
    assert!(ok, "{err}");
    let resamplings = |out: &str, extra: &str| {
        let (ok, err) = spcoslam(
            &format!("learn --session s --particles 4 --out {out} --quiet {extra}"),
            cwd,
        );
        assert!(ok, "{err}");
        let card = std::fs::read_to_string(cwd.join(out).join("A/scorecard.json")).unwrap();
        let card: serde_json::Value = serde_json::from_str(&card).unwrap();
        card["resamplings"].as_u64().unwrap()
    };
    assert!(resamplings("default", "") > 0);
    assert_eq!(resamplings("never", "--slam-params never.toml"), 0);
    // Each run records its filter parameters where --slam-params reads them.
    let recorded = std::fs::read_to_string(cwd.join("never/slam.toml")).unwrap();
    assert!(recorded.contains("resample_threshold = 0.0"), "{recorded}");
    assert_eq!(resamplings("again", "--slam-params never/slam.toml"), 0);
    // The shipped parameter file is valid.
    let shipped = std::fs::canonicalize("params/slam-half-motion-noise.toml").unwrap();
    let (ok, err) = spcoslam(
        &format!(
            "learn --session s --particles 4 --out shipped --quiet --slam-params {}",
            shipped.display()
        ),
        cwd,
    );
    assert!(ok, "{err}");
}

#[test]
fn a_reader_that_stops_early_ends_the_command_quietly_with_the_broken_pipe_status() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    // `speech sample -n 3000 | head -1` (more than a pipe holds): the reader takes one
    // line and goes away.
    let mut child = bin()
        .args(["speech", "sample", "-n", "3000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("said"), "{first}");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(err.is_empty(), "{err}");
}
