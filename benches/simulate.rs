//! Simulator benchmarks (issue 2): 360-beam scans on the office world, one frame of the
//! stepping simulator, the default scenario read and validated (and the distance
//! transform of its raster, most of that), the default tour's path planning, and the
//! whole default session (simulation alone, and simulation plus writing the directory).
//!
//! `cargo bench --bench simulate`

use spcoslam::grid::distance_transform;
use spcoslam::math::Pose2;
use spcoslam::sensors::LidarConfig;
use spcoslam::session::write_session;
use spcoslam::sim::{
    exact_scan, fan, occupancy, plan_tour, simulate, Command, Scenario, Scene, Sim,
    RASTER_RESOLUTION,
};

fn main() {
    divan::main();
}

fn quiet(_: &str, _: usize, _: usize) {}

/// The office world's scene, and the `k`-th of the corridor poses the scans are cast from.
fn corridor() -> (Scene, impl FnMut() -> Pose2) {
    let scenario = Scenario::embedded_default().unwrap();
    let scene = Scene::new(
        &scenario.world.obstacles,
        scenario.robot.radius,
        scenario.world.start,
    );
    let mut k = 0u32;
    let next = move || {
        k = k.wrapping_add(1);
        Pose2::new(3.0 + f64::from(k % 200) * 0.12, 9.5, f64::from(k) * 0.01)
    };
    (scene, next)
}

/// One 360-beam scan from a pose in the office corridor (divan reports time per scan),
/// through the simulator's ray kernel (`sim::rays`).
#[divan::bench]
fn scan_360_beams(bencher: divan::Bencher) {
    let (scene, mut next) = corridor();
    let lidar = LidarConfig::default();
    bencher.bench_local(|| divan::black_box(exact_scan(&scene, &next(), &lidar)));
}

/// The same scans through rapier's query pipeline, which the kernel equals bit for bit.
#[divan::bench]
fn scan_360_beams_through_rapier(bencher: divan::Bencher) {
    let (scene, mut next) = corridor();
    let lidar = LidarConfig::default();
    bencher.bench_local(|| {
        let rays = fan(&next(), &lidar);
        divan::black_box(scene.cast_rays_through_rapier(&rays, lidar.max_range))
    });
}

/// One frame of the stepping simulator on the office world (issue 25): the robot turning
/// on the spot in the corridor, each frame its odometry noise and a 360-beam scan.
#[divan::bench]
fn sim_step(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let mut sim = Sim::new(scenario).unwrap();
    let turn = Command {
        linear: 0.0,
        angular: 0.5,
    };
    bencher.bench_local(|| divan::black_box(sim.step(turn).unwrap()));
}

/// The embedded default scenario and its world parsed and validated (every place reachable:
/// one raster and its distance transform per layout).
#[divan::bench(sample_count = 50)]
fn load_default_scenario() -> Scenario {
    Scenario::embedded_default().unwrap()
}

/// The distance transform of the office world's raster at 5 cm (600 × 400 cells).
#[divan::bench(sample_count = 50)]
fn distance_transform_of_the_office(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let world = &scenario.world;
    let raster = occupancy(world, &vec![true; world.obstacles.len()], RASTER_RESOLUTION);
    bencher.bench_local(|| distance_transform(divan::black_box(&raster)));
}

/// The default tour's 50 legs planned (A* and shortcutting, legs in parallel).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn plan_default_tour(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    bencher.bench_local(|| divan::black_box(plan_tour(&scenario, &quiet).unwrap()));
}

/// The whole default session, in memory.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn simulate_default_session(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    bencher.bench_local(|| divan::black_box(simulate(&scenario, &quiet).unwrap()));
}

/// The whole default session, simulated and written to a directory.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn simulate_and_write_default_session(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let dir = tempfile::tempdir().unwrap();
    bencher.bench_local(|| {
        let session = simulate(&scenario, &quiet).unwrap();
        write_session(&session, &dir.path().join("s"), true).unwrap()
    });
}
