//! Issue 2: a whole default session — geometry, teaching events, determinism, exports.

use spcoslam::io::carmen::{read_log, Record};
use spcoslam::session::{load_session, write_session, write_session_with_carmen, Session};
use spcoslam::sim::{simulate, Scenario};
use std::path::Path;
use std::sync::OnceLock;

mod common;

fn quiet(_: &str, _: usize, _: usize) {}

fn default_session() -> &'static (Scenario, Session) {
    static CELL: OnceLock<(Scenario, Session)> = OnceLock::new();
    CELL.get_or_init(|| {
        let scenario = Scenario::embedded_default().unwrap();
        let session = simulate(&scenario, &quiet).unwrap();
        (scenario, session)
    })
}

#[test]
fn robot_never_overlaps_a_wall_and_respects_speed_limits() {
    let (scenario, session) = default_session();
    let r = scenario.robot.radius;
    let dt = session.meta.frame_period;
    for (k, p) in session.truth.poses.iter().enumerate() {
        let clearance = scenario
            .world
            .obstacles
            .iter()
            .map(|o| o.signed_distance([p.x, p.y]))
            .fold(f64::INFINITY, f64::min);
        assert!(
            clearance >= r,
            "frame {k}: clearance {clearance} < radius {r}"
        );
        assert!(
            scenario.world.bounds.inflated(-r).contains([p.x, p.y]),
            "frame {k} outside bounds"
        );
    }
    for w in session.truth.poses.windows(2) {
        let d = w[0].between(&w[1]);
        assert!(d.translation_norm() <= scenario.robot.max_linear * dt + 1e-9);
        assert!(d.theta.abs() <= scenario.robot.max_angular * dt + 1e-9);
    }
}

#[test]
fn every_teaching_event_happens_inside_its_place() {
    let (scenario, session) = default_session();
    assert_eq!(session.truth.events.len(), 50);
    let mut seen = std::collections::BTreeSet::new();
    for (k, e) in session.truth.events.iter().enumerate() {
        assert_eq!(e.step, k + 1);
        let place = scenario.world.place(&e.place).unwrap();
        assert!(
            place.rect.contains([e.pose.x, e.pose.y]),
            "step {}: {:?} not in {}",
            e.step,
            e.pose,
            e.place
        );
        assert_eq!(session.truth.poses[e.frame], e.pose);
        assert_eq!(e.name, place.name);
        let teaching = session.observations[e.frame].teaching.as_ref().unwrap();
        assert_eq!(teaching.step, e.step);
        assert_eq!(teaching.image.len(), scenario.vision.dimensions);
        assert_eq!(teaching.image.iter().sum::<u32>(), scenario.vision.counts);
        seen.insert(e.place.clone());
    }
    // Balanced tour: every place is taught 5 times in 50 steps.
    assert_eq!(seen.len(), 10);
    for place in &scenario.world.places {
        let n = session
            .truth
            .events
            .iter()
            .filter(|e| e.place == place.id)
            .count();
        assert_eq!(n, 5, "{}", place.id);
    }
    let teaching_frames = session
        .observations
        .iter()
        .filter(|o| o.teaching.is_some())
        .count();
    assert_eq!(teaching_frames, 50);
}

fn read_dir_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                out.push((rel, std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn same_seed_gives_byte_identical_directories_for_any_thread_count() {
    let (scenario, session) = default_session();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    write_session(session, &a, false).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let again = one_thread.install(|| simulate(scenario, &quiet).unwrap());
    write_session(&again, &b, false).unwrap();
    let (da, db) = (read_dir_bytes(&a), read_dir_bytes(&b));
    // 12 fixed files, one lattice per teaching step and one per place.
    assert_eq!(da.len(), 12 + 50 + 10);
    assert!(da == db, "sessions with the same seed differ");

    let other = simulate(&scenario.clone().with_seed(scenario.seed + 1), &quiet).unwrap();
    write_session(&other, &c, false).unwrap();
    let dc = read_dir_bytes(&c);
    for name in [
        "observations.jsonl",
        "truth/poses.tum",
        "truth/teaching.jsonl",
    ] {
        let get = |d: &[(String, Vec<u8>)]| d.iter().find(|(n, _)| n == name).unwrap().1.clone();
        assert_ne!(get(&da), get(&dc), "{name} does not depend on the seed");
    }
}

#[test]
fn session_directory_loads_back_and_carmen_export_parses_to_the_same_numbers() {
    let (_, session) = default_session();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    write_session_with_carmen(session, &dir, false).unwrap();
    let loaded = load_session(&dir).unwrap();
    assert_eq!(loaded.meta, session.meta);
    assert!(
        loaded.observations == session.observations,
        "observations differ"
    );
    assert_eq!(loaded.truth.events, session.truth.events);
    assert_eq!(loaded.truth.map, session.truth.map);
    assert_eq!(loaded.sources, session.sources);
    // TUM stores the heading as a quaternion: equal up to rounding.
    assert_eq!(loaded.truth.poses.len(), session.truth.poses.len());
    for (a, b) in loaded.truth.poses.iter().zip(&session.truth.poses) {
        assert_eq!((a.x, a.y), (b.x, b.y));
        assert!(spcoslam::math::normalize_angle(a.theta - b.theta).abs() < 1e-12);
    }

    let records = read_log(&dir.join("session.clf")).unwrap();
    assert_eq!(records.len(), session.observations.len());
    for (r, o) in records.iter().zip(&session.observations) {
        let Record::Laser(scan) = r else {
            panic!("not a laser record")
        };
        assert_eq!(scan.ranges, o.ranges);
        assert_eq!(scan.odometry, o.odometry);
        assert_eq!(scan.laser_pose, o.odometry);
        assert_eq!(scan.timestamp, o.time);
    }
}

#[test]
fn out_refuses_a_non_empty_directory_unless_forced() {
    let (_, session) = default_session();
    // The output in a directory of its own, so that only this test's staging could be
    // left beside it.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    let err = write_session(session, &out, false).unwrap_err().to_string();
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    assert!(out.join("keep.txt").exists());
    write_session(session, &out, true).unwrap();
    assert!(!out.join("keep.txt").exists());
    assert!(out.join("session.json").exists());
    // No staging directory is left beside the output.
    let beside: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(beside, ["out"]);
}

#[test]
fn every_teaching_event_has_an_utterance_naming_its_place() {
    let (scenario, session) = default_session();
    assert_eq!(session.truth.utterances.len(), 50);
    for (e, u) in session.truth.events.iter().zip(&session.truth.utterances) {
        assert_eq!(u.step, Some(e.step));
        assert_eq!(
            (u.place.as_str(), u.name.as_str()),
            (e.place.as_str(), e.name.as_str())
        );
        let [a, b] = u.spoken.name_span;
        assert_eq!(
            spcoslam::speech::to_romaji(&u.spoken.syllables[a..b]),
            e.name
        );
        assert!(scenario.speech.phrases.contains(&u.phrase));
        let heard = &session.observations[e.frame]
            .teaching
            .as_ref()
            .unwrap()
            .lattice;
        assert!(heard.total_log_prob().abs() < 1e-9);
    }
    assert_eq!(session.queries.len(), scenario.world.places.len());
    for (q, place) in session.truth.queries.iter().zip(&scenario.world.places) {
        assert_eq!((q.step, q.place.as_str()), (None, place.id.as_str()));
        assert_eq!(q.phrase, spcoslam::speech::TEST_PHRASE);
        assert_eq!(
            spcoslam::speech::to_romaji(&q.spoken.syllables),
            format!("{}niiqte", place.name)
        );
    }
    // The channel's measured 1-best error rate over this session is near its setting.
    let (mut edits, mut len) = (0, 0);
    for (e, u) in session.truth.events.iter().zip(&session.truth.utterances) {
        let heard = &session.observations[e.frame]
            .teaching
            .as_ref()
            .unwrap()
            .lattice;
        edits += spcoslam::speech::edit_distance(&heard.best_path(), &u.spoken.syllables);
        len += u.spoken.syllables.len();
    }
    let ser = edits as f64 / len as f64;
    assert!((ser - 0.25).abs() < 0.08, "session SER {ser}");
}

#[test]
fn renamed_places_are_taught_and_queried_by_their_new_names() {
    let scenario = common::office_scenario(
        "seed = 4\nsteps = 20\ntour = [\"kitchen\", \"lab\"]\n[[rename]]\nstep = 11\nplace = \"kitchen\"\nname = \"kafe\"\n",
    );
    let session = simulate(&scenario, &quiet).unwrap();
    for (e, u) in session.truth.events.iter().zip(&session.truth.utterances) {
        let want = match (e.place.as_str(), e.step) {
            ("kitchen", s) if s >= 11 => "kafe",
            ("kitchen", _) => "daidokoro",
            _ => "jiqkeNshitsu",
        };
        assert_eq!(
            (e.name.as_str(), u.name.as_str()),
            (want, want),
            "step {}",
            e.step
        );
    }
    let kitchen = scenario.world.place_index("kitchen").unwrap();
    assert_eq!(session.truth.queries[kitchen].name, "kafe");
}

/// Issue guidance (output written atomically): a run stopped by Ctrl-C removes its
/// staging directory and exits with 130, leaving nothing half-written behind.
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_staging_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let mut child = common::bin()
        .args(["run", "--method", "A", "--quiet", "--out", "out"])
        .current_dir(tmp.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // The staging directory appears before the session is simulated; simulating and
    // learning take many seconds more, in which the signal arrives.
    let staging = || {
        std::fs::read_dir(tmp.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().starts_with(".out.partial-"))
    };
    let ended = "the run ended without staging its output";
    assert_eq!(
        common::interrupt_when(&mut child, staging, ended),
        Some(130)
    );
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// SHA-256 of `value`'s `Debug` text (every field, floats in shortest round-trip form),
/// fed to the hasher as it is formatted.
fn debug_digest(value: &impl std::fmt::Debug) -> String {
    use sha2::{Digest, Sha256};
    use std::fmt::Write as _;
    struct Hashing(Sha256);
    impl std::fmt::Write for Hashing {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    let mut h = Hashing(Sha256::new());
    write!(h, "{value:?}").unwrap();
    h.0.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Issue 25: `simulate` drives the planned tour through the stepping simulator
/// (`sim::Sim`), frame by frame. Its sessions are those the batch pipeline wrote before
/// it — every written file compared byte for byte on every shipped scenario when the
/// stepper replaced it — pinned here by digest. A change to what is simulated (or to
/// the session types) changes them: say why in the commit that updates them. (Format 2,
/// the arrays in `.npy` files, changed only `meta.format_version`: with it set back to
/// 1 the digests were those of format 1.)
#[test]
fn the_stepping_simulator_reproduces_the_sessions_of_the_shipped_scenarios() {
    let pinned = [
        (
            "apartment",
            "b1896fbcb448f810cd25cc934675b8da77a3c5bd3266257f3b77059d265091af",
        ),
        (
            "clean-speech",
            "9c203c13241218c4583ff74e707bc76374e6915ec6a000959cb2740fe0814879",
        ),
        (
            "clinic",
            "a77c25fef9e9960572ead1682ecba7e545841d1c4448ca55ba0f4914a0ffdcf7",
        ),
        (
            "look-alike-offices",
            "4673cda70d45d9c7b4573ddce98f823033d0fe34b2a229349f15f58565f9804b",
        ),
        (
            "new-room",
            "07627a28ba3c7f50e2c77441be7f7a8ed932586f78d92bf27ea7a6fcc0ae5183",
        ),
        (
            "noisy-odometry",
            "4314860563877417af739f57bf3fce77306ebb0b8d751bb7a40b34027c11483d",
        ),
        (
            "office",
            "5c53971a5af98c75a3f13178db9452ba45171e028a9ee5f28759ac8cfe07b3f1",
        ),
        (
            "rename",
            "f14c652d9eed810b31df66ce42a2bba62efed1225fa9346183dbbe8b212308ca",
        ),
        (
            "school",
            "a4d4f29572a35cc9944449a302b6f1ec153474de9bd1153a4da7c3fe4dc61b87",
        ),
        (
            "sparse-lidar",
            "6c09d61f0cddff35e6bb95c9c6845c1b0817b64f41d6fd8ded085d6912dbfce6",
        ),
        (
            "swap",
            "225fac5f70f567ddc45ce98508167b730ddcf54f9a8a52a402df3275a262e394",
        ),
    ];
    let mut got = Vec::new();
    for (name, digest) in pinned {
        let scenario = Scenario::embedded(&format!("scenarios/{name}.toml")).unwrap();
        let session = simulate(&scenario, &quiet).unwrap();
        let d = debug_digest(&session);
        got.push(format!("(\"{name}\", \"{d}\"),"));
        if d != digest {
            eprintln!("{name}: {d}, pinned {digest}");
        }
    }
    let want: Vec<String> = pinned
        .iter()
        .map(|(n, d)| format!("(\"{n}\", \"{d}\"),"))
        .collect();
    assert_eq!(got, want, "{}", got.join("\n"));
}

/// Issue 25: a command into a wall is refused; the robot stays where it was, the frame
/// does not advance, and the next command away from the wall drives on.
#[test]
fn the_stepping_simulator_refuses_a_move_into_a_wall() {
    use spcoslam::sim::{Command, Sim};
    let scenario = Scenario::embedded("scenarios/office.toml").unwrap();
    let mut sim = Sim::new(scenario).unwrap();
    let start = sim.true_pose();
    assert_eq!(
        sim.observe().odometry,
        start,
        "odometry starts at the true pose"
    );
    let ahead = Command {
        linear: 0.5,
        angular: 0.0,
    };
    let mut frames = 0;
    let refused = loop {
        let before = (sim.frame(), sim.true_pose());
        match sim.step(ahead) {
            Ok(o) => {
                frames += 1;
                assert_eq!(o.frame, frames);
                assert!(frames < 10_000, "never reached a wall");
            }
            Err(e) => break (before, e),
        }
    };
    let ((frame, pose), error) = refused;
    assert!(
        error.to_string().contains("touched a wall or box"),
        "{error}"
    );
    assert_eq!((sim.frame(), sim.true_pose()), (frame, pose));
    let back = Command {
        linear: 0.0,
        angular: 1.0,
    };
    let o = sim.step(back).unwrap();
    assert_eq!(o.frame, frame + 1);
    let stayed = sim.stay().unwrap();
    assert_eq!(stayed.frame, frame + 2);
    assert_eq!(sim.true_pose().theta, pose.theta + 1.0 * sim.frame_period());
}

/// Issue 29: the CARMEN copy of the observations is written only when asked.
#[test]
fn simulate_writes_the_carmen_log_only_with_carmen() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = common::office_scenario_file(tmp.path(), "s.toml", "seed = 3\nsteps = 2\n");
    for (flag, written) in [(None, false), (Some("--carmen"), true)] {
        let out = tmp.path().join(format!("out-{written}"));
        common::ok(
            common::bin()
                .args(["simulate", "--quiet", "--scenario"])
                .arg(&scenario)
                .arg("--out")
                .arg(&out)
                .args(flag),
        );
        assert_eq!(out.join("session.clf").exists(), written, "{flag:?}");
        assert!(load_session(&out).is_ok());
    }
}

#[test]
fn simulate_reports_each_leg_planned_then_each_leg_driven() {
    let scenario = common::office_scenario("seed = 4\nsteps = 5\n");
    let reports = std::sync::Mutex::new(Vec::new());
    let progress = |stage: &str, done: usize, total: usize| {
        reports
            .lock()
            .unwrap()
            .push((stage.to_string(), done, total));
    };
    simulate(&scenario, &progress).unwrap();
    let reports = reports.into_inner().unwrap();
    let (planning, driving): (Vec<_>, Vec<_>) = reports.iter().partition(|r| r.0 == "planning");
    // Legs are planned in parallel, so in any order, but each is counted once.
    let mut planned: Vec<usize> = planning.iter().map(|r| r.1).collect();
    planned.sort();
    assert_eq!(planned, [1, 2, 3, 4, 5]);
    assert!(planning.iter().all(|r| r.2 == 5));
    // Planning comes first; then the legs driven, 0 to 5 of 5.
    assert_eq!(reports[..5].iter().filter(|r| r.0 == "planning").count(), 5);
    let driven: Vec<usize> = driving.iter().map(|r| r.1).collect();
    assert_eq!(driven, [0, 1, 2, 3, 4, 5]);
}
