//! Tracking the robot's pose on a fixed map: each frame's odometry increment predicts,
//! scan matching of its lidar against the map corrects (gmapping's hill climbing and
//! likelihood field, [`crate::slam::Likelihood`]); a scan that matches too little keeps
//! the prediction.

use crate::math::Pose2;
use crate::sensors::LidarConfig;
use crate::slam::{BeamModel, BeamTable, Likelihood, OccupancyMap, PreparedScan, SlamParams};

/// A pose estimate on `map`, kept by odometry and scan matching.
pub struct Localizer<'m> {
    map: &'m OccupancyMap,
    params: SlamParams,
    model: BeamModel,
    table: BeamTable,
    pose: Pose2,
    odometry: Pose2,
}

impl<'m> Localizer<'m> {
    /// Starts at `pose` on `map` (in the map's frame), the odometry reading `odometry`,
    /// for a robot with `lidar` (laser at the robot's centre).
    pub fn new(
        map: &'m OccupancyMap,
        params: SlamParams,
        lidar: &LidarConfig,
        pose: Pose2,
        odometry: Pose2,
    ) -> Self {
        Self {
            map,
            model: BeamModel::new(&params),
            table: BeamTable::new(lidar.geometry(), lidar.beams),
            params,
            pose,
            odometry,
        }
    }

    /// The estimate.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Takes one frame: odometry `odometry` and the scan `ranges`; the new estimate.
    pub fn update(&mut self, odometry: Pose2, ranges: &[f32]) -> Pose2 {
        let delta = self.odometry.between(&odometry);
        self.odometry = odometry;
        let predicted = self.pose.compose(&delta);
        let p = &self.params;
        let scan = PreparedScan::new(
            ranges,
            &self.table,
            &Pose2::default(),
            p.usable_range,
            p.beam_stride,
        );
        let matched = Likelihood::new(self.map, &scan, &self.model).scan_matching(predicted, p);
        self.pose = if matched.matched >= p.min_matched {
            matched.pose
        } else {
            predicted
        };
        self.pose
    }
}
