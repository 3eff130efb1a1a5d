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
