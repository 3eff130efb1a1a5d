//! Issue 7: worlds that change during a session.

mod common;

use spcoslam::rng::{stream, Channel};
use spcoslam::session::Session;
use spcoslam::sim::{exact_scan, noisy_scan, plan_path, simulate, Scenario, Scene};

fn quiet(_: &str, _: usize, _: usize) {}

/// `scenarios/new-room.toml`: the lobby's door is a wall until step 30.
fn new_room() -> Scenario {
    Scenario::embedded("scenarios/new-room.toml").unwrap()
}

#[test]
fn a_removed_wall_is_gone_for_planning_and_the_truth_map_from_its_step_on() {
    let scenario = new_room();
    let door = scenario.world.obstacle_index("lobby-door").unwrap();
    let lobby = scenario.world.place_index("lobby").unwrap();
    let (before, after) = (scenario.phase_at(29), scenario.phase_at(30));
    assert!(before.layout[door] && !after.layout[door]);
    assert_eq!(scenario.phase_at(60).layout, after.layout);
    // The lobby can be planned to only once the door is open.
    assert!(before.terrain.goals[lobby].is_empty());
    let goal = after.terrain.goals[lobby][0];
    let corridor = [27.6, 9.5];
    assert!(plan_path(&before.terrain.free, corridor, goal).is_none());
    assert!(plan_path(&after.terrain.free, corridor, goal).is_some());
    // The door's cells are occupied before and free after (the truth map is the final).
    let g = before.terrain.occupancy.geometry;
    let (i, j) = g.cell_of([27.6, 8.0]).unwrap();
    assert!(*before.terrain.occupancy.get(i, j) && !*after.terrain.occupancy.get(i, j));
    let session = simulate(&scenario, &quiet).unwrap();
    assert_eq!(session.truth.map.cells, after.terrain.occupancy.cells);
    // The lobby is taught, and only after the door opens.
    let lobby_steps: Vec<usize> = session
        .truth
        .events
        .iter()
        .filter(|e| e.place == "lobby")
        .map(|e| e.step)
        .collect();
    assert!(!lobby_steps.is_empty() && lobby_steps.iter().all(|&s| s >= 30));
}

#[test]
fn the_lidar_sees_the_layout_of_each_frame() {
    let scenario = new_room();
    let session = simulate(&scenario, &quiet).unwrap();
    // The first frame driven towards step 30 is the first in the new layout.
    let change_frame = session.truth.events[28].frame + 1;
    let lidar = &scenario.lidar;
    let mut scenes: Vec<Scene> = [29, 30]
        .iter()
        .map(|&step| {
            let mut scene = Scene::new(&scenario.world.obstacles, 0.2, scenario.world.start);
            scene.set_layout(&scenario.phase_at(step).layout);
            scene
        })
        .collect();
    let scan = |scene: &mut Scene, frame: usize| {
        let pose = session.truth.poses[frame];
        scene.set_robot_pose(&pose);
        let mut rng = stream(scenario.seed, Channel::Lidar, frame as u64);
        noisy_scan(&exact_scan(scene, &pose, lidar), lidar, &mut rng)
    };
    // Every frame's scan is the one of its own layout.
    let frames = session.observations.len();
    let mut differ = 0;
    for frame in (0..frames)
        .step_by(97)
        .chain([change_frame - 1, change_frame])
    {
        let own = usize::from(frame >= change_frame);
        let ranges = &session.observations[frame].ranges;
        assert_eq!(&scan(&mut scenes[own], frame), ranges, "frame {frame}");
        differ += usize::from(&scan(&mut scenes[1 - own], frame) != ranges);
    }
    // ... and not the other's, wherever the door is in view.
    assert!(differ > 0);
}

#[test]
fn a_plus_learns_the_new_names_of_renamed_places() {
    use spcoslam::eval::place_recognition::recognition_rates_of;
    let (session, learned) = learn_rename(None);
    let last = session.meta.steps;
    let record = &learned.steps[last - 1];
    // The queries of the names given at step 30 (the renamed places' new names).
    let renamed = |q: usize| session.truth.queries[q].held.is_some_and(|h| h[0] == 30);
    assert_eq!(
        (0..session.queries.len()).filter(|&q| renamed(q)).count(),
        2
    );
    let rates = recognition_rates_of(&session, last, &record.answers, &renamed);
    let prr = rates.current.unwrap();
    // Loose: at least one of the two renamed places is found by its new name.
    assert!(prr >= 0.5, "PRR of the renamed places' new names {prr}");
}

#[test]
fn a_plus_learns_the_same_twice_past_a_rename() {
    // Six steps past the rename at step 30: A+ has forgotten and relearned by then.
    let ((_, a), (session, b)) = (learn_rename(Some(36)), learn_rename(Some(36)));
    let last = session.meta.steps;
    let (ra, rb) = (&a.steps[last - 1], &b.steps[last - 1]);
    assert_eq!(ra.window, rb.window);
    assert_eq!(
        spcoslam::engine::labels_at(&a.steps, last - 1, ra.best),
        spcoslam::engine::labels_at(&b.steps, last - 1, rb.best)
    );
    assert_eq!(ra.answers, rb.answers);
}

/// `scenarios/rename.toml` (its first `steps` steps, if given) simulated and learned by
/// A+ with 8 particles.
fn learn_rename(steps: Option<usize>) -> (Session, spcoslam::engine::Learned) {
    use spcoslam::engine::{learn, EngineParams, Method};
    let mut scenario = Scenario::embedded("scenarios/rename.toml").unwrap();
    if let Some(steps) = steps {
        scenario.steps = steps;
    }
    let session = simulate(&scenario, &quiet).unwrap();
    let mut params = EngineParams::with_seed(scenario.seed);
    params.slam.particles = 8;
    let learned = learn(&session, Method::APlus, &params, &|_, _| {}).unwrap();
    (session, learned)
}

#[test]
fn world_render_draws_a_scenarios_changing_walls_and_refuses_another_world() {
    let dir = tempfile::tempdir().unwrap();
    let render = |world: &str, scenario: &str, png: &str| {
        common::bin()
            .args(["world", "render", world, "--scenario", scenario, "--png"])
            .arg(dir.path().join(png))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    // Pixels of the colour of walls and boxes that change (the lobby door of new-room).
    let changing = |png: &str| {
        let file = std::fs::File::open(dir.path().join(png)).unwrap();
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let step = info.color_type.samples();
        buf[..info.buffer_size()]
            .chunks(step)
            .filter(|p| p[..3] == [230, 120, 0])
            .count()
    };
    // A scenario that adds a wall to its world (it was refused: "its world is not").
    let out = render("worlds/office.toml", "scenarios/new-room.toml", "room.png");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(changing("room.png") > 50);
    let out = render("worlds/office.toml", "scenarios/office.toml", "office.png");
    assert!(out.status.success());
    assert_eq!(changing("office.png"), 0);
    let out = render("worlds/apartment.toml", "scenarios/office.toml", "x.png");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("its world is"),
        "{err}"
    );
}
