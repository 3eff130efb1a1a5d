//! The place recognition rate (PRR, SpCoSLAM §IV): each place's test utterance
//! ("{name} ni iqte") is answered with a position by the learned model
//! ([`crate::concepts::locate`]); the answer is correct if it lies in the rectangle
//! around the true teaching positions of a place bearing that name (places sharing a
//! name are one concept: either answers "go to the dead end"), grown by 0.5 m on every
//! side.
//!
//! When names change over a session, each place has one test utterance per name it bore.
//! At step t a query is *current* if its place bears its name at t, and is then scored
//! as above against the places bearing that name at t; it is *retired* if its place
//! bore the name only before t, and the retired rate is the fraction of those still
//! answered with the old place (a learner that follows the renaming lets it fall).

use crate::concepts::{locate, ConceptParams, ConceptState};
use crate::lexicon::{Npylm, Scales};
use crate::session::{Session, UtteranceTruth};
use rand::Rng;

/// Margin of the correct rectangle around a place's teaching positions (m).
pub const MARGIN: f64 = 0.5;

/// The rectangle `[min x, min y, max x, max y]` of `place`'s true teaching positions up
/// to step `step`, grown by [`MARGIN`]; `None` if it was not taught by then.
pub fn place_rectangle(session: &Session, place: &str, step: usize) -> Option<[f64; 4]> {
    let mut r: Option<[f64; 4]> = None;
    let taught = session.truth.events.iter().filter(|e| e.step <= step);
    for e in taught.filter(|e| e.place == place) {
        let (x, y) = (e.pose.x, e.pose.y);
        r = Some(match r {
            None => [x, y, x, y],
            Some([a, b, c, d]) => [a.min(x), b.min(y), c.max(x), d.max(y)],
        });
    }
    r.map(|[a, b, c, d]| [a - MARGIN, b - MARGIN, c + MARGIN, d + MARGIN])
}

/// How many of the session's test utterances have a lattice that spells their place's
/// name somewhere ([`crate::speech::Lattice::contains_spelling`]), of how many: a
/// recognizer that must hear the name as a known word finds at most these, so this
/// fraction bounds the PRR a learner reaches by the names alone.
pub fn names_heard_in_queries(session: &Session) -> (usize, usize) {
    let heard = session
        .queries
        .iter()
        .zip(&session.truth.queries)
        .filter(|(q, t)| {
            let [a, b] = t.spoken.name_span;
            q.contains_spelling(&crate::speech::syllable_ids(&t.spoken.syllables[a..b]))
        })
        .count();
    (heard, session.queries.len())
}

/// The steps at which a test utterance's place bears its name (all steps if the
/// session does not say).
fn held(session: &Session, truth: &UtteranceTruth) -> [usize; 2] {
    truth.held.unwrap_or([1, session.meta.steps])
}

/// The two rates at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecognitionRates {
    /// PRR over the names in use (`None`: no named place taught yet).
    pub current: Option<f64>,
    /// Fraction of retired names still answered with their old place (`None`: no
    /// name retired by then).
    pub retired: Option<f64>,
}

/// The rates at step `step` of the answers `answers[q]` to the session's test
/// utterances `q` (`None`: the model gave no position).
pub fn recognition_rates(
    session: &Session,
    step: usize,
    answers: &[Option<[f64; 2]>],
) -> RecognitionRates {
    recognition_rates_of(session, step, answers, &|_| true)
}

/// [`recognition_rates`] over the test utterances `q` with `include(q)`.
pub fn recognition_rates_of(
    session: &Session,
    step: usize,
    answers: &[Option<[f64; 2]>],
    include: &dyn Fn(usize) -> bool,
) -> RecognitionRates {
    let truths = &session.truth.queries;
    let (mut current, mut retired) = ((0usize, 0usize), (0usize, 0usize));
    let asked = truths.iter().zip(answers).enumerate();
    for (q, (truth, answer)) in asked.filter(|(q, _)| include(*q)) {
        let last = held(session, truth)[1];
        if let Some(correct) = answered_correctly(session, step, q, answer) {
            current.1 += 1;
            current.0 += usize::from(correct);
        } else if last < step {
            if let Some(r) = place_rectangle(session, &truth.place, step) {
                retired.1 += 1;
                retired.0 += usize::from(inside(answer, &r));
            }
        }
    }
    let rate = |(hit, asked): (usize, usize)| (asked > 0).then(|| hit as f64 / asked as f64);
    RecognitionRates {
        current: rate(current),
        retired: rate(retired),
    }
}

/// Whether `answer` lies in the rectangle `r` = `[min x, min y, max x, max y]`.
fn inside(answer: &Option<[f64; 2]>, r: &[f64; 4]) -> bool {
    answer.is_some_and(|[x, y]| (r[0]..=r[2]).contains(&x) && (r[1]..=r[3]).contains(&y))
}

/// Whether `answer` to test utterance `q` lies in the rectangle of a place bearing its
/// name at step `step`; `None` if the query is not current then (its place does not
/// bear the name, or no place bearing it was taught yet), so it does not count.
pub fn answered_correctly(
    session: &Session,
    step: usize,
    q: usize,
    answer: &Option<[f64; 2]>,
) -> Option<bool> {
    let rectangles = name_rectangles(session, step, q)?;
    Some(rectangles.iter().any(|r| inside(answer, r)))
}

/// The rectangles ([`place_rectangle`]) of every place bearing test utterance `q`'s name
/// at step `step`: where a correct answer lies; `None` if the query is not current then.
pub fn name_rectangles(session: &Session, step: usize, q: usize) -> Option<Vec<[f64; 4]>> {
    let truths = &session.truth.queries;
    let truth = &truths[q];
    let bears = |u: &UtteranceTruth| (held(session, u)[0]..=held(session, u)[1]).contains(&step);
    if !bears(truth) {
        return None;
    }
    // Every place bearing this name now.
    let rectangles: Vec<[f64; 4]> = truths
        .iter()
        .filter(|u| u.name == truth.name && bears(u))
        .filter_map(|u| place_rectangle(session, &u.place, step))
        .collect();
    (!rectangles.is_empty()).then_some(rectangles)
}

/// Answers of one particle's model to every test utterance of `session`.
pub fn answers<R: Rng + ?Sized>(
    session: &Session,
    model: &Npylm,
    state: &ConceptState,
    scales: Scales,
    params: &ConceptParams,
    rng: &mut R,
) -> Vec<Option<[f64; 2]>> {
    session
        .queries
        .iter()
        .map(|q| locate(model, state, q, scales, params, rng))
        .collect()
}
