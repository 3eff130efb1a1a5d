//! The online learners (A), (B), (C) and the ablations: SpCoSLAM's Algorithm 1 over a
//! session's observations.

use super::learner::{Learner, StepStreams, Teaching};
use super::method::Method;
use super::{EngineError, EngineParams, Learned, Snapshot, StepRecord, UpdateView};
use crate::concepts::Image;
use crate::lexicon::{best_lattice, Chains, OnlineOptions, OnlineSegmenter, Scales};
use crate::math::Pose2;
use crate::sensors::LidarConfig;
use crate::session::{Observation, Session};
use crate::slam::loop_closure::LoopOutcome;
use crate::slam::ParticleFilter;
use crate::speech::Lattice;
use rayon::prelude::*;
use std::ops::ControlFlow;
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
/// total)` is told of the frames processed (every 256 and the last; learning stops,
/// [`EngineError::Stopped`], when it breaks) and `watch` shown every filter update.
pub fn learn_online(
    session: &Session,
    method: Method,
    params: &EngineParams,
    progress: &dyn Fn(usize, usize) -> ControlFlow<()>,
    watch: &dyn Fn(&UpdateView<'_>),
) -> Result<Learned, EngineError> {
    let mut run = OnlineRun::new(&session.meta.lidar, &session.queries, method, params)?;
    let total = session.observations.len();
    for (k, observation) in session.observations.iter().enumerate() {
        run.observe(observation, watch)?;
        if (k % 256 == 0 || k + 1 == total) && progress(k + 1, total).is_break() {
            return Err(EngineError::Stopped { frame: k });
        }
    }
    Ok(run.finish())
}

/// SpCoSLAM's Algorithm 1 fed one observation at a time, as the robot senses it: what
/// [`learn_online`] runs over a saved session, and what a learner in the loop runs while
/// the simulator drives.
pub struct OnlineRun<'a> {
    method: Method,
    params: &'a EngineParams,
    /// The place-recognition test utterances, answered at each teaching step.
    queries: &'a [Lattice],
    started: Instant,
    filter: ParticleFilter,
    /// Per particle its learner, shared until taught: resampling copies pointers, and a
    /// learner that several particles descend from is copied only when one of them is
    /// taught (copy-on-write), so the many resamplings between teaching events cost
    /// nothing per learner.
    learners: Vec<Arc<Learner>>,
    update_frames: Vec<usize>,
    /// The filter update of each teaching event.
    teaching_updates: Vec<usize>,
    steps: Vec<StepRecord>,
    snapshots: Vec<Snapshot>,
    /// Per particle, the slot at the last teaching record it descends from.
    lineage: Vec<usize>,
    /// The shared lexicon search of (A) and its variants.
    search: Option<Chains>,
    /// The max-weight particle's words of every utterance at the last record.
    best_words: Vec<Vec<Vec<u32>>>,
}

impl<'a> OnlineRun<'a> {
    /// A learner with `method` (not [`Method::D`]) for a robot with `lidar`, answering
    /// `queries` at each teaching step.
    pub fn new(
        lidar: &LidarConfig,
        queries: &'a [Lattice],
        method: Method,
        params: &'a EngineParams,
    ) -> Result<Self, EngineError> {
        params.validate()?;
        if !method.online() {
            return Err(EngineError::NotOnline(method));
        }
        let filter = ParticleFilter::for_lidar(params.slam, lidar, params.seed)?;
        let particles = params.slam.particles;
        let first = Arc::new(Learner::new(OnlineSegmenter::new(params.lexicon)));
        let search = method.features().shared_lexicon.then(|| {
            Chains::new(
                lexicon_search_options(params.lexicon.scales),
                params.lexicon_chains,
                params.seed,
            )
        });
        Ok(Self {
            method,
            params,
            queries,
            started: Instant::now(),
            filter,
            learners: vec![first; particles],
            update_frames: Vec::new(),
            teaching_updates: Vec::new(),
            steps: Vec::new(),
            snapshots: Vec::new(),
            lineage: (0..particles).collect(),
            search,
            best_words: Vec::new(),
        })
    }

    /// Takes one observation: a filter update if the robot moved enough or is taught
    /// (lines 5–10, 16), Algorithm 1's teaching step at a teaching event, resampling
    /// (lines 22–25); `watch` is shown every update.
    pub fn observe(
        &mut self,
        observation: &Observation,
        watch: &dyn Fn(&UpdateView<'_>),
    ) -> Result<(), EngineError> {
        let teaching = observation.teaching.is_some();
        if !(teaching || self.filter.needs_update(&observation.odometry)) {
            return Ok(());
        }
        let particles = self.learners.len();
        // Lines 5–10 and 16 for every particle: motion, scan matching, ω_z, map.
        self.filter
            .update(observation.odometry, &observation.ranges)?;
        self.update_frames.push(observation.frame);
        if teaching {
            self.teaching_updates.push(self.update_frames.len() - 1);
            let mut record = teach(
                &mut self.filter,
                &mut self.learners,
                self.search.as_mut(),
                observation,
                self.queries,
                self.method,
                self.params,
            )?;
            record.parents = std::mem::replace(&mut self.lineage, (0..particles).collect());
            let words = std::mem::take(&mut record.best_words);
            record.set_words(words, &mut self.best_words);
            if self.params.snapshots.contains(&record.step) {
                self.snapshots.push(Snapshot {
                    step: record.step,
                    learner: Learner::clone(&self.learners[record.best]),
                    map: self.filter.particles()[record.best].map.clone(),
                });
            }
            self.steps.push(StepRecord {
                seconds: self.started.elapsed().as_secs_f64(),
                ..record
            });
        }
        watch(&UpdateView {
            frame: observation.frame,
            filter: &self.filter,
            best_learner: &self.learners[self.filter.best_index()],
            step: self.steps.last().filter(|_| teaching),
        });
        // Lines 22–25: resampling carries each particle's learner with it.
        if let Some(ancestors) = self.filter.resample_if_needed() {
            self.learners = ancestors
                .iter()
                .map(|&a| self.learners[a].clone())
                .collect();
            self.lineage = ancestors.iter().map(|&a| self.lineage[a]).collect();
        }
        let search = self.params.slam.loop_closure;
        if search.enabled && self.filter.stats().updates % search.every == 0 {
            self.close_loop();
        }
        Ok(())
    }

    /// The filter's loop search ([`ParticleFilter::close_loop`]); when it corrects the
    /// best particle's path and makes every particle a copy of it, every particle's
    /// learner becomes a copy of that particle's, its teaching positions moved onto the
    /// corrected path.
    fn close_loop(&mut self) {
        let best = self.filter.best_index();
        if !matches!(self.filter.close_loop(), Some(LoopOutcome::Found(_))) {
            return;
        }
        let path = self.filter.path(best);
        let moved: Vec<[f64; 2]> = self
            .teaching_updates
            .iter()
            .map(|&u| [path[u].1.x, path[u].1.y])
            .collect();
        let mut learner = Learner::clone(&self.learners[best]);
        learner.move_positions(&moved);
        let learner = Arc::new(learner);
        self.learners = vec![learner; self.learners.len()];
        self.lineage = vec![self.lineage[best]; self.lineage.len()];
    }

    /// What was learned from the observations taken.
    pub fn finish(self) -> Learned {
        let filter = self.filter;
        let best = filter.best_index();
        let path = filter
            .path(best)
            .into_iter()
            .map(|(u, pose, _)| (self.update_frames[u], pose))
            .collect();
        Learned {
            method: self.method,
            steps: self.steps,
            learners: self
                .learners
                .into_iter()
                .map(Arc::unwrap_or_clone)
                .collect(),
            weights: filter.weights(),
            best,
            path,
            map: filter.particles()[best].map.clone(),
            snapshots: self.snapshots,
            resamplings: filter.stats().resamplings,
            loop_closures: filter.stats().loop_closures,
            seconds: self.started.elapsed().as_secs_f64(),
        }
    }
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
        // All of them here; `OnlineRun::observe` keeps those that changed.
        best_words: (0..learners[best].segmenter.segmentations().len())
            .map(|u| learners[best].segmenter.words(u))
            .collect(),
        words_from: 0,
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
