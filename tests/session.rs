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
    // 10 fixed files, one lattice per teaching step and one per place.
    assert_eq!(da.len(), 10 + 50 + 10);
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
    // (No time limit: a run that never stages its output ends, and fails here.)
    while !staging() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended without staging its output"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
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
/// the session types) changes them: say why in the commit that updates them.
#[test]
fn the_stepping_simulator_reproduces_the_sessions_of_the_shipped_scenarios() {
    let pinned = [
        (
            "apartment",
            "efb33f16157bd63e09bdf944f2f99a127ae47dc5090226a556c52c31990d20d3",
        ),
        (
            "clean-speech",
            "6cd1121252ccd7845a8d91afe738851555d02c2ea7e02f5c3afd67f0462323dc",
        ),
        (
            "clinic",
            "62dfb82f7d42bcb65a2eb3dd16a4c92e8d13a66a5944e216edc8cbec018246d0",
        ),
        (
            "look-alike-offices",
            "2fff19d0d79b109719d1c304d0436fd30c435adc1d71d5e982d95b65d8a3b1ab",
        ),
        (
            "new-room",
            "97f17ca50717fd34f0320848bcdeb6f51862166bfb86215bb19b0148800e0f58",
        ),
        (
            "noisy-odometry",
            "4e3e5e43168cc33410dc5961b7347a3f2829fb34d9e109e4018877d7e6b58bea",
        ),
        (
            "office",
            "789a26866bf1304671118f03c837ae5bf962f12732fecde4b0dfa8766d84c3da",
        ),
        (
            "rename",
            "0277f2b33137e83a621c53d7af76c9dcfda80e08ebd49e648f333401a2442e3f",
        ),
        (
            "school",
            "bec7a4edc28fd16cb18613df3e7265cec9c07c102f20d7e2dcd5dc78972e7892",
        ),
        (
            "sparse-lidar",
            "888e4f761ffb28e1d1ee5fe4c46ac5f2b2423820857bb3a4cbacfaac2e82682c",
        ),
        (
            "swap",
            "808df1fd4d05e68d2346b6103a4dc7e425979c1f649d19f0640b4d6a1e48bfb0",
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
