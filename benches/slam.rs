//! SLAM benchmark (issue 4): one filter update with 30 particles and 360 beams, on a
//! simulated office session after 40 updates (maps of a few rooms, shared patches).
//!
//! `cargo bench --bench slam`. Whole runs report median and p95 update times too:
//! `spcoslam slam --log ../shared/data/mit-csail/mit-csail.clf --out runs/mit`.

use spcoslam::sim::{simulate, Scenario};
use spcoslam::slam::{ParticleFilter, SlamParams};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 30, sample_size = 1)]
fn update_30_particles_360_beams(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().unwrap();
    let session = simulate(&scenario, &|_, _, _| {}).unwrap();
    let mut filter =
        ParticleFilter::for_lidar(SlamParams::default(), &session.meta.lidar, 1).unwrap();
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
