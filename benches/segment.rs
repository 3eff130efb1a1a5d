//! Segmentation benchmark (issue 5): sweeps of the blocked Gibbs sampler over br-phono
//! (9790 utterances), read from `../shared/data/brent/` beside the checkout.
//!
//! `cargo bench --bench segment`

use spcoslam::lexicon::corpus::Corpus;
use spcoslam::lexicon::{segment_text, SegmentOptions};

fn main() {
    divan::main();
}

/// Five sweeps (the first from an empty model); divan reports time per run.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn five_sweeps_over_br_phono(bencher: divan::Bencher) {
    let Ok(corpus) = Corpus::read(std::path::Path::new("../shared/data/brent/br-phono.txt")) else {
        eprintln!("br-phono.txt not found beside the checkout; nothing to measure");
        return;
    };
    let options = SegmentOptions {
        iterations: 5,
        ..SegmentOptions::default()
    };
    bencher.bench_local(|| segment_text(&corpus, &options, &mut |_| {}));
}

/// One online step at t = 50 with LAG = 10 and 2 sweeps over the window, on the first 50
/// br-phono utterances (a text stand-in for a session's utterances); and the cost of
/// cloning the segmenter then (what resampling a particle copies).
#[divan::bench(sample_count = 20, sample_size = 1)]
fn online_step_at_t50_lag10(bencher: divan::Bencher) {
    let Ok(corpus) = Corpus::read(std::path::Path::new("../shared/data/brent/br-phono.txt")) else {
        eprintln!("br-phono.txt not found beside the checkout; nothing to measure");
        return;
    };
    let mut s =
        spcoslam::lexicon::OnlineSegmenter::new(corpus.alphabet.len() as u32, 10, 3, 10, 2, 1);
    for u in &corpus.utterances[..49] {
        s.observe(u);
    }
    let next = corpus.utterances[49].clone();
    bencher
        .with_inputs(|| s.clone())
        .bench_local_values(|mut seg| {
            seg.observe(&next);
            seg
        });
}

/// Cloning the online segmenter after 50 utterances.
#[divan::bench(sample_count = 20)]
fn clone_online_segmenter_at_t50(bencher: divan::Bencher) {
    let Ok(corpus) = Corpus::read(std::path::Path::new("../shared/data/brent/br-phono.txt")) else {
        return;
    };
    let mut s =
        spcoslam::lexicon::OnlineSegmenter::new(corpus.alphabet.len() as u32, 10, 3, 10, 2, 1);
    for u in &corpus.utterances[..50] {
        s.observe(u);
    }
    bencher.bench_local(|| divan::black_box(s.clone()));
}
