//! Seeded, independent random streams.
//!
//! Every random draw in the project comes from a ChaCha8 stream derived from the
//! session seed, a [`Channel`] and an index (a frame, a particle, an utterance), so
//! that adding draws to one channel never shifts another, and results do not depend
//! on how work is split across threads.

use rand::rngs::ChaCha8Rng;
use rand::SeedableRng;

/// What a stream is used for. Each channel is a separate ChaCha stream id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Channel {
    /// Order of teaching places when the tour is a rule.
    Tour = 1,
    /// Goal positions inside place rectangles.
    Goals = 2,
    /// Lidar range noise and dropouts (indexed by frame).
    Lidar = 3,
    /// Odometry noise (indexed by frame).
    Odometry = 4,
    /// Image-feature prototypes and views.
    Vision = 5,
    /// The speech channel (indexed by utterance).
    Speech = 6,
    /// SLAM particles (indexed by update × particles + particle).
    Slam = 7,
    /// SLAM resampling (indexed by update).
    Resample = 8,
    /// Word segmentation (indexed by sweep, or by teaching step × particles + particle).
    Lexicon = 9,
    /// Spatial concepts (indexed by teaching step × particles + particle, or by sweep).
    Concepts = 10,
    /// Evaluation draws, such as place-recognition candidates (indexed by particle).
    Evaluation = 11,
    /// Place-recognition candidates while learning (indexed by teaching step).
    Answers = 12,
    /// The seed of the filter that keeps running while the robot drives (indexed by the
    /// drive's first frame).
    Tracking = 13,
}

/// Words (32-bit) reserved per index inside a channel: 2³² words, 16 GiB of output.
const WORDS_PER_INDEX: u128 = 1 << 32;

/// An index drawn in proportion to `exp(scores)` (unnormalised log weights), given `u`
/// uniform in [0, 1): the one categorical draw every sampler uses.
pub fn draw_log(scores: &[f64], u: f64) -> usize {
    let m = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let total: f64 = scores.iter().map(|s| (s - m).exp()).sum();
    let mut left = u * total;
    for (i, s) in scores.iter().enumerate() {
        let w = (s - m).exp();
        if left < w {
            return i;
        }
        left -= w;
    }
    scores.len() - 1
}

/// The stream for `channel` and `index` under `seed`.
pub fn stream(seed: u64, channel: Channel, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(channel as u64);
    rng.set_word_pos(u128::from(index) * WORDS_PER_INDEX);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, Channel::Lidar, 3).random();
        let b: u64 = stream(7, Channel::Lidar, 3).random();
        let c: u64 = stream(7, Channel::Lidar, 4).random();
        let d: u64 = stream(7, Channel::Odometry, 3).random();
        let e: u64 = stream(8, Channel::Lidar, 3).random();
        assert_eq!(a, b);
        assert!(a != c && a != d && a != e);
    }
}
