//! The learner: SpCoSLAM's Algorithm 1 ([`learn_online`]) and the baselines it is
//! compared with, all run on the same session.
//!
//! Design: every particle decodes each lattice under its own language model (exact
//! joint recognition and segmentation, [`crate::lexicon::sample_lattice`]), so the
//! "recognition with LM_{t−1}" of line 3 — the Viterbi word sequence under the
//! max-weight particle's model — is what is reported (PAR) and what place recognition
//! uses, not a lossy N-best handed to the segmenter. Without the LM update, particles
//! segment only each lattice's acoustic 1-best string.

pub mod batch;
pub mod learner;
pub mod method;
pub mod online;

pub use batch::{learn_batch, BatchParams};
pub use learner::{Learner, StepStreams, Teaching};
pub use method::{Features, Method, UnknownMethod};
pub use online::{learn_online, lexicon_search_options, OnlineRun};

use crate::concepts::{ConceptParams, StudentTError};
use crate::config::{ParamCheck, ParamError};
use crate::lexicon::OnlineOptions;
use crate::math::Pose2;
use crate::session::Session;
use crate::slam::{OccupancyMap, ParticleFilter, SlamError, SlamParams};
use crate::speech::LatticeError;
use serde::{Deserialize, Serialize};

/// Everything a learner is configured by.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineParams {
    /// The SLAM filter (R = `slam.particles`).
    pub slam: SlamParams,
    /// Concept hyperparameters (the paper's defaults).
    pub concepts: ConceptParams,
    /// The word segmenter.
    pub lexicon: OnlineOptions,
    /// The methods with a shared lexicon ([`Features::shared_lexicon`]: (A) and its
    /// variants with the LM update) segment each utterance once for all particles: the
    /// most probable of this many chains ([`crate::lexicon::Chains`], each with
    /// [`lexicon_search_options`]), which every particle adopts. Sound because a
    /// segmentation depends on the lattices alone, not on a particle's path or
    /// concepts; the paper's per-particle segmenters (`lexicon`) are [`Method::APaper`].
    pub lexicon_chains: usize,
    /// The batch baseline (D).
    pub batch: BatchParams,
    /// Methods that rejuvenate (A+): events whose `(i, C)` are drawn again each step.
    pub rejuvenation_lag: usize,
    /// Methods that forget (A+): events per concept whose words and images count.
    pub memory: usize,
    /// Teaching steps at which the max-weight particle's learner and map are kept
    /// ([`Learned::snapshots`]; online methods).
    pub snapshots: Vec<usize>,
    /// Seed of the learner's streams.
    pub seed: u64,
}

impl EngineParams {
    /// The defaults with seed `seed`.
    pub fn with_seed(seed: u64) -> Self {
        Self {
            slam: SlamParams::default(),
            concepts: ConceptParams::default(),
            lexicon: OnlineOptions::syllables(),
            lexicon_chains: crate::lexicon::SEARCH_CHAINS,
            batch: BatchParams::default(),
            rejuvenation_lag: DEFAULT_REJUVENATION_LAG,
            memory: DEFAULT_MEMORY,
            snapshots: Vec::new(),
            seed,
        }
    }

    /// Checks every stage's parameters (SLAM, concepts, segmenter) and the engine's own
    /// counts, naming the one refused and its value.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.slam.validate()?;
        self.concepts.validate()?;
        self.lexicon.validate()?;
        self.batch.validate()?;
        let check = ParamCheck("engine");
        check.at_least_one("lexicon_chains", self.lexicon_chains, "must be at least 1")?;
        check.at_least_one(
            "rejuvenation_lag",
            self.rejuvenation_lag,
            "must be at least 1",
        )?;
        check.at_least_one("memory", self.memory, "must be at least 1")
    }

    /// The concept parameters `method` learns with (its memory, if it forgets).
    pub fn concepts_for(&self, method: Method) -> ConceptParams {
        ConceptParams {
            memory: method.features().forgetting.then_some(self.memory),
            ..self.concepts
        }
    }
}

/// Default events rejuvenated per step (A+): the segmenter's LAG.
pub const DEFAULT_REJUVENATION_LAG: usize = 10;

/// Default events per concept whose words and images a forgetting learner (A+) counts:
/// about four visits, so that after a rename the new name outweighs the old one by the
/// third visit and the old one is gone by the fifth, while one mis-segmented utterance
/// cannot make a concept lose its name. A per-concept window rather than a global one,
/// so a place seldom visited keeps its name; integer counts rather than exponential
/// decay, so eqs. 16–17 stay the Dirichlet-multinomial posterior of actual observations.
pub const DEFAULT_MEMORY: usize = 4;

/// What the learner records at one teaching step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Teaching step (1-based).
    pub step: usize,
    /// Frame of the event.
    pub frame: usize,
    /// Normalised particle weights after the step's factors, before resampling.
    pub weights: Vec<f64>,
    /// The max-weight particle.
    pub best: usize,
    /// Its pose at this event (the online estimate).
    pub pose: Pose2,
    /// Per particle, the slot at the previous record it descends from (through the
    /// resamplings since).
    pub parents: Vec<usize>,
    /// The first event whose `(C, i)` this step may have set: this event, or the first
    /// one rejuvenated.
    pub window_start: usize,
    /// Per particle, `(C, i)` of the events from `window_start` on; earlier events keep
    /// the labels their ancestors had ([`labels_at`]), so records grow with particles ×
    /// steps × the window, not with particles × steps².
    pub window: Vec<Vec<(usize, usize)>>,
    /// The max-weight particle's words of utterances `words_from..` (syllable indices):
    /// those that differ from the record before's (at the first record, all); the
    /// utterances before `words_from` have the words the record before gave them
    /// ([`StepRecord::words_so_far`]). So records grow with the words revised, not with
    /// steps².
    pub best_words: Vec<Vec<Vec<u32>>>,
    /// The first utterance of `best_words`.
    pub words_from: usize,
    /// This step's utterance recognised with LM_{t−1} (syllable indices).
    pub recognized: Vec<u32>,
    /// The max-weight particle's name of each concept ([`Learner::concept_names`]).
    pub names: Vec<Option<String>>,
    /// The max-weight particle's answer to each of the session's test utterances after
    /// this step ([`crate::concepts::locate`]; `None`: no position distribution yet).
    pub answers: Vec<Option<[f64; 2]>>,
    /// Wall time since the start of learning (s).
    pub seconds: f64,
}

impl StepRecord {
    /// Keeps of `words`, the max-weight particle's words of every utterance so far, only
    /// those that differ from `previous` (the words at the record before), which then
    /// become `words`.
    pub fn set_words(&mut self, words: Vec<Vec<Vec<u32>>>, previous: &mut Vec<Vec<Vec<u32>>>) {
        let same = words
            .iter()
            .zip(previous.iter())
            .take_while(|(a, b)| a == b)
            .count();
        self.words_from = same;
        self.best_words = words[same..].to_vec();
        *previous = words;
    }

    /// The max-weight particle's words of every utterance so far, from `previous`, the
    /// words at the record before (updated in place).
    pub fn words_so_far<'a>(&self, previous: &'a mut Vec<Vec<Vec<u32>>>) -> &'a [Vec<Vec<u32>>] {
        previous.truncate(self.words_from);
        previous.extend_from_slice(&self.best_words);
        previous
    }
}

/// The `(C, i)` of every event so far held by particle `particle` at `records[step]`:
/// the window of that record, then, walking back through the particle's ancestors, each
/// earlier record's window for the events before.
pub fn labels_at(records: &[StepRecord], step: usize, particle: usize) -> Vec<(usize, usize)> {
    let (mut step, mut particle) = (step, particle);
    let mut pieces: Vec<&[(usize, usize)]> = Vec::new();
    let mut need = records[step].window_start + records[step].window[particle].len();
    loop {
        let r = &records[step];
        let take = need
            .saturating_sub(r.window_start)
            .min(r.window[particle].len());
        pieces.push(&r.window[particle][..take]);
        need = need.min(r.window_start);
        if need == 0 || step == 0 {
            break;
        }
        particle = r.parents[particle];
        step -= 1;
    }
    pieces.into_iter().rev().flatten().copied().collect()
}

/// A learned model and its history.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The method.
    pub method: Method,
    /// Per teaching step (the batch method: one record, at the end).
    pub steps: Vec<StepRecord>,
    /// The final particles' learners.
    pub learners: Vec<Learner>,
    /// Their normalised weights.
    pub weights: Vec<f64>,
    /// The max-weight particle.
    pub best: usize,
    /// Its path at filter updates: `(frame, pose)`.
    pub path: Vec<(usize, Pose2)>,
    /// Its map.
    pub map: OccupancyMap,
    /// The max-weight particle at the steps of [`EngineParams::snapshots`].
    pub snapshots: Vec<Snapshot>,
    /// Resamplings of the filter.
    pub resamplings: usize,
    /// Loops the filter closed (`slam.loop_closure`): each made every particle, and
    /// every particle's learner, a copy of the then-best one.
    pub loop_closures: usize,
    /// Wall time (s).
    pub seconds: f64,
}

/// The max-weight particle after one teaching step.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The teaching step.
    pub step: usize,
    /// Its learner.
    pub learner: Learner,
    /// Its map.
    pub map: OccupancyMap,
}

/// Why learning failed.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The SLAM filter refused its input or parameters.
    #[error(transparent)]
    Slam(#[from] SlamError),
    /// A position predictive could not be formed.
    #[error(transparent)]
    Concepts(#[from] StudentTError),
    /// A lattice had no path.
    #[error(transparent)]
    Lattice(#[from] LatticeError),
    /// An observation expected to be a teaching event is not.
    #[error("frame {0} is not a teaching event")]
    NotTeaching(usize),
    /// The session has no teaching events.
    #[error("the session has no teaching events")]
    NoTeaching,
    /// A parameter is out of range.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The method does not learn online ([`Method::D`], [`Method::Truth`]).
    #[error("`{0}` does not learn online")]
    NotOnline(Method),
    /// The method is not a learner ([`Method::Truth`]).
    #[error("`{0}` is not a learner")]
    NotALearner(Method),
    /// Whoever watched the progress asked to stop.
    #[error("stopped at frame {frame}")]
    Stopped {
        /// The last frame learned from.
        frame: usize,
    },
}

/// One filter update of an online learner, as a viewer sees it.
pub struct UpdateView<'a> {
    /// The frame of the update.
    pub frame: usize,
    /// The filter after the update (and after the teaching step, before resampling).
    pub filter: &'a ParticleFilter,
    /// The max-weight particle's learner.
    pub best_learner: &'a Learner,
    /// The teaching step's record, if this update was a teaching event.
    pub step: Option<&'a StepRecord>,
}

/// Learns from `session` with `method`.
pub fn learn(
    session: &Session,
    method: Method,
    params: &EngineParams,
    progress: &dyn Fn(usize, usize),
) -> Result<Learned, EngineError> {
    let going_on = |done, total| {
        progress(done, total);
        std::ops::ControlFlow::Continue(())
    };
    learn_watched(session, method, params, &going_on, &|_| {})
}

/// [`learn`], showing every filter update of an online method to `watch`.
pub fn learn_watched(
    session: &Session,
    method: Method,
    params: &EngineParams,
    progress: &dyn Fn(usize, usize) -> std::ops::ControlFlow<()>,
    watch: &dyn Fn(&UpdateView<'_>),
) -> Result<Learned, EngineError> {
    params.validate()?;
    if session.observations.iter().all(|o| o.teaching.is_none()) {
        return Err(EngineError::NoTeaching);
    }
    match method {
        Method::Truth => Err(EngineError::NotALearner(method)),
        Method::D => learn_batch(session, params, progress),
        _ => learn_online(session, method, params, progress, watch),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_and_each_stage_names_what_it_refuses() {
        assert!(EngineParams::with_seed(1).validate().is_ok());
        let refused = |change: &dyn Fn(&mut EngineParams)| {
            let mut p = EngineParams::with_seed(1);
            change(&mut p);
            p.validate().unwrap_err().to_string()
        };
        assert_eq!(
            refused(&|p| p.lexicon.lag = 0),
            "lexicon parameter `lag` = 0: must be at least 1"
        );
        assert_eq!(
            refused(&|p| p.lexicon.char_order = 4),
            "lexicon parameter `char_order` = 4: must be 2 or 3"
        );
        assert_eq!(
            refused(&|p| p.lexicon.scales.acoustic = f64::NAN),
            "lexicon parameter `scales.acoustic` = NaN: must be positive"
        );
        assert_eq!(
            refused(&|p| p.lexicon_chains = 0),
            "engine parameter `lexicon_chains` = 0: must be at least 1"
        );
        assert_eq!(
            refused(&|p| p.batch.truncation = 0),
            "batch parameter `truncation` = 0: must be at least 1"
        );
        assert!(refused(&|p| p.slam.particles = 0).starts_with("slam parameter `particles` = 0"));
    }

    fn record(
        parents: Vec<usize>,
        window_start: usize,
        window: Vec<Vec<(usize, usize)>>,
    ) -> StepRecord {
        StepRecord {
            step: window_start + window[0].len(),
            frame: 0,
            weights: vec![0.5; window.len()],
            best: 0,
            pose: Pose2::default(),
            parents,
            window_start,
            window,
            best_words: Vec::new(),
            words_from: 0,
            recognized: Vec::new(),
            names: Vec::new(),
            answers: Vec::new(),
            seconds: 0.0,
        }
    }

    #[test]
    fn a_record_keeps_the_words_revised_and_the_records_give_back_every_steps_words() {
        let w = |spellings: &[&[u32]]| -> Vec<Vec<u32>> {
            spellings.iter().map(|s| s.to_vec()).collect()
        };
        // Per step, every utterance's words: the second step revises nothing, the third
        // the first utterance, the fourth the third.
        let steps: Vec<Vec<Vec<Vec<u32>>>> = vec![
            vec![w(&[&[1, 2], &[3]])],
            vec![w(&[&[1, 2], &[3]]), w(&[&[4]])],
            vec![w(&[&[1], &[2, 3]]), w(&[&[4]]), w(&[&[5, 6]])],
            vec![
                w(&[&[1], &[2, 3]]),
                w(&[&[4]]),
                w(&[&[5], &[6]]),
                w(&[&[7]]),
            ],
        ];
        let mut previous = Vec::new();
        let records: Vec<StepRecord> = steps
            .iter()
            .map(|words| {
                let mut r = record(vec![0], 0, vec![vec![]]);
                r.set_words(words.clone(), &mut previous);
                r
            })
            .collect();
        let kept: Vec<(usize, usize)> = records
            .iter()
            .map(|r| (r.words_from, r.best_words.len()))
            .collect();
        assert_eq!(kept, [(0, 1), (1, 1), (0, 3), (2, 2)]);
        let mut words = Vec::new();
        for (r, expected) in records.iter().zip(&steps) {
            assert_eq!(r.words_so_far(&mut words), expected.as_slice());
        }
    }

    #[test]
    fn labels_follow_each_particles_ancestors_and_their_windows() {
        // Two particles. Step 1: event 0. Step 2: particle 1 descends from 0. Step 3:
        // the window reaches back to event 1 (rejuvenated), both from particle 1.
        let records = vec![
            record(vec![], 0, vec![vec![(0, 0)], vec![(1, 1)]]),
            record(vec![0, 0], 1, vec![vec![(0, 2)], vec![(2, 3)]]),
            record(
                vec![1, 1],
                1,
                vec![vec![(5, 5), (6, 6)], vec![(7, 7), (8, 8)]],
            ),
        ];
        assert_eq!(labels_at(&records, 0, 1), vec![(1, 1)]);
        assert_eq!(labels_at(&records, 1, 1), vec![(0, 0), (2, 3)]);
        // Event 0 from particle 1's ancestors: slot 1 at step 2, slot 0 at step 1.
        assert_eq!(labels_at(&records, 2, 0), vec![(0, 0), (5, 5), (6, 6)]);
        assert_eq!(labels_at(&records, 2, 1), vec![(0, 0), (7, 7), (8, 8)]);
    }
}
