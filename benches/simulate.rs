//! Simulator benchmarks (issue 2): 360-beam scans on the office world, one frame of the
//! stepping simulator, and the whole default session (simulation alone, and simulation
//! plus writing the directory).
//!
//! `cargo bench --bench simulate`

use spcoslam::math::Pose2;
use spcoslam::sensors::LidarConfig;
use spcoslam::session::write_session;
use spcoslam::sim::{exact_scan, simulate, Command, Scenario, Scene, Sim};

fn main() {
    divan::main();
}

fn quiet(_: &str, _: usize, _: usize) {}

/// One 360-beam scan from a pose in the office corridor (divan reports time per scan).
#[divan::bench]
fn scan_360_beams(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let scene = Scene::new(
        &scenario.world.obstacles,
        scenario.robot.radius,
        scenario.world.start,
    );
    let lidar = LidarConfig::default();
    let mut k = 0u32;
    bencher.bench_local(|| {
        k = k.wrapping_add(1);
        let pose = Pose2::new(3.0 + f64::from(k % 200) * 0.12, 9.5, f64::from(k) * 0.01);
        divan::black_box(exact_scan(&scene, &pose, &lidar))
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
