//! What `simulate` and `run` say of a simulated session.

use crate::eval::name_evidence::name_evidence;
use crate::eval::place_recognition::names_heard_in_queries;
use crate::session::Session;

/// The session in three lines: scenario, seed, teaching steps, frames, time and
/// distance driven; its test utterances, and how many of their lattices spell the name;
/// its names, and how many of them the teaching lattices outvote
/// ([`crate::eval::name_evidence`]).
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
    ) + &outvoted_line(session)
}

/// The names line of [`session_summary`] (empty for a session without teaching).
fn outvoted_line(session: &Session) -> String {
    let names = name_evidence(session);
    if names.is_empty() {
        return String::new();
    }
    let outvoted: Vec<String> = names
        .iter()
        .filter_map(|n| {
            let (rival, count) = n.outvoted_by()?;
            Some(format!("{} {} against {rival} {count}", n.name, n.spelled))
        })
        .collect();
    let taught = names.len();
    if outvoted.is_empty() {
        return format!(
            "\nnames taught: {taught}, none outvoted (no spelling one syllable away is on more of a name's teaching lattices than the name)"
        );
    }
    format!(
        "\nnames taught: {taught}, {} of them outvoted: a spelling one syllable away is on more of their teaching lattices: {} (a learner naming each concept as its lattices agree names those wrong)",
        outvoted.len(),
        outvoted.join(", "),
    )
}
