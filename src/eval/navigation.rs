//! Scores of navigation from speech: success (the robot stops inside the named place's
//! PRR rectangle), SPL, bumps and time.

use serde::{Deserialize, Serialize};

/// How a drive ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// At its goal, by its own estimate (whether it truly arrived is for scoring).
    Stopped,
    /// No goal: the utterance gave no position.
    NoGoal,
    /// No free cell near the goal, or no path to it, on the robot's map.
    Unreachable,
    /// The time limit passed first.
    TimedOut,
    /// Its way was blocked (a safety stop or a bump) more often than the limit allows.
    Blocked,
}

/// One drive, as scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriveScore {
    /// The place the utterance names.
    pub place: String,
    /// How the drive ended.
    pub outcome: Outcome,
    /// The goal it drove to (the recognized position moved into free space), if any.
    pub goal: Option<[f64; 2]>,
    /// Where it truly stopped.
    pub end: [f64; 2],
    /// The true path driven, every fifth frame and the last.
    #[serde(default)]
    pub path: Vec<[f64; 2]>,
    /// Whether the robot's true pose at the end lies inside the place's rectangle (its
    /// teaching positions grown by the PRR margin).
    pub success: bool,
    /// The length of the path driven (m).
    pub length: f64,
    /// The shortest path from the start to the rectangle in the true world (m); `None`
    /// if the world gives none.
    pub shortest: Option<f64>,
    /// Moves refused because the robot would have touched a wall or box.
    pub bumps: usize,
    /// Moves not made because the lidar saw something in the way (safety stops).
    #[serde(default)]
    pub stops: usize,
    /// Simulated time (s).
    pub seconds: f64,
}

impl DriveScore {
    /// Success weighted by path length, `S · ℓ / max(p, ℓ)` (Anderson et al. 2018, "On
    /// Evaluation of Embodied Navigation Agents"): 1 for a success along the shortest
    /// path, less for a longer one, 0 for a failure.
    pub fn spl(&self) -> f64 {
        match (self.success, self.shortest) {
            (true, Some(l)) if l <= 0.0 => 1.0,
            (true, Some(l)) => l / self.length.max(l),
            _ => 0.0,
        }
    }
}

/// Navigation scores over a set of drives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NavScores {
    /// Drives.
    pub drives: usize,
    /// Success rate SR.
    pub success_rate: f64,
    /// Mean SPL over all drives.
    pub spl: f64,
    /// Mean SPL over the successful drives (how directly the robot went when it got
    /// there); `None` without a success.
    pub spl_of_successes: Option<f64>,
    /// Bumps in all.
    pub bumps: usize,
    /// Safety stops in all.
    #[serde(default)]
    pub stops: usize,
    /// Mean simulated time per drive (s).
    pub seconds: f64,
}

impl NavScores {
    /// The scores of `drives`; `None` for no drives.
    pub fn of(drives: &[DriveScore]) -> Option<Self> {
        if drives.is_empty() {
            return None;
        }
        let n = drives.len() as f64;
        let successes: Vec<&DriveScore> = drives.iter().filter(|d| d.success).collect();
        Some(Self {
            drives: drives.len(),
            success_rate: successes.len() as f64 / n,
            spl: drives.iter().map(DriveScore::spl).sum::<f64>() / n,
            spl_of_successes: (!successes.is_empty())
                .then(|| successes.iter().map(|d| d.spl()).sum::<f64>() / successes.len() as f64),
            bumps: drives.iter().map(|d| d.bumps).sum(),
            stops: drives.iter().map(|d| d.stops).sum(),
            seconds: drives.iter().map(|d| d.seconds).sum::<f64>() / n,
        })
    }
}

/// The drives made at one teaching step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavAtStep {
    /// The teaching step.
    pub step: usize,
    /// The scores of its drives.
    pub scores: Option<NavScores>,
    /// Its drives.
    pub drives: Vec<DriveScore>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(success: bool, length: f64, shortest: Option<f64>) -> DriveScore {
        DriveScore {
            place: "p".into(),
            outcome: Outcome::Stopped,
            goal: None,
            end: [0.0, 0.0],
            path: Vec::new(),
            success,
            length,
            shortest,
            bumps: 1,
            stops: 2,
            seconds: 10.0,
        }
    }

    #[test]
    fn spl_is_its_definition_on_hand_worked_drives() {
        // Anderson et al.: S_i · l_i / max(p_i, l_i), averaged over the drives.
        let drives = [
            drive(true, 10.0, Some(8.0)), // 8 / 10 = 0.8
            drive(true, 6.0, Some(8.0)),  // shorter than the shortest (a cell's rounding): 1
            drive(false, 3.0, Some(8.0)), // a failure: 0
            drive(true, 4.0, Some(2.0)),  // 2 / 4 = 0.5
        ];
        let spl: Vec<f64> = drives.iter().map(DriveScore::spl).collect();
        assert_eq!(spl, vec![0.8, 1.0, 0.0, 0.5]);
        let s = NavScores::of(&drives).unwrap();
        assert_eq!(s.drives, 4);
        assert_eq!(s.success_rate, 0.75);
        assert!((s.spl - 2.3 / 4.0).abs() < 1e-15);
        assert!((s.spl_of_successes.unwrap() - 2.3 / 3.0).abs() < 1e-15);
        assert_eq!((s.bumps, s.stops, s.seconds), (4, 8, 10.0));
        assert_eq!(NavScores::of(&[]), None);
        assert_eq!(drive(true, 0.0, Some(0.0)).spl(), 1.0, "already there");
        assert_eq!(drive(true, 5.0, None).spl(), 0.0, "no true path: no credit");
    }
}
