//! Issue 28's large-loop scenario (`scenarios/ring.toml`): three laps of a 152 m ring of
//! corridors with odometry that reads travel 2 % long and drifts 0.005 rad per metre.

use spcoslam::eval::ate::ate_rmse;
use spcoslam::math::Pose2;
use spcoslam::sim::{simulate, Scenario};
use spcoslam::slam::{run_scans, session_scans, ParticleFilter, SlamParams};
use std::ops::ControlFlow;
use std::path::Path;

#[test]
fn the_filter_closes_the_ring_where_odometry_drifts_metres() {
    let scenario = Scenario::load(Path::new("scenarios/ring.toml")).unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let filter = ParticleFilter::for_lidar(SlamParams::default(), &session.meta.lidar, 1).unwrap();
    let scans = session_scans(&session.observations);
    let out = run_scans(filter, &scans, &|_, _| ControlFlow::Continue(())).unwrap();
    let estimate: Vec<Pose2> = out.scan_poses.iter().map(|(_, p)| *p).collect();
    let odometry: Vec<Pose2> = session.observations.iter().map(|o| o.odometry).collect();
    let slam = ate_rmse(&estimate, &session.truth.poses);
    let odo = ate_rmse(&odometry, &session.truth.poses);
    // Measured with filter seeds 1–5: 0.063–0.129 m (0.115–0.169 without the loop search
    // and the odometry fits), odometry 18.2 m (README, SLAM).
    // The bound is loose: a ring that fails to close is metres off.
    assert!(
        odo > 10.0,
        "the odometry should drift by metres (ATE {odo} m)"
    );
    assert!(slam < 0.3, "SLAM ATE {slam} m against odometry {odo} m");
}
