//! Many trials of the same scenario: each trial's scorecards and curves, and their
//! aggregate as mean ± sd (table) and per-step mean ± sd curves (CSV).

use crate::engine::Method;
use crate::eval::learning::{ConceptScores, Scorecard, StepScores};
use crate::math::{mean_sd, Spread};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One trial (one seed) of every method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Trial index, from 0.
    pub trial: usize,
    /// The seed of its session and learners.
    pub seed: u64,
    /// What it was run with (`None` in trial files written before it was recorded).
    #[serde(default)]
    pub setup: Option<SweepSetup>,
    /// Per method, its scorecard and per-step scores.
    pub methods: Vec<(Scorecard, Vec<StepScores>)>,
}

/// What the trials of a sweep were run with. One table holds the trials of one setup:
/// shards merged, or trials kept from an earlier run into the same directory, must
/// agree on every field but the trial count (trial j is the same trial whatever the
/// total, so a sweep can be extended).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSetup {
    /// The scenario's name.
    pub scenario: String,
    /// A digest of the scenario's and its world's file texts
    /// ([`SweepSetup::digest`]).
    pub sources: String,
    /// The seed of trial 0 (trial j uses this + j).
    pub seed: u64,
    /// Trials in the whole sweep (of all shards) when it was run; recorded, not
    /// compared.
    pub trials: usize,
    /// The methods, in order.
    pub methods: Vec<String>,
    /// The learner's settings and the SLAM filter's parameters, as `name = value`.
    pub settings: Vec<(String, String)>,
    /// The program that ran it (`spcoslam x.y.z`).
    pub generator: String,
}

impl SweepSetup {
    /// A digest of `texts`: SHA-256 (hex) of each text's length (8 bytes, little-endian)
    /// and bytes in turn, the same on every machine, toolchain and version.
    pub fn digest(texts: &[&str]) -> String {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for text in texts {
            h.update((text.len() as u64).to_le_bytes());
            h.update(text.as_bytes());
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Every field that defines a trial as `(name, value)`, the settings last.
    fn fields(&self) -> Vec<(String, String)> {
        let mut fields: Vec<(String, String)> = [
            ("scenario", self.scenario.clone()),
            ("scenario files", self.sources.clone()),
            ("seed", self.seed.to_string()),
            ("methods", self.methods.join(",")),
            ("program", self.generator.clone()),
        ]
        .map(|(name, value)| (name.to_string(), value))
        .into();
        fields.extend(self.settings.iter().cloned());
        fields
    }

    /// The first field in which `other` differs from `self`: `(field, self's value,
    /// other's)`; `None` if they agree.
    pub fn difference(&self, other: &Self) -> Option<(String, String, String)> {
        let (mine, theirs) = (self.fields(), other.fields());
        let value = |fields: &[(String, String)], name: &str| {
            let found = fields.iter().find(|(n, _)| n == name);
            found.map_or_else(|| "(none)".to_string(), |(_, v)| v.clone())
        };
        let differs = |name: &&String| value(&mine, name) != value(&theirs, name);
        let name = mine.iter().chain(&theirs).map(|(n, _)| n).find(differs)?;
        Some((name.clone(), value(&mine, name), value(&theirs, name)))
    }
}

/// The scorecard values aggregated, with their column names; with `renames`, also the
/// retired-name rate and the steps needed to recover after a rename (a rename never
/// recovered from counts as the steps left in the session); with `navigation`, SR and SPL
/// (NaN for a card without drives, the `truth` row's).
fn card_values(
    c: &Scorecard,
    renames: bool,
    navigation: bool,
    steps: usize,
) -> Vec<(&'static str, f64)> {
    let mut v: Vec<(&'static str, f64)> = ConceptScores::NAMES
        .iter()
        .copied()
        .zip(c.best.values())
        .collect();
    v.extend([("PRR", c.prr), ("PRR mean", c.prr_mean)]);
    if renames {
        let needed: Vec<f64> = c
            .recovery
            .iter()
            .map(|r| r.steps_needed.unwrap_or(steps + 1 - r.step) as f64)
            .collect();
        v.extend([
            ("PRR retired", c.prr_retired.unwrap_or(f64::NAN)),
            (
                "recovery",
                // None for a card without per-step records (the truth row).
                if needed.is_empty() {
                    f64::NAN
                } else {
                    needed.iter().sum::<f64>() / needed.len() as f64
                },
            ),
        ]);
    }
    v.extend([
        ("words", c.words.words as f64),
        ("names", c.words.names_found as f64),
        ("naming", c.naming.unwrap_or(f64::NAN)),
        ("token F", c.words.token.f),
        ("ATE m", c.ate),
    ]);
    if navigation {
        let nav = c.navigation.as_ref();
        v.extend([
            ("SR", nav.map_or(f64::NAN, |n| n.success_rate)),
            ("SPL", nav.map_or(f64::NAN, |n| n.spl)),
        ]);
    }
    v.push(("time s", c.seconds));
    v
}

/// Methods in the order they first appear.
fn methods(trials: &[TrialResult]) -> Vec<Method> {
    let mut out: Vec<Method> = Vec::new();
    for t in trials {
        for (c, _) in &t.methods {
            if !out.contains(&c.method) {
                out.push(c.method);
            }
        }
    }
    out
}

/// The table: one row per method, each column `mean ± sd` over trials (the sample
/// standard deviation, as its last line says).
pub fn sweep_table(trials: &[TrialResult]) -> String {
    let mut out = String::new();
    let ms = methods(trials);
    let Some(first) = trials.iter().flat_map(|t| &t.methods).next() else {
        return "no trials\n".to_string();
    };
    let renames = trials
        .iter()
        .flat_map(|t| &t.methods)
        .any(|(c, _)| !c.recovery.is_empty() || c.prr_retired.is_some());
    let navigation = trials
        .iter()
        .flat_map(|t| &t.methods)
        .any(|(c, _)| c.navigation.is_some());
    let steps = first.1.last().map_or(0, |s| s.step);
    let values = |c: &Scorecard| card_values(c, renames, navigation, steps);
    let names: Vec<&str> = values(&first.0).iter().map(|v| v.0).collect();
    let _ = write!(out, "{:<15} {:>3}", "method", "n");
    for n in &names {
        let _ = write!(out, " {n:>13}");
    }
    out.push('\n');
    for m in ms {
        let cards: Vec<&Scorecard> = trials
            .iter()
            .flat_map(|t| &t.methods)
            .map(|(c, _)| c)
            .filter(|c| c.method == m)
            .collect();
        let _ = write!(out, "{:<15} {:>3}", m.name(), cards.len());
        for (i, _) in names.iter().enumerate() {
            let v: Vec<f64> = cards.iter().map(|c| values(c)[i].1).collect();
            let (mean, sd) = mean_sd(&v, Spread::Sample);
            let _ = write!(out, " {:>13}", format!("{mean:.3}±{sd:.3}"));
        }
        out.push('\n');
    }
    out.push_str("(mean ± sample standard deviation over the trials)\n");
    out
}

/// Names of the curve metrics, in [`Curve::values`] order.
pub const CURVE_METRICS: [&str; 16] = [
    "nmi_c",
    "nmi_i",
    "ari_c",
    "ari_i",
    "ear_l",
    "ear_k",
    "words",
    "names_found",
    "prr",
    "prr_retired",
    "ate_online",
    "morphemes",
    "phrase_words",
    "naming",
    "nav_sr",
    "nav_spl",
];

/// The curve metrics of one step (`None`: not defined at this step).
fn curve_values(s: &StepScores) -> [Option<f64>; CURVE_METRICS.len()] {
    let [nmi_c, nmi_i, ari_c, ari_i, ear_l, ear_k] = s.best.values();
    [
        Some(nmi_c),
        Some(nmi_i),
        Some(ari_c),
        Some(ari_i),
        Some(ear_l),
        Some(ear_k),
        Some(s.words.words as f64),
        Some(s.words.names_found as f64),
        s.prr,
        s.prr_retired,
        s.ate_online,
        Some(s.words.morphemes as f64),
        Some(s.words.phrase_words as f64),
        s.naming,
        s.nav_sr,
        s.nav_spl,
    ]
}

/// One step of a curve: the step, the number of trials, and `(mean, sd)` of each metric
/// of [`CURVE_METRICS`] (NaN where no trial defines it).
pub type CurvePoint = (usize, usize, [(f64, f64); CURVE_METRICS.len()]);

/// One method's learning curves over trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The method.
    pub method: Method,
    /// Per step: the step, the number of trials, and `(mean, sd)` of each metric of
    /// [`CURVE_METRICS`] (max-weight particle).
    pub values: Vec<CurvePoint>,
}

/// The learning curves of every method in `trials`.
pub fn sweep_curves(trials: &[TrialResult]) -> Vec<Curve> {
    methods(trials)
        .into_iter()
        .map(|m| {
            let runs: Vec<&Vec<StepScores>> = trials
                .iter()
                .flat_map(|t| &t.methods)
                .filter(|(c, _)| c.method == m)
                .map(|(_, s)| s)
                .collect();
            let steps = runs.iter().map(|r| r.len()).max().unwrap_or(0);
            let values = (0..steps)
                .map(|k| {
                    let at: Vec<&StepScores> = runs.iter().filter_map(|r| r.get(k)).collect();
                    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); CURVE_METRICS.len()];
                    for s in &at {
                        for (c, v) in columns.iter_mut().zip(curve_values(s)) {
                            c.extend(v);
                        }
                    }
                    let mut stats = [(0.0, 0.0); CURVE_METRICS.len()];
                    for (slot, c) in stats.iter_mut().zip(&columns) {
                        *slot = mean_sd(c, Spread::Sample);
                    }
                    (at[0].step, at.len(), stats)
                })
                .collect();
            Curve { method: m, values }
        })
        // The truth row has a final score only.
        .filter(|c| !c.values.is_empty())
        .collect()
}

/// The curves as CSV: method, step, trials, then mean and sd of each metric.
pub fn sweep_curves_csv(trials: &[TrialResult]) -> String {
    let mut out = String::from("method,step,trials");
    for n in CURVE_METRICS {
        let _ = write!(out, ",{n}_mean,{n}_sd");
    }
    out.push('\n');
    for c in sweep_curves(trials) {
        for (step, n, stats) in &c.values {
            let _ = write!(out, "{},{step},{n}", c.method.name());
            for (mean, sd) in stats {
                let _ = write!(out, ",{mean:.6},{sd:.6}");
            }
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::SweepSetup;

    #[test]
    fn the_digest_is_sha256_of_lengths_and_texts() {
        // Values from Python's hashlib: sha256(pack('<Q', n) + text).
        assert_eq!(
            SweepSetup::digest(&[""]),
            "af5570f5a1810b7af78caf4bc70a660f0df51e42baf91d4de5b2328de0e83dfc"
        );
        assert_eq!(
            SweepSetup::digest(&["abc"]),
            "ce91dc5eec0139adf091900d225971d6ad246a845bad791b5693a9d0d55dd391"
        );
        // The lengths keep texts apart that concatenate alike.
        assert_ne!(
            SweepSetup::digest(&["ab", "c"]),
            SweepSetup::digest(&["a", "bc"])
        );
    }
}
