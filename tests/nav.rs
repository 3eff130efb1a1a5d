//! Issue 25: driving to a goal on the robot's own map, in the simulated world.

use spcoslam::math::Pose2;
use spcoslam::nav::{
    drive_to, free_space, Drive, FilterTracker, Localizer, NavLimits, Outcome, Tracker,
};
use spcoslam::sim::{simulate, Scenario, Sim};
use spcoslam::slam::{map_along, OccupancyMap, SlamParams};

mod common;

/// Two rooms, 10 × 6 m inside walls, joined by a door: the wall at x = 5 stands from
/// y = 0 to 4.
const WORLD: &str = r#"name = "two-rooms"
[bounds]
min = [-0.5, -0.5]
max = [10.5, 6.5]
[start]
position = [2.0, 3.0]
[[walls]]
from = [0.0, 0.0]
to = [10.0, 0.0]
[[walls]]
from = [10.0, 0.0]
to = [10.0, 6.0]
[[walls]]
from = [10.0, 6.0]
to = [0.0, 6.0]
[[walls]]
from = [0.0, 6.0]
to = [0.0, 0.0]
[[walls]]
from = [5.0, 0.0]
to = [5.0, 4.0]
[[places]]
id = "west"
name = "koko"
category = "room"
center = [2.0, 3.0]
size = [1.0, 1.0]
[[places]]
id = "east"
name = "soko"
category = "room"
center = [8.0, 2.0]
size = [1.0, 1.0]
"#;

/// The scenario on the two rooms, its session, and the map a perfect mapper would have
/// made of it: every scan integrated at its true pose.
fn mapped() -> (
    tempfile::TempDir,
    Scenario,
    spcoslam::session::Session,
    OccupancyMap,
) {
    let dir = common::workdir(&[
        ("world.toml", WORLD),
        (
            "scenario.toml",
            "world = \"world.toml\"\nseed = 3\nsteps = 4\ntour = [\"east\", \"west\"]\n",
        ),
    ]);
    let scenario = Scenario::load(&dir.path().join("scenario.toml")).unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let map = map_of(&scenario, &session, 0..session.observations.len());
    (dir, scenario, session, map)
}

/// A simulator with the robot where the session left it.
fn resumed(scenario: &Scenario, session: &spcoslam::session::Session) -> Sim {
    let mut sim = Sim::new(scenario.clone()).unwrap();
    let last = session.observations.len() - 1;
    let (pose, odometry) = (
        session.truth.poses[last],
        session.observations[last].odometry,
    );
    sim.resume(last, pose, odometry, scenario.steps).unwrap();
    sim
}

#[test]
fn a_drive_through_the_door_arrives_in_the_other_room() {
    let (_dir, scenario, session, map) = mapped();
    let params = SlamParams::default();
    let mut sim = resumed(&scenario, &session);
    let start = sim.true_pose();
    assert!(start.x < 5.0, "the tour ends in the west room: {start:?}");
    let odometry = session.observations.last().unwrap().odometry;
    let mut localizer = Localizer::new(&map, params, &scenario.lidar, start, odometry);
    let clearance = scenario.robot.radius + scenario.robot.margin;
    let free = free_space(&map, params.occupied_threshold, clearance);
    let drive = drive_to(
        &mut sim,
        &mut localizer,
        &free,
        Some([8.0, 2.0]),
        &NavLimits::default(),
    );
    assert_eq!(drive.outcome, Outcome::Stopped, "{drive:?}");
    assert_eq!(
        (drive.bumps, drive.stops),
        (0, 0),
        "on a right map, no block"
    );
    let end = sim.true_pose();
    assert!((end.x - 8.0).hypot(end.y - 2.0) < 0.3, "stopped at {end:?}");
    // Through the door: the path rises above the wall's end at y = 4.
    assert!(drive
        .poses
        .iter()
        .any(|p| (p.x - 5.0).abs() < 0.3 && p.y > 4.0));
    let straight = (8.0 - start.x).hypot(2.0 - start.y);
    assert!(
        drive.length() > straight + 1.0,
        "{} m driven",
        drive.length()
    );
    assert!(
        drive.length() < 2.0 * straight + 4.0,
        "{} m driven",
        drive.length()
    );
    // The estimate stayed with the truth.
    assert!((localizer.pose().x - end.x).hypot(localizer.pose().y - end.y) < 0.1);
}

#[test]
fn a_goal_the_map_does_not_let_the_robot_reach_is_an_outcome_not_a_hang() {
    let (_dir, scenario, session, map) = mapped();
    let params = SlamParams::default();
    let odometry = session.observations.last().unwrap().odometry;
    let clearance = scenario.robot.radius + scenario.robot.margin;
    let free = free_space(&map, params.occupied_threshold, clearance);
    let mut sim = resumed(&scenario, &session);
    let start = sim.true_pose();
    let mut localizer = Localizer::new(&map, params, &scenario.lidar, start, odometry);
    let limits = NavLimits::default();
    // Outside anything the map has seen.
    let far = drive_to(&mut sim, &mut localizer, &free, Some([40.0, 40.0]), &limits);
    assert_eq!((far.outcome, far.poses.len()), (Outcome::Unreachable, 1));
    let none = drive_to(&mut sim, &mut localizer, &free, None, &limits);
    assert_eq!(none.outcome, Outcome::NoGoal);
    // A map on which the door is shut: the other room is there but cannot be reached.
    let mut shut = free.clone();
    let g = shut.clearance.geometry;
    for j in 0..g.height {
        for i in 0..g.width {
            let [x, y] = g.center_of(i, j);
            if (x - 5.0).abs() < 0.3 && y >= 3.9 {
                shut.clearance.cells[g.index(i, j)] = 0.0;
            }
        }
    }
    let blocked = drive_to(&mut sim, &mut localizer, &shut, Some([8.0, 2.0]), &limits);
    // Known unreachable before a single frame is driven.
    assert_eq!(
        (blocked.outcome, blocked.poses.len()),
        (Outcome::Unreachable, 1)
    );
    // A limit of one second is a time-out, not a hang.
    let short = NavLimits {
        seconds: 1.0,
        ..limits
    };
    let timed = drive_to(&mut sim, &mut localizer, &free, Some([8.0, 2.0]), &short);
    assert_eq!(timed.outcome, Outcome::TimedOut);
    assert!(timed.seconds <= 1.0 + 1e-9);
}

/// The map a perfect mapper makes of the frames `frames` of `session`: every beam of each
/// scan integrated at its true pose.
fn map_of(
    scenario: &Scenario,
    session: &spcoslam::session::Session,
    frames: std::ops::Range<usize>,
) -> OccupancyMap {
    let params = SlamParams {
        beam_stride: 1,
        ..SlamParams::default()
    };
    let scans = frames.map(|k| {
        (
            session.truth.poses[k],
            session.observations[k].ranges.as_slice(),
        )
    });
    map_along(scans, &params, &scenario.lidar)
}

/// `new-room.toml` (the lobby's door is a wall until step 30), its session, and a drive's
/// start where step 29 was taught, the door still shut then.
struct NewRoom {
    scenario: Scenario,
    session: spcoslam::session::Session,
    lobby: spcoslam::sim::Rect,
    /// The lobby's centre.
    goal: [f64; 2],
    /// The frame of step 29, and the true pose and odometry there.
    before: usize,
    start: Pose2,
    odometry: Pose2,
}

impl NewRoom {
    /// Drives from the start to the lobby's centre on `map`, in the world of teaching
    /// step `step`, by scan matching on that map: the drive and where it truly ended.
    fn drive_on(&self, map: &OccupancyMap, step: usize) -> (Drive, Pose2) {
        let (scenario, params) = (&self.scenario, SlamParams::default());
        let mut sim = Sim::new(scenario.clone()).unwrap();
        sim.resume(self.before, self.start, self.odometry, step)
            .unwrap();
        let lidar = &scenario.lidar;
        let mut localizer = Localizer::new(map, params, lidar, self.start, self.odometry);
        let clearance = scenario.robot.radius + scenario.robot.margin;
        let free = free_space(map, params.occupied_threshold, clearance);
        let limits = NavLimits::default();
        let drive = drive_to(&mut sim, &mut localizer, &free, Some(self.goal), &limits);
        (drive, sim.true_pose())
    }
}

fn new_room() -> NewRoom {
    let scenario = Scenario::embedded("scenarios/new-room.toml").unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let lobby = scenario
        .world
        .places
        .iter()
        .find(|p| p.id == "lobby")
        .unwrap()
        .rect;
    let goal = [
        (lobby.min[0] + lobby.max[0]) / 2.0,
        (lobby.min[1] + lobby.max[1]) / 2.0,
    ];
    let before = session.truth.events[28].frame;
    let (start, odometry) = (
        session.truth.poses[before],
        session.observations[before].odometry,
    );
    NewRoom {
        scenario,
        session,
        lobby,
        goal,
        before,
        start,
        odometry,
    }
}

/// In a world that changes (`new-room.toml`: the lobby's door is a wall until step 30),
/// a goal behind the opened door is reachable only on a map that has seen it open.
#[test]
fn a_goal_behind_a_door_that_opened_is_reached_only_on_a_map_that_saw_it_open() {
    let room = new_room();
    let NewRoom {
        scenario,
        session,
        lobby,
        before,
        ..
    } = &room;
    let shut = map_of(scenario, session, 0..before + 1);
    let (old, _) = room.drive_on(&shut, scenario.steps);
    assert_eq!(old.outcome, Outcome::Unreachable, "{old:?}");
    let open = map_of(scenario, session, 0..session.observations.len());
    let (new, end) = room.drive_on(&open, scenario.steps);
    assert_eq!((new.outcome, new.bumps), (Outcome::Stopped, 0), "{new:?}");
    assert!(lobby.contains([end.x, end.y]), "stopped at {end:?}");
}

/// A map that is wrong — the door open on it while in the world it is still a wall —
/// sends the robot at the wall: the lidar sees it in the way and the robot stops short
/// (safety stops), backs off and replans, and gives up, without ever touching it.
#[test]
fn a_wall_the_map_does_not_show_is_met_with_safety_stops_not_bumps() {
    let room = new_room();
    let NewRoom {
        scenario,
        session,
        lobby,
        ..
    } = &room;
    let open = map_of(scenario, session, 0..session.observations.len());
    // The world of step 29: the door is shut.
    let (drive, end) = room.drive_on(&open, 29);
    assert_eq!(drive.outcome, Outcome::Blocked, "{drive:?}");
    assert_eq!(drive.bumps, 0, "{drive:?}");
    assert_eq!(drive.stops, NavLimits::default().blocks + 1);
    assert!(!lobby.contains([end.x, end.y]), "stopped at {end:?}");
}

/// The SLAM filter kept running from the learned map keeps the pose as well as the
/// scan-matching localizer through the door: it arrives, never bumps, and its estimate
/// stays with the truth.
#[test]
fn the_filter_kept_running_drives_through_the_door_too() {
    let (_dir, scenario, session, map) = mapped();
    let params = SlamParams {
        particles: 5,
        ..SlamParams::default()
    };
    let mut sim = resumed(&scenario, &session);
    let start = sim.true_pose();
    let odometry = session.observations.last().unwrap().odometry;
    let mut filter =
        FilterTracker::new(params, &scenario.lidar, (3, 1), (&map, start, odometry)).unwrap();
    let clearance = scenario.robot.radius + scenario.robot.margin;
    let free = free_space(&map, params.occupied_threshold, clearance);
    let limits = NavLimits::default();
    let drive = drive_to(&mut sim, &mut filter, &free, Some([8.0, 2.0]), &limits);
    assert_eq!(drive.outcome, Outcome::Stopped, "{drive:?}");
    assert_eq!((drive.bumps, drive.stops), (0, 0));
    let end = sim.true_pose();
    assert!((end.x - 8.0).hypot(end.y - 2.0) < 0.3, "stopped at {end:?}");
    let estimate = filter.pose();
    assert!(
        (estimate.x - end.x).hypot(estimate.y - end.y) < 0.1,
        "{estimate:?}"
    );
}
