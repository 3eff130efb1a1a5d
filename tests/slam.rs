//! Issue 4: the SLAM filter — localization, map update, determinism across thread
//! counts, accuracy on a simulated session, bad input.

use spcoslam::config::SourceFile;
use spcoslam::eval::ate::ate_rmse;
use spcoslam::io::map_server::{FREE, OCCUPIED, UNKNOWN};
use spcoslam::math::Pose2;
use spcoslam::sensors::{LaserGeometry, LidarConfig};
use spcoslam::session::Session;
use spcoslam::sim::{exact_scan, simulate, Scene, World};

mod common;
use spcoslam::slam::{
    integrate_scan, map_server_grid, run_scans, session_scans, BeamModel, BeamTable, Likelihood,
    OccupancyMap, ParticleFilter, PreparedScan, SlamParams,
};

fn lidar() -> LidarConfig {
    LidarConfig {
        beams: 360,
        fov_deg: 360.0,
        max_range: 20.0,
        range_sigma: 0.0,
        ..LidarConfig::default()
    }
}

fn as_f32(r: &[f64]) -> Vec<f32> {
    r.iter().map(|&v| v as f32).collect()
}

/// A rectangular room with a few obstacles.
fn box_room() -> World {
    World::from_source(&SourceFile::read(std::path::Path::new("tests/data/box-room.toml")).unwrap())
        .unwrap()
}

#[test]
fn localization_in_a_known_map_converges_to_the_true_pose() {
    let world = box_room();
    let l = lidar();
    let p = SlamParams::default();
    let table = BeamTable::new(l.geometry(), l.beams);
    let model = BeamModel::new(&p);
    // Map the room from three known poses, then localize a fourth scan.
    let mut map = OccupancyMap::new(p.resolution, p.occupied_threshold);
    let scene = Scene::new(&world.obstacles, 0.2, world.start);
    for pose in [
        Pose2::new(3.0, 3.0, 0.0),
        Pose2::new(6.0, 2.0, 1.0),
        Pose2::new(7.5, 4.5, -2.0),
    ] {
        let scan = PreparedScan::new(
            &as_f32(&exact_scan(&scene, &pose, &l)),
            &table,
            &Pose2::default(),
            p.usable_range,
            1,
        );
        integrate_scan(&mut map, &pose, &scan);
    }
    let truth = Pose2::new(5.2, 3.4, 0.4);
    let scan = PreparedScan::new(
        &as_f32(&exact_scan(&scene, &truth, &l)),
        &table,
        &Pose2::default(),
        p.usable_range,
        p.beam_stride,
    );
    let likelihood = Likelihood::new(&map, &scan, &model);
    for start in [
        Pose2::new(5.3, 3.35, 0.45),
        Pose2::new(5.1, 3.5, 0.33),
        Pose2::new(5.25, 3.3, 0.4),
    ] {
        let m = likelihood.scan_matching(start, &p);
        let e = truth.between(&m.pose);
        assert!(
            e.translation_norm() < 0.02 && e.theta.abs() < 0.01,
            "from {start:?}: {:?}",
            m.pose
        );
        assert!(m.matched > 0.9);
    }
}

/// The box room mapped from one exact scan of `l` at a known pose, with the laser's
/// beam table, the beam model and the scene for further scans.
struct MappedRoom {
    map: OccupancyMap,
    table: BeamTable,
    model: BeamModel,
    scene: Scene,
}

impl MappedRoom {
    fn new(pose: &Pose2, l: &LidarConfig, p: &SlamParams) -> Self {
        let world = box_room();
        let table = BeamTable::new(l.geometry(), l.beams);
        let scene = Scene::new(&world.obstacles, 0.2, world.start);
        let mut map = OccupancyMap::new(p.resolution, p.occupied_threshold);
        let ranges = as_f32(&exact_scan(&scene, pose, l));
        let scan = PreparedScan::new(&ranges, &table, &Pose2::default(), p.usable_range, 1);
        integrate_scan(&mut map, pose, &scan);
        Self {
            map,
            table,
            model: BeamModel::new(p),
            scene,
        }
    }

    /// `ranges` prepared for matching in this room, every `stride`-th beam.
    fn prepare(&self, ranges: &[f32], p: &SlamParams, stride: usize) -> PreparedScan {
        PreparedScan::new(
            ranges,
            &self.table,
            &Pose2::default(),
            p.usable_range,
            stride,
        )
    }
}

#[test]
fn a_bounded_evaluation_answers_exactly_whether_the_likelihood_exceeds_the_bound() {
    let l = lidar();
    let p = SlamParams::default();
    let mapped = Pose2::new(4.0, 3.0, 0.2);
    let room = MappedRoom::new(&mapped, &l, &p);
    let ranges = as_f32(&exact_scan(&room.scene, &Pose2::new(4.1, 3.05, 0.25), &l));
    let observed = room.prepare(&ranges, &p, p.beam_stride);
    let likelihood = Likelihood::new(&room.map, &observed, &room.model);
    for x in [
        Pose2::new(4.1, 3.05, 0.25),
        Pose2::new(4.0, 3.0, 0.2),
        Pose2::new(4.6, 2.5, 0.9),
    ] {
        let (full, matched) = likelihood.evaluate(&x);
        assert!(full.is_finite());
        for bound in [full - 50.0, full - 1e-6, full, full + 1e-6, full + 50.0] {
            let bounded = likelihood.evaluate_above(&x, bound);
            if full > bound {
                assert_eq!(bounded, Some((full, matched)), "bound {bound}");
            } else {
                assert_eq!(bounded, None, "bound {bound}");
            }
        }
    }
}

#[test]
fn a_scan_without_returns_stops_the_hill_climb_where_it_started() {
    // Every beam reads the maximum range (nothing within reach, as on the sparse-lidar
    // scenario): no beam enters the likelihood, so no move may count as an improvement.
    let l = lidar();
    let p = SlamParams::default();
    let mapped = Pose2::new(4.0, 3.0, 0.2);
    let room = MappedRoom::new(&mapped, &l, &p);
    let empty = vec![l.max_range as f32; l.beams];
    let scan = room.prepare(&empty, &p, 1);
    assert!(scan.likelihood_points.is_empty());
    let likelihood = Likelihood::new(&room.map, &scan, &room.model);
    assert_eq!(likelihood.evaluate(&mapped), (0.0, 0.0));
    assert_eq!(likelihood.evaluate_above(&mapped, 0.0), None);
    assert_eq!(likelihood.evaluate_above(&mapped, -1.0), Some((0.0, 0.0)));
    let m = likelihood.scan_matching(mapped, &p);
    assert_eq!(m.pose, mapped);
    assert_eq!(m.matched, 0.0);
}

#[test]
fn a_synthetic_scan_marks_free_and_occupied_cells() {
    // A wall 2 m ahead across the whole field of view of a 90° laser.
    let g = LaserGeometry {
        start_angle: -std::f64::consts::FRAC_PI_4,
        increment: std::f64::consts::FRAC_PI_2 / 90.0,
        max_range: 10.0,
    };
    let table = BeamTable::new(g, 91);
    let ranges: Vec<f32> = (0..91)
        .map(|k| (2.0 / (g.start_angle + k as f64 * g.increment).cos()) as f32)
        .collect();
    let p = SlamParams::default();
    let scan = PreparedScan::new(&ranges, &table, &Pose2::default(), p.usable_range, 1);
    let mut map = OccupancyMap::new(0.05, 0.25);
    integrate_scan(&mut map, &Pose2::new(0.025, 0.025, 0.0), &scan);
    let grid = map_server_grid(&map, 0.25);
    // Outside the grid counts as unknown.
    let at = |x: f64, y: f64| grid.at([x, y]).copied().unwrap_or(UNKNOWN);
    for x in [0.3, 1.0, 1.9] {
        assert_eq!(at(x, 0.0), FREE, "x = {x}");
    }
    // The wall face x = 2.025 lies in the cell [2.0, 2.05).
    for y in [-1.5, -0.6, 0.0, 0.7, 1.5] {
        assert_eq!(at(2.03, y), OCCUPIED, "y = {y}");
    }
    // Behind the wall and outside the field of view nothing is known.
    assert_ne!(at(2.5, 0.0), FREE);
    assert_eq!(at(-1.0, 0.0), UNKNOWN);
}

#[test]
fn no_return_readings_are_ignored() {
    let g = LaserGeometry {
        start_angle: 0.0,
        increment: 0.1,
        max_range: 10.0,
    };
    let table = BeamTable::new(g, 6);
    let ranges = [f32::NAN, f32::INFINITY, 0.0, 10.0, 12.0, 3.0];
    let scan = PreparedScan::new(&ranges, &table, &Pose2::default(), 30.0, 1);
    assert_eq!(scan.points.len(), 1);
    assert!((scan.points[0][0] - 3.0 * 0.5f64.cos()).abs() < 1e-12);
}

fn session(steps: usize, seed: u64) -> Session {
    let scenario = common::office_scenario(&format!("seed = {seed}\nsteps = {steps}\n"));
    simulate(&scenario, &|_, _, _| {}).unwrap()
}

fn run(session: &Session, particles: usize) -> spcoslam::slam::RunOutput {
    let l = &session.meta.lidar;
    let params = SlamParams {
        particles,
        ..SlamParams::default()
    };
    let filter = ParticleFilter::for_lidar(params, l, 7).unwrap();
    run_scans(filter, &session_scans(&session.observations), &|_, _| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap()
}

#[test]
fn output_is_identical_with_one_and_two_threads() {
    let s = session(2, 3);
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| run(&s, 8));
    let b = pool(2).install(|| run(&s, 8));
    assert!(
        a.scan_poses == b.scan_poses,
        "paths differ between 1 and 2 threads"
    );
    assert!(a.online == b.online);
    assert_eq!(a.stats, b.stats);
}

#[test]
fn on_a_simulated_session_the_best_path_beats_odometry_by_far() {
    let s = session(6, 11);
    let out = run(&s, 30);
    let estimate: Vec<Pose2> = out.scan_poses.iter().map(|(_, p)| *p).collect();
    let odometry: Vec<Pose2> = s.observations.iter().map(|o| o.odometry).collect();
    let (slam, odo) = (
        ate_rmse(&estimate, &s.truth.poses),
        ate_rmse(&odometry, &s.truth.poses),
    );
    eprintln!("ATE: slam {slam:.4} m, odometry {odo:.4} m");
    assert!(odo > 0.5, "odometry should drift (ATE {odo})");
    assert!(
        slam < 0.1 && slam < odo / 10.0,
        "slam ATE {slam} vs odometry {odo}"
    );
    // Every teaching event forced an update.
    assert!(out.stats.updates >= 6);
}

#[test]
fn the_smoothing_step_moves_update_scans_little_and_towards_the_truth() {
    let s = session(6, 11);
    let out = run(&s, 30);
    let frame_of: std::collections::BTreeMap<u64, usize> = s
        .observations
        .iter()
        .enumerate()
        .map(|(k, o)| (o.time.to_bits(), k))
        .collect();
    let mut filtered = Vec::new();
    let mut smoothed = Vec::new();
    let mut truth = Vec::new();
    for (t, pose) in &out.update_poses {
        let k = frame_of[&t.to_bits()];
        filtered.push(*pose);
        smoothed.push(out.scan_poses[k].1);
        truth.push(s.truth.poses[k]);
    }
    let moved: Vec<f64> = filtered
        .iter()
        .zip(&smoothed)
        .map(|(a, b)| a.between(b).translation_norm())
        .collect();
    let most = moved.iter().copied().fold(0.0, f64::max);
    assert!(most > 0.0, "no update scan was localized again");
    // Two cells: a correction of the proposal's spread, not a relocation.
    assert!(most < 0.1, "an update scan moved {most} m");
    let (before, after) = (ate_rmse(&filtered, &truth), ate_rmse(&smoothed, &truth));
    eprintln!("ATE at the updates: filter {before:.4} m, smoothed {after:.4} m");
    assert!(
        after <= before,
        "smoothing {after} against the filter's {before}"
    );
}

#[test]
fn bad_parameters_are_refused() {
    let g = LaserGeometry {
        start_angle: 0.0,
        increment: 0.1,
        max_range: 10.0,
    };
    let zero = SlamParams {
        particles: 0,
        ..SlamParams::default()
    };
    let e = ParticleFilter::new(zero, g, 10, Pose2::default(), 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("particles"), "{e}");
    let flat = SlamParams {
        resolution: 0.0,
        ..SlamParams::default()
    };
    let e = ParticleFilter::new(flat, g, 10, Pose2::default(), 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("resolution") && e.contains("positive"), "{e}");
    let mut f = ParticleFilter::new(SlamParams::default(), g, 10, Pose2::default(), 1).unwrap();
    assert!(f.update(Pose2::default(), &[1.0; 9]).is_err());
}

#[test]
fn without_out_a_slam_run_goes_to_a_fresh_directory_named_by_its_input_and_seed() {
    let log: String = std::fs::read_to_string("../shared/data/mit-csail/mit-csail.clf")
        .expect("the MIT-CSAIL log in ../shared")
        .lines()
        .take(120)
        .map(|l| format!("{l}\n"))
        .collect();
    let dir = common::workdir(&[("small.clf", &log)]);
    let cwd = dir.path();
    for expected in ["small-seed3-slam", "small-seed3-slam-2"] {
        let (ok, err) =
            common::spcoslam("slam --log small.clf --particles 2 --seed 3 --quiet", cwd);
        assert!(ok, "{err}");
        assert!(err.contains(expected), "{err}");
        assert!(cwd.join("runs").join(expected).join("scans.tum").is_file());
    }
}
