//! The relation metric of Kümmerle et al. 2009 ("On measuring the accuracy of SLAM
//! algorithms", Autonomous Robots 27): for each ground-truth relation `(i, j, δ*)`, the
//! estimate's relative motion `δ = x_i⁻¹ ⊕ x_j` is compared with `δ*` by
//! `ε = δ*⁻¹ ⊕ δ`; reported are mean ± sd (the population sd: over the relations, divided
//! by their number) of `|trans(ε)|` (m) and `|rot(ε)|` (deg). With them, the median and
//! the worst translational error and the relation it comes from: a few relations that
//! close a loop can set the mean while the median reads the path's local accuracy.

use crate::io::{read_text, tum, Fields, FileError};
use crate::math::{mean_sd, quantile, Pose2, Spread};
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// One relation: the motion from the pose at `t1` to the pose at `t2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relation {
    /// Time stamp of the first pose.
    pub t1: f64,
    /// Time stamp of the second pose.
    pub t2: f64,
    /// The relative motion, in the first pose's frame.
    pub motion: Pose2,
}

/// Parses a relations file: `t1 t2 x y z roll pitch yaw` per line.
pub fn parse_relations(path: &Path, text: &str) -> Result<Vec<Relation>, FileError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let mut f = Fields::new(path, k + 1, line);
        let t1 = f.real("t1")?;
        let t2 = f.real("t2")?;
        let x = f.real("x")?;
        let y = f.real("y")?;
        let _z: f64 = f.real("z")?;
        let _roll: f64 = f.real("roll")?;
        let _pitch: f64 = f.real("pitch")?;
        let yaw = f.real("yaw")?;
        f.end()?;
        out.push(Relation {
            t1,
            t2,
            motion: Pose2::new(x, y, yaw),
        });
    }
    Ok(out)
}

/// Mean and standard deviation of the relation errors, the translational errors' median
/// and the worst of them (NaN where no relation was scored).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RelationScore {
    /// Relations scored.
    pub relations: usize,
    /// Relations whose time stamps were not in the trajectory.
    pub unmatched: usize,
    /// Mean translational error (m).
    pub translation_mean: f64,
    /// Its standard deviation (m).
    pub translation_sd: f64,
    /// Mean rotational error (deg).
    pub rotation_mean: f64,
    /// Its standard deviation (deg).
    pub rotation_sd: f64,
    /// Median translational error (m), by [`quantile`]'s nearest-rank rule.
    pub translation_median: f64,
    /// The largest translational error (m).
    pub translation_max: f64,
    /// The first time stamp of the relation with the largest translational error.
    pub worst_t1: f64,
    /// Its second time stamp.
    pub worst_t2: f64,
}

/// Time-stamp tolerance (s) pairing a trajectory's poses with the relations' times by
/// default: the logs stamp both to the microsecond or millisecond.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Scores `trajectory` (time-stamped poses, any order) against `relations`, matching
/// time stamps within `tolerance` seconds.
pub fn score_relations(
    trajectory: &[(f64, Pose2)],
    relations: &[Relation],
    tolerance: f64,
) -> RelationScore {
    let mut sorted: Vec<(f64, Pose2)> = trajectory.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let find = |t: f64| {
        let i = sorted.partition_point(|(s, _)| *s < t);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|k| sorted.get(k))
            .filter(|(s, _)| (s - t).abs() <= tolerance)
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .map(|(_, p)| *p)
    };
    let mut trans = Vec::new();
    let mut rot = Vec::new();
    let mut worst = (f64::NAN, f64::NAN, f64::NAN);
    let mut unmatched = 0;
    for r in relations {
        let (Some(a), Some(b)) = (find(r.t1), find(r.t2)) else {
            unmatched += 1;
            continue;
        };
        let e = r.motion.between(&a.between(&b));
        let error = e.translation_norm();
        // (Of equal errors, the first.)
        if worst.0.is_nan() || error > worst.0 {
            worst = (error, r.t1, r.t2);
        }
        trans.push(error);
        rot.push(e.theta.abs().to_degrees());
    }
    let (tm, ts) = mean_sd(&trans, Spread::Population);
    let (rm, rs) = mean_sd(&rot, Spread::Population);
    let mut sorted = trans.clone();
    sorted.sort_by(f64::total_cmp);
    RelationScore {
        relations: trans.len(),
        unmatched,
        translation_mean: tm,
        translation_sd: ts,
        rotation_mean: rm,
        rotation_sd: rs,
        translation_median: quantile(&sorted, 0.5).unwrap_or(f64::NAN),
        translation_max: worst.0,
        worst_t1: worst.1,
        worst_t2: worst.2,
    }
}

impl fmt::Display for RelationScore {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} relations ({} unmatched): translation {:.4} ± {:.4} m, rotation {:.3} ± {:.3} deg (mean ± population sd); translation median {:.4} m, worst {:.4} m (t {:.3} → {:.3})",
            self.relations,
            self.unmatched,
            self.translation_mean,
            self.translation_sd,
            self.rotation_mean,
            self.rotation_sd,
            self.translation_median,
            self.translation_max,
            self.worst_t1,
            self.worst_t2
        )
    }
}

/// Why a trajectory cannot be scored against relations.
#[derive(Debug, thiserror::Error)]
pub enum RelationsError {
    /// A file cannot be read or parsed.
    #[error(transparent)]
    File(#[from] FileError),
    /// No relation's two times are among the trajectory's.
    #[error("{trajectory}: none of the {relations_count} relations of {relations} has both times among its poses within {tolerance} s ({span}): a trajectory of another log?")]
    NoneMatched {
        /// The trajectory (a file, or what the caller calls it).
        trajectory: String,
        /// The relations file.
        relations: String,
        /// Its relations.
        relations_count: usize,
        /// The tolerance.
        tolerance: f64,
        /// The trajectory's time span.
        span: String,
    },
}

/// [`score_relations`], refusing a trajectory (named `name` in the error) that matches
/// none of the relations read from `relations_path`.
pub fn score_matched(
    trajectory: &[(f64, Pose2)],
    name: &str,
    relations: &[Relation],
    relations_path: &Path,
    tolerance: f64,
) -> Result<RelationScore, RelationsError> {
    let s = score_relations(trajectory, relations, tolerance);
    if s.relations > 0 {
        return Ok(s);
    }
    let times = trajectory.iter().map(|(t, _)| *t);
    let span = match (times.clone().reduce(f64::min), times.reduce(f64::max)) {
        (Some(a), Some(b)) => format!("its poses span t = {a:.3} … {b:.3} s"),
        _ => "it has no poses".into(),
    };
    Err(RelationsError::NoneMatched {
        trajectory: name.to_string(),
        relations: relations_path.display().to_string(),
        relations_count: relations.len(),
        tolerance,
        span,
    })
}

/// Scores the TUM trajectory file `trajectory` against the relations file `relations`
/// ([`score_matched`]).
pub fn score_relation_files(
    trajectory: &Path,
    relations: &Path,
    tolerance: f64,
) -> Result<RelationScore, RelationsError> {
    let poses = tum::parse_trajectory(trajectory, &read_text(trajectory)?)?;
    let relation_list = parse_relations(relations, &read_text(relations)?)?;
    let name = trajectory.display().to_string();
    score_matched(&poses, &name, &relation_list, relations, tolerance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_hand_computed_example() {
        // Estimate: start at the origin, then 1 m ahead but turned 0.1 rad, then 2 m ahead.
        let traj = vec![
            (0.0, Pose2::new(0.0, 0.0, 0.0)),
            (1.0, Pose2::new(1.0, 0.0, 0.1)),
            (2.0, Pose2::new(2.0, 0.0, 0.0)),
        ];
        // Truth: 1 m straight ahead without turning, twice.
        let rels = vec![
            Relation {
                t1: 0.0,
                t2: 1.0,
                motion: Pose2::new(1.0, 0.0, 0.0),
            },
            Relation {
                t1: 1.0,
                t2: 2.0,
                motion: Pose2::new(1.0, 0.0, 0.0),
            },
            Relation {
                t1: 5.0,
                t2: 6.0,
                motion: Pose2::new(1.0, 0.0, 0.0),
            },
        ];
        let s = score_relations(&traj, &rels, 1e-6);
        assert_eq!((s.relations, s.unmatched), (2, 1));
        // Relation 1: δ = (1, 0, 0.1), ε = (0, 0, 0.1): 0 m, 5.7296 deg.
        // Relation 2: δ = x1⁻¹ ⊕ x2 = (cos 0.1, −sin 0.1, −0.1); ε = δ* ⁻¹ ⊕ δ =
        //   (cos 0.1 − 1, −sin 0.1, −0.1): |t| = sqrt((1 − cos 0.1)² + sin² 0.1).
        let t2 = ((1.0 - 0.1f64.cos()).powi(2) + 0.1f64.sin().powi(2)).sqrt();
        assert!((s.translation_mean - t2 / 2.0).abs() < 1e-12);
        assert!((s.translation_sd - t2 / 2.0).abs() < 1e-12);
        assert!((s.rotation_mean - 0.1f64.to_degrees()).abs() < 1e-9);
        assert!(s.rotation_sd.abs() < 1e-9);
        // Errors 0 and t2: the median of two is the upper one, the worst is relation 2.
        assert_eq!(s.translation_median, s.translation_max);
        assert!((s.translation_max - t2).abs() < 1e-12);
        assert_eq!((s.worst_t1, s.worst_t2), (1.0, 2.0));
    }

    #[test]
    fn no_scored_relation_leaves_the_median_and_the_worst_undefined() {
        let rels = [Relation {
            t1: 5.0,
            t2: 6.0,
            motion: Pose2::new(1.0, 0.0, 0.0),
        }];
        let s = score_relations(&[(0.0, Pose2::default())], &rels, 1e-6);
        assert_eq!((s.relations, s.unmatched), (0, 1));
        assert!(s.translation_median.is_nan() && s.translation_max.is_nan());
        assert!(s.worst_t1.is_nan() && s.worst_t2.is_nan());
    }
}
