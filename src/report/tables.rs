//! The scorecard (the paper's Table II plus PRR, segmentation, ATE and time) and the
//! per-step learning curves.

use crate::eval::learning::{ConceptScores, Scorecard, StepScores};
use std::fmt::Write as _;

/// The scorecard as an aligned text table, one row per method (max-weight particle).
pub fn scorecard_table(cards: &[Scorecard]) -> String {
    let mut out = format!("{:<15}", "method");
    for name in ConceptScores::NAMES {
        let _ = write!(out, " {name:>6}");
    }
    let _ = writeln!(
        out,
        " {:>5} {:>5} {:>12} {:>5} {:>6} {:>6} {:>6}",
        "PRR", "PRRm", "words/phrase", "names", "PAR", "ATE m", "time s"
    );
    for c in cards {
        let _ = write!(out, "{:<15}", c.method.name());
        for v in c.best.values() {
            let _ = write!(out, " {v:>6.3}");
        }
        let _ = writeln!(
            out,
            " {:>5.2} {:>5.2} {:>12} {:>5} {:>6} {:>6.3} {:>6.1}",
            c.prr,
            c.prr_mean,
            format!("{}/{}", c.words.words, c.words.phrase_words),
            format!("{}/{}", c.words.names_found, c.words.names_taught),
            c.par_recognized
                .map_or_else(|| "-".to_string(), |p| format!("{p:.3}")),
            c.ate,
            c.seconds
        );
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
    out.push_str(",words,morphemes,phrase_words,token_f,names_found,names_taught,name_par,par_heard,par_recognized,seconds\n");
    for s in steps {
        let w = &s.words;
        let _ = write!(out, "{}", s.step);
        for v in s.best.values().iter().chain(&s.mean.values()) {
            let _ = write!(out, ",{v:.6}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{:.6},{},{},{:.6},{:.6},{},{:.3}",
            w.words,
            w.morphemes,
            w.phrase_words,
            w.token.f,
            w.names_found,
            w.names_taught,
            w.name_par,
            s.par_heard,
            s.par_recognized
                .map_or_else(String::new, |p| format!("{p:.6}")),
            s.seconds
        );
    }
    out
}
