//! SLAM benchmark (issue 4): one filter update with 30 particles and 360 beams, on a
//! simulated office session after 40 updates (maps of a few rooms, shared patches).
//!
//! `cargo bench --bench slam`. Whole runs report median and p95 update times too:
//! `spcoslam slam --log ../shared/data/mit-csail/mit-csail.clf --out runs/mit`.

use spcoslam::io::carmen::LaserGeometry;
use spcoslam::math::Pose2;
use spcoslam::sim::{simulate, Scenario};
use spcoslam::slam::{ParticleFilter, SlamParams};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 30, sample_size = 1)]
fn update_30_particles_360_beams(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let l = &session.meta.lidar;
    let geometry = LaserGeometry {
        start_angle: l.min_angle(),
        increment: l.increment(),
        max_range: l.max_range,
    };
    let mut filter = ParticleFilter::new(
        SlamParams::default(),
        geometry,
        l.beams,
        Pose2::default(),
        1,
    )
    .unwrap();
    let mut frames = session.observations.iter();
    let mut next = None;
    while filter.stats().updates < 40 {
        let Some(o) = frames.next() else { break };
        if filter.needs_update(&o.odometry) {
            filter.update(o.odometry, &o.ranges).unwrap();
            filter.resample_if_needed();
        }
    }
    for o in frames.by_ref() {
        if filter.needs_update(&o.odometry) {
            next = Some(o);
            break;
        }
    }
    let o = next.expect("a further update");
    bencher
        .with_inputs(|| filter.clone())
        .bench_local_values(|mut f| {
            f.update(o.odometry, &o.ranges).unwrap();
            f.resample_if_needed();
            f
        });
}
