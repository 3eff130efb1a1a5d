//! Issue 25: `spcoslam navigate --run DIR "<utterance>"` drives a saved run's robot to
//! the place an utterance names, on the map its saved path rebuilds.

mod common;

use common::{bin, ok, stops_in_a_place_named};
use spcoslam::experiment::{navigate_saved, saved_map, Navigation, SavedRun};
use spcoslam::io::map_server;
use spcoslam::session::load_session;
use spcoslam::slam::{map_server_grid, SlamParams};

#[test]
fn a_saved_run_drives_to_the_place_an_utterance_names_on_the_map_its_path_rebuilds() {
    let tmp = tempfile::tempdir().unwrap();
    let run = common::kept_run(tmp.path(), "A", 6);
    let saved = SavedRun::find(&run.join("A"), None).unwrap();
    let session = load_session(&saved.session).unwrap();

    // The map rebuilt from trajectory.tum and the session's scans is the method's map:
    // the same map_server picture, byte for byte.
    let slam = SlamParams::default();
    let (map, _) = saved_map(&saved, &session, &slam).unwrap();
    let pgm = map_server::pgm(&map_server_grid(&map, slam.occupied_threshold));
    assert_eq!(pgm, std::fs::read(run.join("A/map.pgm")).unwrap());

    // A name taught in the session: the drive is scored by the PRR rule, recomputed here.
    let truth = &session.truth;
    let taught = |place: &str| truth.events.iter().any(|e| e.place == place);
    let name = &truth
        .queries
        .iter()
        .find(|q| taught(&q.place))
        .unwrap()
        .name;
    let utterance = format!("{name} ni iqte");
    let drive = navigate_saved(&saved, &utterance, &Navigation::default()).unwrap();
    assert_eq!(drive.name.as_deref(), Some(name.as_str()));
    let d = &drive.drive;
    let inside = stops_in_a_place_named(truth, name, d.end, usize::MAX);
    assert_eq!(d.success, inside, "{d:?}");
    let start = truth.poses.last().unwrap();
    assert_eq!(
        d.path[0],
        [start.x, start.y],
        "from where the session left it"
    );
    assert!(d.shortest.is_some() && d.length > 0.0, "{d:?}");

    // The command prints the same drive and draws it; it never writes into its inputs.
    let png = tmp.path().join("drive.png");
    let out = ok(bin()
        .args(["navigate", "--run"])
        .arg(run.join("A"))
        .arg(&utterance)
        .arg("--png")
        .arg(&png));
    let verdict = if d.success { "yes" } else { "no" };
    let said = format!("arrived at a place named {name}: {verdict}");
    assert!(out.contains(&said), "{out}");
    let [x, y] = d.end;
    assert!(
        out.contains(&format!("stopped at ({x:.2}, {y:.2})")),
        "{out}"
    );
    let picture = std::fs::read(&png).unwrap();
    assert!(png::Decoder::new(std::io::Cursor::new(picture))
        .read_info()
        .is_ok());
    let into_input = bin()
        .args(["navigate", "--run"])
        .arg(run.join("A"))
        .arg(&utterance)
        .arg("--png")
        .arg(run.join("A/drive.png"))
        .output()
        .unwrap();
    assert!(!into_input.status.success() && !run.join("A/drive.png").exists());

    // An utterance that says no name of the session is driven but not scored.
    let out = ok(bin()
        .args(["navigate", "--run"])
        .arg(run.join("A"))
        .arg("koNnichiwa")
        .arg("--png")
        .arg(&png));
    assert!(out.contains("arrived: not scored"), "{out}");

    // A run without its session, and no --session: the error says how to give one.
    std::fs::rename(run.join("session"), tmp.path().join("session")).unwrap();
    let err = bin()
        .args(["navigate", "--run"])
        .arg(run.join("A"))
        .arg(&utterance)
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&err.stderr);
    assert!(
        !err.status.success() && text.contains("--keep-session"),
        "{text}"
    );
    ok(bin()
        .args(["navigate", "--run"])
        .arg(run.join("A"))
        .arg("--session")
        .arg(tmp.path().join("session"))
        .arg(&utterance)
        .arg("--png")
        .arg(&png));
}
