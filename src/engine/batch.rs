//! (D) Batch SpCoA: after the whole session, SLAM alone gives the final best trajectory,
//! the acoustic 1-best strings are segmented by batch Gibbs sweeps from an empty
//! language model, and `(C_t, i_t)` are Gibbs-sampled with the weak-limit approximation:
//! finite symmetric Dirichlets with `L` concepts and `K` position distributions
//! (`π ~ Dir(α/L)`, `ψ_l ~ Dir(γ/K)`), every multinomial and Gaussian collapsed, so
//! each draw is exact given the others:
//!
//! `p(C_t = l, i_t = k | rest) ∝ (n_l + α/L) · (n_lk + γ/K)/(n_l + γ) · DM(S_t | l) ·
//! DM(f_t | l) · St(x_t | k)`.

use super::learner::Learner;
use super::{EngineError, EngineParams, Learned, StepRecord};
use crate::concepts::multinomial::ln_dirichlet_multinomial;
use crate::concepts::{ConceptParams, ConceptState, Event, PositionStats};
use crate::config::{ParamCheck, ParamError};
use crate::det::DetHashMap;
use crate::lexicon::{OnlineOptions, OnlineSegmenter};
use crate::math::Pose2;
use crate::rng::{draw_log, stream, Channel};
use crate::session::{Session, Teaching};
use crate::slam::{run_scans, session_scans, ParticleFilter};
use crate::speech::Lattice;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// Settings of the batch baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatchParams {
    /// Weak-limit truncation of concepts (L) and of position distributions (K).
    pub truncation: usize,
    /// Gibbs iterations over the events.
    pub iterations: usize,
    /// Gibbs sweeps of the word segmentation.
    pub segment_sweeps: usize,
}

impl Default for BatchParams {
    fn default() -> Self {
        Self {
            truncation: 100,
            iterations: 100,
            segment_sweeps: 100,
        }
    }
}

impl BatchParams {
    /// Checks every setting, naming the one refused and its value.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = ParamCheck("batch");
        check.at_least_one("truncation", self.truncation, "must be at least 1")?;
        check.at_least_one("iterations", self.iterations, "must be at least 1")?;
        check.at_least_one("segment_sweeps", self.segment_sweeps, "must be at least 1")
    }
}

/// One event as the batch sampler sees it.
struct BatchEvent {
    position: [f64; 2],
    /// Word counts over the dense vocabulary.
    words: Vec<u32>,
    image: Vec<u32>,
}

/// The sampler's counts.
struct Counts {
    n: Vec<u32>,
    nlk: Vec<Vec<u32>>,
    words: Vec<Vec<u32>>,
    image: Vec<Vec<u32>>,
    positions: Vec<PositionStats>,
}

impl Counts {
    fn new(l: usize, k: usize, vocabulary: usize, dims: usize) -> Self {
        Self {
            n: vec![0; l],
            nlk: vec![vec![0; k]; l],
            words: vec![vec![0; vocabulary]; l],
            image: vec![vec![0; dims]; l],
            positions: vec![PositionStats::default(); k],
        }
    }

    fn change(&mut self, e: &BatchEvent, (l, k): (usize, usize), add: bool) {
        let step = |slot: &mut u32, by: u32| {
            *slot = if add { *slot + by } else { *slot - by };
        };
        step(&mut self.n[l], 1);
        step(&mut self.nlk[l][k], 1);
        for (slot, &c) in self.words[l].iter_mut().zip(&e.words) {
            step(slot, c);
        }
        for (slot, &c) in self.image[l].iter_mut().zip(&e.image) {
            step(slot, c);
        }
        if add {
            self.positions[k].add(e.position);
        } else {
            self.positions[k].remove(e.position);
        }
    }
}

/// Draws `(l, k)` for `e` from its full conditional (`e` not in `counts`).
fn draw<R: Rng + ?Sized>(
    e: &BatchEvent,
    counts: &Counts,
    p: &ConceptParams,
    rng: &mut R,
) -> Result<(usize, usize), EngineError> {
    let (ls, ks) = (counts.n.len(), counts.positions.len());
    let (a, g) = (p.alpha / ls as f64, p.gamma / ks as f64);
    let concept: Vec<f64> = (0..ls)
        .map(|l| {
            (f64::from(counts.n[l]) + a).ln() - (f64::from(counts.n[l]) + p.gamma).ln()
                + ln_dirichlet_multinomial(&counts.words[l], &e.words, p.beta)
                + ln_dirichlet_multinomial(&counts.image[l], &e.image, p.chi)
        })
        .collect();
    let position: Vec<f64> = counts
        .positions
        .iter()
        .map(|s| p.niw.predictive(s).map(|t| t.ln_pdf(e.position)))
        .collect::<Result<_, _>>()?;
    let mut scores = Vec::with_capacity(ls * ks);
    for (c, nlk) in concept.iter().zip(&counts.nlk) {
        for (x, &n) in position.iter().zip(nlk) {
            scores.push(c + (f64::from(n) + g).ln() + x);
        }
    }
    let i = draw_log(&scores, rng.random::<f64>());
    Ok((i / ks, i % ks))
}

/// Collapsed Gibbs sampling of every event's `(l, k)`: a sequential first pass, then
/// `iterations − 1` sweeps.
fn gibbs(
    events: &[BatchEvent],
    vocabulary: usize,
    dims: usize,
    params: &EngineParams,
) -> Result<Vec<(usize, usize)>, EngineError> {
    let b = params.batch;
    let trunc = b.truncation.max(1);
    let mut counts = Counts::new(trunc, trunc, vocabulary, dims);
    let mut labels = Vec::with_capacity(events.len());
    let mut rng = stream(params.seed, Channel::Concepts, 0);
    for e in events {
        let z = draw(e, &counts, &params.concepts, &mut rng)?;
        counts.change(e, z, true);
        labels.push(z);
    }
    for iteration in 1..b.iterations {
        let mut rng = stream(params.seed, Channel::Concepts, iteration as u64);
        for (e, z) in events.iter().zip(labels.iter_mut()) {
            counts.change(e, *z, false);
            *z = draw(e, &counts, &params.concepts, &mut rng)?;
            counts.change(e, *z, true);
        }
    }
    Ok(labels)
}

/// Learns with (D): SLAM over the whole session, the batch segmentation of the 1-best
/// strings, the collapsed Gibbs sampler on the final best trajectory, then the labels
/// as one learner (its concepts recounted from them) and one step record at the end.
pub fn learn_batch(
    session: &Session,
    params: &EngineParams,
    progress: &dyn Fn(usize, usize) -> std::ops::ControlFlow<()>,
) -> Result<Learned, EngineError> {
    let started = Instant::now();
    let filter = ParticleFilter::for_lidar(params.slam, &session.meta.lidar, params.seed)?;
    let slam = run_scans(filter, &session_scans(&session.observations), progress)?;
    let teachings: Vec<_> = session
        .observations
        .iter()
        .enumerate()
        .filter_map(|(k, o)| o.teaching.as_ref().map(|t| (k, o.frame, t)))
        .collect();
    let segmenter = segment_one_best(teachings.iter().map(|&(_, _, teaching)| teaching), params)?;
    let (events, vocabulary) = batch_events(
        teachings
            .iter()
            .map(|&(k, _, teaching)| (slam.scan_poses[k].1, teaching)),
        segmenter.segmentations(),
    );
    let labels = gibbs(&events, vocabulary, session.meta.vision.dimensions, params)?;
    let learner = learner_from_labels(&events, &labels, segmenter);
    let frames: DetHashMap<u64, usize> = session
        .observations
        .iter()
        .map(|o| (o.time.to_bits(), o.frame))
        .collect();
    let path = slam
        .update_poses
        .iter()
        .filter_map(|(t, pose)| frames.get(&t.to_bits()).map(|&f| (f, *pose)))
        .collect();
    let last = teachings.last().map_or(0, |&(_, frame, _)| frame);
    let record = StepRecord {
        step: teachings.len(),
        frame: last,
        weights: vec![1.0],
        best: 0,
        pose: slam.scan_poses.last().map_or_else(Pose2::default, |p| p.1),
        parents: vec![0],
        window_start: 0,
        window: vec![learner.concepts.assignments.clone()],
        best_words: (0..teachings.len())
            .map(|u| learner.segmenter.words(u))
            .collect(),
        words_from: 0,
        recognized: Vec::new(),
        names: learner.concept_names(),
        answers: learner.answer(
            &session.queries,
            params.lexicon.scales,
            &params.concepts,
            params.seed,
            teachings.len(),
        ),
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok(Learned {
        method: super::Method::D,
        steps: vec![record],
        learners: vec![learner],
        weights: vec![1.0],
        best: 0,
        path,
        snapshots: Vec::new(),
        map: slam.map,
        resamplings: slam.stats.resamplings,
        loop_closures: slam.stats.loop_closures,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The acoustic 1-best strings of the teaching utterances, added one by one to an
/// empty model, then segmented by `params.batch.segment_sweeps` batch Gibbs sweeps
/// (every utterance in the window).
fn segment_one_best<'a>(
    teachings: impl ExactSizeIterator<Item = &'a Teaching>,
    params: &EngineParams,
) -> Result<OnlineSegmenter, EngineError> {
    let utterances = teachings.len();
    let mut segmenter = OnlineSegmenter::new(OnlineOptions {
        lag: utterances,
        sweeps: 0,
        ..params.lexicon
    });
    for (t, teaching) in teachings.enumerate() {
        let heard = Arc::new(Lattice::from_sequence(&teaching.lattice.best_path())?);
        segmenter.observe(heard, &mut stream(params.seed, Channel::Lexicon, t as u64));
    }
    let mut rng = stream(params.seed, Channel::Lexicon, utterances as u64);
    segmenter.rejuvenate(params.batch.segment_sweeps, &mut rng);
    Ok(segmenter)
}

/// The events as the sampler sees them — the position on the final best trajectory,
/// the word counts over a dense vocabulary of the words used, the image — and that
/// vocabulary's size.
fn batch_events<'a>(
    teachings: impl Iterator<Item = (Pose2, &'a Teaching)>,
    segmentations: &[Vec<u32>],
) -> (Vec<BatchEvent>, usize) {
    let mut dense: DetHashMap<u32, usize> = DetHashMap::default();
    for ws in segmentations {
        for &w in ws {
            let next = dense.len();
            dense.entry(w).or_insert(next);
        }
    }
    let events = teachings
        .zip(segmentations)
        .map(|((pose, teaching), ws)| {
            let mut words = vec![0; dense.len()];
            for w in ws {
                words[dense[w]] += 1;
            }
            BatchEvent {
                position: [pose.x, pose.y],
                words,
                image: teaching.image.clone(),
            }
        })
        .collect();
    (events, dense.len())
}

/// One learner holding the sampler's labels (renumbered densely in order of first
/// use) with the concepts' counts recomputed from them.
fn learner_from_labels(
    events: &[BatchEvent],
    labels: &[(usize, usize)],
    segmenter: OnlineSegmenter,
) -> Learner {
    let mut concepts = ConceptState::default();
    let (mut ls, mut ks): (Vec<usize>, Vec<usize>) = (Vec::new(), Vec::new());
    let compact = |ids: &mut Vec<usize>, x: usize| {
        ids.iter().position(|&y| y == x).unwrap_or_else(|| {
            ids.push(x);
            ids.len() - 1
        })
    };
    for ((e, &(l, k)), ws) in events.iter().zip(labels).zip(segmenter.segmentations()) {
        let event = Event {
            position: e.position,
            words: ws,
            image: &e.image.as_slice().into(),
        };
        let (l, k) = (compact(&mut ls, l), compact(&mut ks, k));
        concepts.record_at(&event, l, k, None);
    }
    Learner {
        segmenter,
        concepts,
        positions: events.iter().map(|e| e.position).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_follow_the_full_conditional() {
        let p = ConceptParams::default();
        let mut counts = Counts::new(2, 2, 3, 2);
        let seen = [
            BatchEvent {
                position: [0.0, 0.0],
                words: vec![2, 0, 0],
                image: vec![3, 1],
            },
            BatchEvent {
                position: [4.0, 1.0],
                words: vec![0, 1, 1],
                image: vec![0, 4],
            },
        ];
        counts.change(&seen[0], (0, 0), true);
        counts.change(&seen[1], (1, 1), true);
        let e = BatchEvent {
            position: [0.5, 0.2],
            words: vec![1, 0, 1],
            image: vec![2, 2],
        };
        // Independent computation of each (l, k) term.
        let (a, g) = (p.alpha / 2.0, p.gamma / 2.0);
        let mut want = Vec::new();
        for l in 0..2 {
            for k in 0..2 {
                let nl = f64::from(counts.n[l]);
                let nlk = f64::from(counts.nlk[l][k]);
                let x = p
                    .niw
                    .predictive(&counts.positions[k])
                    .unwrap()
                    .ln_pdf(e.position);
                want.push(
                    (nl + a).ln()
                        + ((nlk + g) / (nl + p.gamma)).ln()
                        + ln_dirichlet_multinomial(&counts.words[l], &e.words, p.beta)
                        + ln_dirichlet_multinomial(&counts.image[l], &e.image, p.chi)
                        + x,
                );
            }
        }
        let max = want.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = want.iter().map(|w| (w - max).exp()).sum();
        let mut rng = stream(3, Channel::Concepts, 0);
        let draws = 40_000;
        let mut hits = [0usize; 4];
        for _ in 0..draws {
            let (l, k) = draw(&e, &counts, &p, &mut rng).unwrap();
            hits[l * 2 + k] += 1;
        }
        for i in 0..4 {
            let q = (want[i] - max).exp() / total;
            let f = hits[i] as f64 / draws as f64;
            assert!(
                (f - q).abs() < 5.0 * (q * (1.0 - q) / draws as f64).sqrt() + 1e-3,
                "{i}: {f} vs {q}"
            );
        }
    }
}
