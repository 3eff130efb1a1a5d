//! The scorecard (the paper's Table II plus PRR, segmentation, ATE and time) and the
//! per-step learning curves.

use crate::eval::learning::{ConceptScores, Scorecard, StepScores, RECOVERED};
use crate::eval::queries::QueryAnswer;
use std::fmt::Write as _;

/// A test utterance in words: the name, what was heard, the concept it was taken to
/// name and that concept's commonest words.
pub fn missed_query(q: &QueryAnswer) -> String {
    let concept = match q.concept {
        Some((l, p)) => format!("C{l} (P {p:.2}: {})", q.concept_words_text()),
        None => "no concept".to_string(),
    };
    format!("{} (heard {} → {concept})", q.name, q.heard.join("|"))
}

/// What the scorecard's columns are, printed below its rows.
const SCORECARD_COLUMNS: &str = "\
(max-weight particle at the end) NMI, ARI: concepts C and position distributions i
against the truth (NMI arithmetic-mean normalised); EAR: their numbers L, K; PRR: place
recognition rate; PRRm: its mean over the particles by weight; PRRr: of names a place
no longer bears; words/phrase: words segmented / in the phrase segmentation; names:
place names found as words; NAM: naming accuracy, the fraction of concepts of two or
more events whose name (its most informative word) names the place most of their events
came from; PAR: phoneme accuracy of the recognition with LM_{t-1}; ATE m: RMSE of the
path at the filter updates (trajectory.tum) against truth/poses.tum after a rigid SE(2)
alignment without scale.
";

/// The scorecard as an aligned text table, one row per method (max-weight particle),
/// a key to its columns, then the places sharing a concept, the missed test
/// utterances and the recoveries after renames.
pub fn scorecard_table(cards: &[Scorecard]) -> String {
    let mut out = format!("{:<15}", "method");
    for name in ConceptScores::NAMES {
        let _ = write!(out, " {name:>6}");
    }
    let _ = writeln!(
        out,
        " {:>5} {:>5} {:>5} {:>12} {:>5} {:>5} {:>6} {:>6} {:>6}",
        "PRR", "PRRm", "PRRr", "words/phrase", "names", "NAM", "PAR", "ATE m", "time s"
    );
    for c in cards {
        let _ = write!(out, "{:<15}", c.method.name());
        for v in c.best.values() {
            let _ = write!(out, " {v:>6.3}");
        }
        let _ = writeln!(
            out,
            " {:>5.2} {:>5.2} {:>5} {:>12} {:>5} {:>5} {:>6} {:>6.3} {:>6.1}",
            c.prr,
            c.prr_mean,
            or_dash(c.prr_retired, 2),
            format!("{}/{}", c.words.words, c.words.phrase_words),
            format!("{}/{}", c.words.names_found, c.words.names_taught),
            or_dash(c.naming, 2),
            or_dash(c.par_recognized, 3),
            c.ate,
            c.seconds
        );
    }
    out.push_str(SCORECARD_COLUMNS);
    for c in cards {
        for at in &c.navigation_at {
            if let Some(n) = &at.scores {
                let _ = writeln!(
                    out,
                    "{} at step {}: drove to {} places: SR {:.2}, SPL {:.2}, {} bumps, {} safety stops",
                    c.method.name(),
                    at.step,
                    n.drives,
                    n.success_rate,
                    n.spl,
                    n.bumps,
                    n.stops
                );
            }
        }
        if let Some(n) = &c.navigation {
            let successes = n
                .spl_of_successes
                .map_or("-".to_string(), |s| format!("{s:.2}"));
            let _ = writeln!(
                out,
                "{}: drove to {} places: SR {:.2}, SPL {:.2} ({successes} over the arrivals), {} bumps, {} safety stops, {:.0} s per drive",
                c.method.name(),
                n.drives,
                n.success_rate,
                n.spl,
                n.bumps,
                n.stops,
                n.seconds
            );
        }
    }
    for c in cards.iter().filter(|c| !c.shared_concepts.is_empty()) {
        let pairs: Vec<String> = c
            .shared_concepts
            .iter()
            .map(|[p, q]| format!("{p} + {q}"))
            .collect();
        let _ = writeln!(
            out,
            "{}: differently named places in one concept: {}",
            c.method.name(),
            pairs.join(", ")
        );
    }
    for c in cards {
        for q in c.queries.iter().filter(|q| q.correct == Some(false)) {
            let _ = writeln!(out, "{}: missed {}", c.method.name(), missed_query(q));
        }
    }
    for c in cards.iter().filter(|c| !c.recovery.is_empty()) {
        let _ = write!(
            out,
            "{}: PRR of renamed places ≥ {}",
            c.method.name(),
            RECOVERED
        );
        for r in &c.recovery {
            let _ = match r.steps_needed {
                Some(n) => write!(out, "; renamed at step {}: {n} steps later", r.step),
                None => write!(out, "; renamed at step {}: not by the end", r.step),
            };
        }
        out.push('\n');
    }
    out
}

/// Per-step scores as CSV (max-weight particle `best_*`, weighted particle mean
/// `mean_*`).
pub fn steps_csv(steps: &[StepScores]) -> String {
    let column = |prefix: &str| {
        ["nmi_c", "nmi_i", "ari_c", "ari_i", "ear_l", "ear_k"].map(|n| format!("{prefix}_{n}"))
    };
    let mut out = String::from("step,");
    out.push_str(&column("best").join(","));
    out.push(',');
    out.push_str(&column("mean").join(","));
    out.push_str(",words,morphemes,phrase_words,token_f,names_found,names_taught,name_par,par_heard,par_recognized,prr,prr_retired,naming,nav_sr,nav_spl,concepts,positions,true_concepts,true_positions,seconds\n");
    for s in steps {
        let w = &s.words;
        let _ = write!(out, "{}", s.step);
        for v in s.best.values().iter().chain(&s.mean.values()) {
            let _ = write!(out, ",{v:.6}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{:.6},{},{},{:.6},{:.6},{},{},{},{},{},{},{},{},{},{},{:.3}",
            w.words,
            w.morphemes,
            w.phrase_words,
            w.token.f,
            w.names_found,
            w.names_taught,
            w.name_par,
            s.par_heard,
            optional(s.par_recognized),
            optional(s.prr),
            optional(s.prr_retired),
            optional(s.naming),
            optional(s.nav_sr),
            optional(s.nav_spl),
            s.counts[0],
            s.counts[1],
            s.true_counts[0],
            s.true_counts[1],
            s.seconds
        );
    }
    out
}

/// A table cell: the value with `decimals` decimals, or `-`.
pub fn or_dash(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".to_string(), |p| format!("{p:.decimals$}"))
}

/// A CSV field: the value, or empty.
fn optional(v: Option<f64>) -> String {
    v.map_or_else(String::new, |p| format!("{p:.6}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missed_query_reads_name_heard_words_and_concept() {
        let mut q = QueryAnswer {
            place: "lounge".into(),
            name: "kyuukeijo".into(),
            heard: vec!["kyuukeijo".into(), "niiqte".into()],
            concept: Some((7, 0.371)),
            concept_words: vec![("keNkyuushitsu".into(), 4), ("niimasu".into(), 3)],
            answer: Some([4.5, 15.5]),
            correct: Some(false),
        };
        assert_eq!(
            missed_query(&q),
            "kyuukeijo (heard kyuukeijo|niiqte → C7 (P 0.37: keNkyuushitsu 4, niimasu 3))"
        );
        q.concept = None;
        assert_eq!(
            missed_query(&q),
            "kyuukeijo (heard kyuukeijo|niiqte → no concept)"
        );
    }
}
