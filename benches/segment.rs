//! Segmentation benchmark (issue 5): sweeps of the blocked Gibbs sampler over br-phono
//! (9790 utterances), read from `../shared/data/brent/` beside the checkout.
//!
//! `cargo bench --bench segment`

use spcoslam::lexicon::corpus::Corpus;
use spcoslam::lexicon::{
    segment_chain, Chains, OnlineOptions, OnlineSegmenter, SegmentOptions, SEARCH_CHAINS,
};
use spcoslam::rng::{stream, Channel};
use spcoslam::sim::{simulate, Scenario};
use spcoslam::speech::Lattice;
use std::sync::Arc;

fn main() {
    divan::main();
}

/// Times chain 0 of `options` over br-phono, if it is beside the checkout.
fn bench_chain(bencher: divan::Bencher, options: SegmentOptions) {
    let path = std::path::Path::new("../shared/data/brent/br-phono.txt");
    let Ok(corpus) = Corpus::read(path) else {
        eprintln!("br-phono.txt not found beside the checkout; nothing to measure");
        return;
    };
    bencher.bench_local(|| segment_chain(&corpus, &options, 0, &mut |_| {}));
}

/// Five plain sweeps of one chain (the first from an empty model, no rejuvenation);
/// divan reports time per run.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn five_sweeps_over_br_phono(bencher: divan::Bencher) {
    let options = SegmentOptions {
        iterations: 5,
        rejuvenation: 0,
        ..SegmentOptions::default()
    };
    bench_chain(bencher, options);
}

/// The first sweep of one chain with the default rejuvenation (2 utterances redone
/// after each one added).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn first_sweep_with_rejuvenation(bencher: divan::Bencher) {
    let options = SegmentOptions {
        iterations: 1,
        ..SegmentOptions::default()
    };
    bench_chain(bencher, options);
}

/// The default session's 50 teaching lattices.
fn session_lattices() -> Vec<Arc<Lattice>> {
    let scenario = Scenario::embedded_default().expect("the embedded scenario loads");
    let session = simulate(&scenario, &|_, _, _| {}).expect("the default session simulates");
    session
        .observations
        .iter()
        .filter_map(|o| o.teaching.as_ref())
        .map(|t| Arc::new(t.lattice.clone()))
        .collect()
}

/// A segmenter that has observed the first 49 lattices, and the 50th.
fn segmenter_at_step_49() -> (OnlineSegmenter, Arc<Lattice>) {
    let lattices = session_lattices();
    let mut s = OnlineSegmenter::new(OnlineOptions::syllables());
    for (t, l) in lattices[..49].iter().enumerate() {
        s.observe(l.clone(), &mut stream(1, Channel::Lexicon, t as u64));
    }
    (s, lattices[49].clone())
}

/// One online step at t = 50 with LAG = 10 and 2 sweeps over the window, on the default
/// session's lattices (one particle).
#[divan::bench(sample_count = 20, sample_size = 1)]
fn online_step_at_t50_lag10(bencher: divan::Bencher) {
    let (s, next) = segmenter_at_step_49();
    bencher
        .with_inputs(|| s.clone())
        .bench_local_values(|mut seg| {
            seg.observe(next.clone(), &mut stream(1, Channel::Lexicon, 49));
            seg
        });
}

/// Cloning the online segmenter after 49 lattices (what resampling a particle copies).
#[divan::bench(sample_count = 20)]
fn clone_online_segmenter_at_t49(bencher: divan::Bencher) {
    let (s, _) = segmenter_at_step_49();
    bencher.bench_local(|| divan::black_box(s.clone()));
}

/// One step of `segment --session`'s search at t = 50: the 50th lattice added to 16
/// chains (in parallel), then the most probable chain picked by its log joint.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn sixteen_chains_step_at_t50(bencher: divan::Bencher) {
    let lattices = session_lattices();
    let mut chains = Chains::new(OnlineOptions::session_search(), SEARCH_CHAINS, 1);
    for l in &lattices[..49] {
        chains.observe(l.clone());
    }
    bencher
        .with_inputs(|| chains.clone())
        .bench_local_values(|mut c| {
            c.observe(lattices[49].clone());
            divan::black_box(c.best());
            c
        });
}

/// The log joint of one segmenter's 50 utterances (what picks the best chain).
#[divan::bench(sample_count = 20)]
fn log_joint_at_t50(bencher: divan::Bencher) {
    let lattices = session_lattices();
    let mut s = OnlineSegmenter::new(OnlineOptions::session_search());
    for (t, l) in lattices.iter().enumerate() {
        s.observe(l.clone(), &mut stream(1, Channel::Lexicon, t as u64));
    }
    bencher.bench_local(|| divan::black_box(s.log_joint()));
}
