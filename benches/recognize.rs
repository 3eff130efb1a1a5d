//! Place recognition benchmark (issue 6): the test utterances of the default session
//! answered by a learned model, with heard words passed through the edit channel.
//!
//! `cargo bench --bench recognize`

use spcoslam::engine::{learn, EngineParams, Method};
use spcoslam::lexicon::EditChannel;
use spcoslam::sim::{simulate, Scenario};

fn main() {
    divan::main();
}

/// `ln P(u | w)` of a 6-syllable heard word and a 4-syllable learned word.
#[divan::bench]
fn edit_channel_six_by_four() -> f64 {
    let channel = EditChannel::new(0.3, 115);
    channel.ln_prob(
        divan::black_box(&[10, 20, 31, 40, 50, 60]),
        divan::black_box(&[10, 20, 30, 40]),
    )
}

/// All test utterances of the default session (10 places) answered by the max-weight
/// learner of SpCoSLAM (A) with R = 4 (its lexicon and concepts at step 50).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn answer_the_default_test_utterances(bencher: divan::Bencher) {
    let scenario = Scenario::embedded_default().expect("the embedded scenario loads");
    let session = simulate(&scenario, &|_, _, _| {}).expect("the default session simulates");
    let mut params = EngineParams::with_seed(scenario.seed);
    params.slam.particles = 4;
    let learned = learn(&session, Method::A, &params, &|_, _| {}).expect("it learns");
    let learner = &learned.learners[learned.best];
    bencher.bench_local(|| {
        learner.answer(
            &session.queries,
            params.lexicon.scales,
            &params.concepts,
            params.seed,
            50,
        )
    });
}
