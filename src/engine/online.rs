//! The online learners (A), (B), (C) and the ablations: SpCoSLAM's Algorithm 1 over a
//! session's observations.

use super::learner::{Learner, StepStreams, Teaching};
use super::method::Method;
use super::{EngineError, EngineParams, Learned, Snapshot, StepRecord, UpdateView};
use crate::concepts::Image;
use crate::lexicon::{best_lattice, Chains, OnlineOptions, OnlineSegmenter, Scales};
use crate::math::Pose2;
use crate::session::{Observation, Session};
use crate::slam::ParticleFilter;
use crate::speech::Lattice;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The settings of each chain of the shared lexicon search
/// ([`EngineParams::lexicon_chains`]): [`OnlineOptions::session_search`]'s with the
/// learner's `scales`, but two sweeps per step, not four: over 10 trials four gave PRR
/// 0.83 ± 0.08 and 7.2 names against two's 0.86 ± 0.08 and 7.5, and took 83 s per trial.
pub fn lexicon_search_options(scales: Scales) -> OnlineOptions {
    OnlineOptions {
        scales,
        sweeps: 2,
        ..OnlineOptions::session_search()
    }
}

/// Learns online from `session` with `method` (not [`Method::D`]); `progress(done,
/// total)` is told of the frames processed and `watch` shown every filter update.
pub fn learn_online(
    session: &Session,
    method: Method,
    params: &EngineParams,
    progress: &dyn Fn(usize, usize),
    watch: &dyn Fn(&UpdateView<'_>),
) -> Result<Learned, EngineError> {
    let started = Instant::now();
    let mut filter = ParticleFilter::for_lidar(params.slam, &session.meta.lidar, params.seed)?;
    let particles = params.slam.particles;
    // Shared until taught: resampling copies pointers, and a learner that several
    // particles descend from is copied only when one of them is taught (copy-on-write),
    // so the many resamplings between teaching events cost nothing per learner.
    let first = Arc::new(Learner::new(OnlineSegmenter::new(params.lexicon)));
    let mut learners: Vec<Arc<Learner>> = vec![first; particles];
    let mut update_frames = Vec::new();
    let mut steps = Vec::new();
    let mut snapshots = Vec::new();
    // Per particle, the slot at the last teaching record it descends from.
    let mut lineage: Vec<usize> = (0..particles).collect();
    let mut search = method.features().shared_lexicon.then(|| {
        Chains::new(
            lexicon_search_options(params.lexicon.scales),
            params.lexicon_chains,
            params.seed,
        )
    });
    let total = session.observations.len();
    for (k, observation) in session.observations.iter().enumerate() {
        let teaching = observation.teaching.is_some();
        if teaching || filter.needs_update(&observation.odometry) {
            // Lines 5–10 and 16 for every particle: motion, scan matching, ω_z, map.
            filter.update(observation.odometry, &observation.ranges)?;
            update_frames.push(observation.frame);
            if teaching {
                let mut record = teach(
                    &mut filter,
                    &mut learners,
                    search.as_mut(),
                    observation,
                    &session.queries,
                    method,
                    params,
                )?;
                record.parents = std::mem::replace(&mut lineage, (0..particles).collect());
                if params.snapshots.contains(&record.step) {
                    snapshots.push(Snapshot {
                        step: record.step,
                        learner: Learner::clone(&learners[record.best]),
                        map: filter.particles()[record.best].map.clone(),
                    });
                }
                steps.push(StepRecord {
                    seconds: started.elapsed().as_secs_f64(),
                    ..record
                });
            }
            watch(&UpdateView {
                frame: observation.frame,
                filter: &filter,
                best_learner: &learners[filter.best_index()],
                step: steps.last().filter(|_| teaching),
            });
            // Lines 22–25: resampling carries each particle's learner with it.
            if let Some(ancestors) = filter.resample_if_needed() {
                learners = ancestors.iter().map(|&a| learners[a].clone()).collect();
                lineage = ancestors.iter().map(|&a| lineage[a]).collect();
            }
        }
        if k % 256 == 0 || k + 1 == total {
            progress(k + 1, total);
        }
    }
    let weights = filter.weights();
    let best = filter.best_index();
    let path = filter
        .path(best)
        .into_iter()
        .map(|(u, pose, _)| (update_frames[u], pose))
        .collect();
    let map = filter.particles()[best].map.clone();
    Ok(Learned {
        method,
        steps,
        learners: learners.into_iter().map(Arc::unwrap_or_clone).collect(),
        weights,
        best,
        path,
        map,
        snapshots,
        resamplings: filter.stats().resamplings,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Algorithm 1 at a teaching event, after the SLAM update of its scan: recognition with
/// LM_{t−1} (line 3), then for every particle in parallel word segmentation (or the
/// shared `search`'s most probable one), the draw of `(i_t, C_t)` and ω_f, ω_s (lines
/// 11, 17–21), multiplied into the weights (line 12).
fn teach(
    filter: &mut ParticleFilter,
    learners: &mut [Arc<Learner>],
    search: Option<&mut Chains>,
    observation: &Observation,
    queries: &[Lattice],
    method: Method,
    params: &EngineParams,
) -> Result<StepRecord, EngineError> {
    let features = method.features();
    let Some(t) = &observation.teaching else {
        return Err(EngineError::NotTeaching(observation.frame));
    };
    let lm_previous = learners[filter.best_index()].segmenter.model();
    let recognized = best_lattice(lm_previous, &t.lattice, params.lexicon.scales)
        .words
        .concat();
    let utterance = Arc::new(if features.lm_update {
        t.lattice.clone()
    } else {
        Lattice::from_sequence(&t.lattice.best_path())?
    });
    let step = t.step;
    let shared = search.map(|chains| {
        chains.observe(utterance.clone());
        &chains.chains()[chains.best().0]
    });
    let image: Image = if features.images {
        t.image.as_slice().into()
    } else {
        Image::from([])
    };
    let concept_params = params.concepts_for(method);
    let poses: Vec<Pose2> = filter.particles().iter().map(|p| p.pose).collect();
    let count = learners.len();
    let factors: Vec<f64> = learners
        .par_iter_mut()
        .zip(&poses)
        .enumerate()
        .map(|(i, (learner, pose))| {
            let mut streams = StepStreams::new(params.seed, step, count, i);
            let teaching = Teaching {
                position: [pose.x, pose.y],
                utterance: utterance.clone(),
                image: &image,
                shared,
            };
            Arc::make_mut(learner)
                .teach(
                    teaching,
                    features,
                    &concept_params,
                    params.rejuvenation_lag,
                    &mut streams,
                )
                .map(|w| Learner::log_factor(&w, features))
        })
        .collect::<Result<_, _>>()?;
    filter.add_log_weights(&factors)?;
    let best = filter.best_index();
    let rejuvenated = if features.rejuvenation {
        params.rejuvenation_lag
    } else {
        0
    };
    let events = learners[best].concepts.assignments.len();
    let window_start = (events - 1).saturating_sub(rejuvenated);
    Ok(StepRecord {
        step,
        frame: observation.frame,
        weights: filter.weights(),
        best,
        pose: filter.particles()[best].pose,
        parents: Vec::new(),
        window_start,
        window: learners
            .iter()
            .map(|l| l.concepts.assignments[window_start..].to_vec())
            .collect(),
        best_words: (0..learners[best].segmenter.segmentations().len())
            .map(|u| learners[best].segmenter.words(u))
            .collect(),
        recognized,
        names: learners[best].concept_names(),
        answers: learners[best].answer(
            queries,
            params.lexicon.scales,
            &concept_params,
            params.seed,
            step,
        ),
        seconds: 0.0,
    })
}
