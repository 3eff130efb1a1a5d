//! Scoring a learned model against the session's truth: the paper's Table II (NMI and
//! ARI of C and i, EAR of L and K) per step and at the end, for the max-weight particle
//! and as the mean over particles, plus PRR, segmentation, PAR and SLAM ATE.
//!
//! Truth: C by place name (places sharing a name share a concept), i by place (each
//! teaching place is one position distribution). NMI uses the arithmetic-mean
//! normalisation (scikit-learn's default since 0.22).

use super::ate::ate_rmse;
use super::clustering::{ari, ear, nmi};
use super::naming::naming_accuracy;
use super::place_recognition::{answers, recognition_rates, recognition_rates_of};
use super::queries::{explain_answers, QueryAnswer};
use super::segmentation::{phoneme_accuracy, word_scores, WordScores};
use super::shared_concepts::places_sharing_a_concept;
use crate::concepts::ConceptParams;
use crate::engine::{labels_at, Learned, Method};
use crate::eval::navigation::{DriveScore, NavAtStep, NavScores};
use crate::lexicon::Scales;
use crate::math::Pose2;
use crate::rng::{stream, Channel};
use crate::session::Session;
use crate::speech::syllable_ids;
use serde::{Deserialize, Serialize};

/// Clustering scores of one labelling.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ConceptScores {
    /// NMI of the concepts C against names.
    pub nmi_c: f64,
    /// NMI of the position distributions i against places.
    pub nmi_i: f64,
    /// ARI of C.
    pub ari_c: f64,
    /// ARI of i.
    pub ari_i: f64,
    /// EAR of the number of concepts L.
    pub ear_l: f64,
    /// EAR of the number of position distributions K.
    pub ear_k: f64,
}

/// `NMI(C) 1.000 NMI(i) 1.000 …`: every score by its name, three decimals.
impl std::fmt::Display for ConceptScores {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, (name, value)) in Self::NAMES.iter().zip(self.values()).enumerate() {
            let gap = if k == 0 { "" } else { " " };
            write!(f, "{gap}{name} {value:.3}")?;
        }
        Ok(())
    }
}

impl ConceptScores {
    /// Column names of [`ConceptScores::values`].
    pub const NAMES: [&'static str; 6] =
        ["NMI(C)", "NMI(i)", "ARI(C)", "ARI(i)", "EAR(L)", "EAR(K)"];

    /// The scores in [`ConceptScores::NAMES`] order.
    pub fn values(&self) -> [f64; 6] {
        [
            self.nmi_c, self.nmi_i, self.ari_c, self.ari_i, self.ear_l, self.ear_k,
        ]
    }

    fn from_values(v: [f64; 6]) -> Self {
        let [nmi_c, nmi_i, ari_c, ari_i, ear_l, ear_k] = v;
        Self {
            nmi_c,
            nmi_i,
            ari_c,
            ari_i,
            ear_l,
            ear_k,
        }
    }

    fn mean(all: &[ConceptScores], weights: &[f64]) -> Self {
        let total: f64 = weights.iter().sum();
        let mut m = [0.0; 6];
        for (s, &w) in all.iter().zip(weights) {
            for (slot, v) in m.iter_mut().zip(s.values()) {
                *slot += w / total * v;
            }
        }
        Self::from_values(m)
    }
}

/// Index labels of the truth: `(C by name, i by place)` per teaching step, each label
/// numbered in order of first appearance.
pub fn truth_labels(session: &Session) -> (Vec<usize>, Vec<usize>) {
    let mut names: Vec<&str> = Vec::new();
    let mut places: Vec<&str> = Vec::new();
    let mut c = Vec::new();
    let mut i = Vec::new();
    for e in &session.truth.events {
        let n = names.iter().position(|&x| x == e.name).unwrap_or_else(|| {
            names.push(&e.name);
            names.len() - 1
        });
        let p = places
            .iter()
            .position(|&x| x == e.place)
            .unwrap_or_else(|| {
                places.push(&e.place);
                places.len() - 1
            });
        c.push(n);
        i.push(p);
    }
    (c, i)
}

fn distinct(labels: &[usize]) -> usize {
    let mut v = labels.to_vec();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// Scores of the labels `(l, k)` of the first `labels.len()` teaching events of
/// `session`.
pub fn score_labels(session: &Session, labels: &[(usize, usize)]) -> ConceptScores {
    let (tc, ti) = truth_labels(session);
    concept_scores(labels, &tc, &ti)
}

/// Scores of the labels `(l, k)` of the first `labels.len()` events.
pub fn concept_scores(
    labels: &[(usize, usize)],
    truth_c: &[usize],
    truth_i: &[usize],
) -> ConceptScores {
    let n = labels.len();
    let (tc, ti) = (&truth_c[..n], &truth_i[..n]);
    let ec: Vec<usize> = labels.iter().map(|z| z.0).collect();
    let ei: Vec<usize> = labels.iter().map(|z| z.1).collect();
    ConceptScores {
        nmi_c: nmi(tc, &ec),
        nmi_i: nmi(ti, &ei),
        ari_c: ari(tc, &ec),
        ari_i: ari(ti, &ei),
        ear_l: ear(distinct(tc), distinct(&ec)),
        ear_k: ear(distinct(ti), distinct(&ei)),
    }
}

/// Scores at one teaching step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepScores {
    /// Teaching step.
    pub step: usize,
    /// Of the max-weight particle.
    pub best: ConceptScores,
    /// Weighted mean over particles.
    pub mean: ConceptScores,
    /// The max-weight particle's segmentation of utterances so far.
    pub words: WordScores,
    /// PAR of this step's utterance recognised with LM_{t−1} (online methods).
    pub par_recognized: Option<f64>,
    /// PAR of this step's acoustic 1-best path.
    pub par_heard: f64,
    /// PRR of the max-weight particle over the names in use at this step.
    pub prr: Option<f64>,
    /// Its naming accuracy ([`naming_accuracy`]; `None`: no concept of two events yet).
    #[serde(default)]
    pub naming: Option<f64>,
    /// Fraction of retired names still answered with their old place.
    pub prr_retired: Option<f64>,
    /// ATE RMSE (m, after SE(2) alignment) of the online pose estimates at the teaching
    /// events so far (each the max-weight particle's pose at its event); `None` for
    /// batch (D), which estimates no path online.
    pub ate_online: Option<f64>,
    /// Success rate SR of the drives made at this step (`None`: no drives here; see
    /// [`crate::eval::navigation`]).
    #[serde(default)]
    pub nav_sr: Option<f64>,
    /// Their mean SPL.
    #[serde(default)]
    pub nav_spl: Option<f64>,
    /// Concepts L and position distributions K of the max-weight particle.
    pub counts: [usize; 2],
    /// Distinct names and places taught so far (the true L and K).
    pub true_counts: [usize; 2],
    /// Wall time of learning so far (s).
    pub seconds: f64,
}

/// How fast the names given at one rename step were learned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Recovery {
    /// The step the names changed.
    pub step: usize,
    /// Steps after it until PRR over the renamed places' new names first reached
    /// [`RECOVERED`] (`None`: never, in this session).
    pub steps_needed: Option<usize>,
}

/// The PRR over renamed places that counts as recovered.
pub const RECOVERED: f64 = 0.8;

/// The final scorecard of one method on one session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scorecard {
    /// The method.
    pub method: Method,
    /// Clustering scores of the final max-weight particle (the saved model).
    pub best: ConceptScores,
    /// Weighted mean over the final particles.
    pub mean: ConceptScores,
    /// PRR of the max-weight particle.
    pub prr: f64,
    /// Its fraction of retired names still answered with their old place (`None`: no
    /// renames).
    #[serde(default)]
    pub prr_retired: Option<f64>,
    /// Per rename step, how fast the new names were learned.
    #[serde(default)]
    pub recovery: Vec<Recovery>,
    /// Weighted mean PRR over particles.
    pub prr_mean: f64,
    /// Naming accuracy of the max-weight particle ([`naming_accuracy`]).
    #[serde(default)]
    pub naming: Option<f64>,
    /// Places with different names whose events fall mostly in one concept of the
    /// max-weight particle ([`places_sharing_a_concept`]).
    #[serde(default)]
    pub shared_concepts: Vec<[String; 2]>,
    /// The max-weight particle's answer to each test utterance, explained
    /// ([`explain_answers`]).
    #[serde(default)]
    pub queries: Vec<QueryAnswer>,
    /// Navigation from speech after learning ([`crate::eval::navigation`]): `None` when
    /// no drive was made (a saved session's learning, the `truth` row).
    #[serde(default)]
    pub navigation: Option<NavScores>,
    /// Each drive of it.
    #[serde(default)]
    pub drives: Vec<DriveScore>,
    /// The drives made at chosen teaching steps (`run --nav-steps`).
    #[serde(default)]
    pub navigation_at: Vec<NavAtStep>,
    /// Final segmentation scores (max-weight particle).
    pub words: WordScores,
    /// Mean PAR of the utterances recognised with LM_{t−1} (online methods).
    pub par_recognized: Option<f64>,
    /// Mean PAR of every teaching utterance's acoustic 1-best path.
    pub par_heard: f64,
    /// ATE RMSE of the max-weight particle's path (m, after SE(2) alignment).
    pub ate: f64,
    /// Filter resamplings.
    pub resamplings: usize,
    /// Wall time of learning (s).
    pub seconds: f64,
}

/// Scores `learned` against `session`: per teaching step ([`StepScores`], from what the
/// learner recorded then) and at the end ([`Scorecard`], from the final learners, their
/// test utterances answered with candidates drawn from the `seed`'s evaluation streams).
pub fn score_learning(
    session: &Session,
    learned: &Learned,
    params: &ConceptParams,
    scales: Scales,
    seed: u64,
) -> (Scorecard, Vec<StepScores>) {
    let truth = truth_labels(session);
    let steps = score_steps(session, learned, &truth);
    let card = score_final(session, learned, &truth, &steps, params, scales, seed);
    (card, steps)
}

/// The scores of each teaching step's record.
fn score_steps(
    session: &Session,
    learned: &Learned,
    (tc, ti): &(Vec<usize>, Vec<usize>),
) -> Vec<StepScores> {
    let distinct_so_far = |truth: &[usize], n: usize| distinct(&truth[..n]);
    let truth_poses: Vec<Pose2> = session.truth.events.iter().map(|e| e.pose).collect();
    let (mut online, mut truth_at): (Vec<Pose2>, Vec<Pose2>) = (Vec::new(), Vec::new());
    let teachings: Vec<_> = session.teachings().collect();
    let truths = &session.truth.utterances;
    let mut words = Vec::new();
    learned
        .steps
        .iter()
        .enumerate()
        .map(|(s, r)| {
            let best_words = r.words_so_far(&mut words);
            let labels: Vec<Vec<(usize, usize)>> = (0..r.window.len())
                .map(|i| labels_at(&learned.steps, s, i))
                .collect();
            let per: Vec<ConceptScores> =
                labels.iter().map(|l| concept_scores(l, tc, ti)).collect();
            let t = best_words.len();
            let truth_syllables = |u: usize| syllable_ids(&truths[u].spoken.syllables);
            let heard = syllable_ids(&teachings[t - 1].lattice.best_path());
            // The word types discovered by this step's best particle: the words of its
            // segmentations are exactly the words its model holds customers of.
            let types: std::collections::HashSet<&[u32]> =
                best_words.iter().flatten().map(Vec::as_slice).collect();
            let rates = recognition_rates(session, r.step, &r.answers);
            if let Some(&truth) = truth_poses.get(r.step - 1) {
                online.push(r.pose);
                truth_at.push(truth);
            }
            // Batch (D) has no online estimate of the path: its one record is the end.
            let ate_online = learned
                .method
                .online()
                .then(|| ate_rmse(&online, &truth_at));
            let best = &labels[r.best];
            let ls: Vec<usize> = best.iter().map(|z| z.0).collect();
            let ks: Vec<usize> = best.iter().map(|z| z.1).collect();
            StepScores {
                step: r.step,
                prr: rates.current,
                naming: naming_accuracy(&session.truth.events, &ls, &r.names),
                prr_retired: rates.retired,
                ate_online,
                nav_sr: None,
                nav_spl: None,
                counts: [distinct(&ls), distinct(&ks)],
                true_counts: [
                    distinct_so_far(tc, best.len()),
                    distinct_so_far(ti, best.len()),
                ],
                best: per[r.best],
                mean: ConceptScores::mean(&per, &r.weights),
                words: word_scores(t, best_words, truths, &|w| types.contains(w)),
                par_recognized: learned
                    .method
                    .online()
                    .then(|| phoneme_accuracy(&r.recognized, &truth_syllables(t - 1))),
                par_heard: phoneme_accuracy(&heard, &truth_syllables(t - 1)),
                seconds: r.seconds,
            }
        })
        .collect()
}

/// The scorecard of the final learners; `steps` for the means over steps.
fn score_final(
    session: &Session,
    learned: &Learned,
    (tc, ti): &(Vec<usize>, Vec<usize>),
    steps: &[StepScores],
    params: &ConceptParams,
    scales: Scales,
    seed: u64,
) -> Scorecard {
    let truths = &session.truth.utterances;
    let last_step = session.meta.steps;
    let final_answers: Vec<Vec<Option<[f64; 2]>>> = learned
        .learners
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let mut rng = stream(seed, Channel::Evaluation, i as u64);
            let model = l.segmenter.model();
            answers(session, model, &l.concepts, scales, params, &mut rng)
        })
        .collect();
    let final_rates: Vec<_> = final_answers
        .iter()
        .map(|a| recognition_rates(session, last_step, a))
        .collect();
    let prrs: Vec<f64> = final_rates
        .iter()
        .map(|r| r.current.unwrap_or(0.0))
        .collect();
    let total: f64 = learned.weights.iter().sum();
    let prr_mean = prrs
        .iter()
        .zip(&learned.weights)
        .map(|(p, w)| p * w / total)
        .sum();
    let (estimate, truth): (Vec<Pose2>, Vec<Pose2>) = learned
        .path
        .iter()
        .filter_map(|&(f, p)| session.truth.poses.get(f).map(|t| (p, *t)))
        .unzip();
    let last = steps.last().cloned();
    // The final learners' labels (the model that is saved), not the last step's.
    let finals: Vec<Vec<(usize, usize)>> = learned
        .learners
        .iter()
        .map(|l| l.concepts.assignments.clone())
        .collect();
    let mean_of = |f: &dyn Fn(&StepScores) -> Option<f64>| {
        let v: Vec<f64> = steps.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    Scorecard {
        navigation: None,
        drives: Vec::new(),
        navigation_at: Vec::new(),
        method: learned.method,
        best: concept_scores(&finals[learned.best], tc, ti),
        mean: ConceptScores::mean(
            &finals
                .iter()
                .map(|l| concept_scores(l, tc, ti))
                .collect::<Vec<_>>(),
            &learned.weights,
        ),
        prr: prrs[learned.best],
        naming: {
            let concept: Vec<usize> = finals[learned.best].iter().map(|z| z.0).collect();
            let names = learned.learners[learned.best].concept_names();
            naming_accuracy(&session.truth.events, &concept, &names)
        },
        prr_retired: final_rates[learned.best].retired,
        recovery: recoveries(session, learned),
        prr_mean,
        shared_concepts: places_sharing_a_concept(&session.truth.events, &finals[learned.best]),
        queries: {
            let best = &learned.learners[learned.best];
            let model = best.segmenter.model();
            let answers = &final_answers[learned.best];
            explain_answers(
                session,
                model,
                &best.concepts,
                scales,
                params,
                answers,
                last_step,
            )
        },
        words: last
            .map(|s| s.words)
            .unwrap_or_else(|| word_scores(0, &[], truths, &|_| false)),
        par_recognized: mean_of(&|s| s.par_recognized),
        par_heard: mean_par_heard(session),
        ate: ate_rmse(&estimate, &truth),
        resamplings: learned.resamplings,
        seconds: learned.seconds,
    }
}

/// The mean PAR of every teaching utterance's acoustic 1-best path.
pub fn mean_par_heard(session: &Session) -> f64 {
    let teachings: Vec<_> = session.teachings().collect();
    teachings
        .iter()
        .zip(&session.truth.utterances)
        .map(|(t, u)| phoneme_accuracy(&t.lattice.best_path(), &u.spoken.syllables))
        .sum::<f64>()
        / teachings.len().max(1) as f64
}

/// Per rename step s, the first step t ≥ s at which the max-weight particle's PRR over
/// the queries of the names given at s (the places renamed then) reaches [`RECOVERED`];
/// the steps needed are t − s.
fn recoveries(session: &Session, learned: &Learned) -> Vec<Recovery> {
    let mut rename_steps: Vec<usize> = session
        .truth
        .queries
        .iter()
        .filter_map(|q| q.held.map(|h| h[0]))
        .filter(|&s| s > 1)
        .collect();
    rename_steps.sort_unstable();
    rename_steps.dedup();
    rename_steps
        .into_iter()
        .map(|step| {
            let renamed = |q: usize| session.truth.queries[q].held.is_some_and(|h| h[0] == step);
            let steps_needed = learned
                .steps
                .iter()
                .filter(|r| r.step >= step)
                .find(|r| {
                    recognition_rates_of(session, r.step, &r.answers, &renamed)
                        .current
                        .is_some_and(|p| p >= RECOVERED)
                })
                .map(|r| r.step - step);
            Recovery { step, steps_needed }
        })
        .collect()
}
