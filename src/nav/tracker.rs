//! What keeps the robot's pose on its map while it drives: a scan-matching
//! [`Localizer`] against the fixed learned map, or the learner's SLAM filter kept running
//! from where learning left it (its maps growing with what the robot sees).

use super::localizer::Localizer;
use crate::math::Pose2;
use crate::rng::{stream, Channel};
use crate::sensors::LidarConfig;
use crate::slam::{OccupancyMap, ParticleFilter, SlamError, SlamParams};
use rand::RngExt;

/// A pose estimate kept from each frame's odometry and scan.
pub trait Tracker {
    /// The estimate.
    fn pose(&self) -> Pose2;
    /// Takes one frame: odometry `odometry` and the scan `ranges`.
    fn update(&mut self, odometry: Pose2, ranges: &[f32]);
}

impl Tracker for Localizer<'_> {
    fn pose(&self) -> Pose2 {
        Localizer::pose(self)
    }

    fn update(&mut self, odometry: Pose2, ranges: &[f32]) {
        Localizer::update(self, odometry, ranges);
    }
}

/// How the robot keeps its pose while it drives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Tracking {
    /// Odometry and scan matching against the learned map, every frame ([`Localizer`]).
    #[default]
    ScanMatching,
    /// The SLAM filter kept running ([`FilterTracker`]): updates at its thresholds, the
    /// best particle's pose moved by odometry between them.
    Filter,
}

impl Tracking {
    /// The name the command line takes.
    pub fn name(self) -> &'static str {
        match self {
            Tracking::ScanMatching => "scan-matching",
            Tracking::Filter => "filter",
        }
    }
}

impl std::str::FromStr for Tracking {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        [Tracking::ScanMatching, Tracking::Filter]
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| format!("`{s}`: tracking is scan-matching or filter"))
    }
}

/// The SLAM filter kept running while the robot drives.
pub struct FilterTracker {
    filter: ParticleFilter,
    odometry: Pose2,
}

impl FilterTracker {
    /// A filter of `params` for `lidar` going on from `pose` on `map` (the odometry
    /// reading there `odometry`), its draws from the streams of `seed` for the drive
    /// that starts at frame `frame`.
    pub fn new(
        params: SlamParams,
        lidar: &LidarConfig,
        (seed, frame): (u64, usize),
        (map, pose, odometry): (&OccupancyMap, Pose2, Pose2),
    ) -> Result<Self, SlamError> {
        let seed = stream(seed, Channel::Tracking, frame as u64).random::<u64>();
        let filter = ParticleFilter::resumed(params, lidar, seed, (map, pose, odometry))?;
        Ok(Self { filter, odometry })
    }
}

impl Tracker for FilterTracker {
    fn pose(&self) -> Pose2 {
        self.filter
            .pose_at(self.filter.best_index(), &self.odometry)
    }

    fn update(&mut self, odometry: Pose2, ranges: &[f32]) {
        self.odometry = odometry;
        // The scans come from the lidar the filter was made for, so an update cannot
        // fail on their beam count, its one error.
        if self.filter.needs_update(&odometry) && self.filter.update(odometry, ranges).is_ok() {
            self.filter.resample_if_needed();
        }
    }
}
