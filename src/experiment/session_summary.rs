//! What `simulate` and `run` say of a simulated session.

use crate::eval::place_recognition::names_heard_in_queries;
use crate::session::Session;

/// The session in two lines: scenario, seed, teaching steps, frames, time and distance
/// driven; then its test utterances, and how many of their lattices spell the name.
pub fn session_summary(session: &Session) -> String {
    let meta = &session.meta;
    let poses = session.truth.poses.windows(2);
    let distance: f64 = poses.map(|w| w[0].between(&w[1]).translation_norm()).sum();
    let (heard, queries) = names_heard_in_queries(session);
    format!(
        "{} (seed {}): {} teaching steps, {} frames ({:.0} s, {distance:.0} m driven)\ntest utterances: {queries}, {heard} of whose lattices spell the place's name (the PRR an exact-word recognizer can reach by the names alone)",
        meta.scenario,
        meta.seed,
        meta.steps,
        meta.frames,
        meta.frames as f64 * meta.frame_period,
    )
}
