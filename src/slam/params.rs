//! Parameters of the SLAM filter, with gmapping's defaults where it has one.

use super::loop_closure::LoopSearch;
use crate::config::{ConfigError, ParamCheck, ParamError, SourceFile};
use crate::math::MotionNoise;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything the filter can be tuned with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlamParams {
    /// Number of particles R.
    pub particles: usize,
    /// Map cell side (m).
    pub resolution: f64,
    /// Travel (m) since the last update that triggers an update.
    pub linear_update: f64,
    /// Turn (rad) since the last update that triggers an update.
    pub angular_update: f64,
    /// Resample when N_eff < `resample_threshold` · R.
    pub resample_threshold: f64,
    /// Odometry noise of `sample_motion_model` (gmapping's srr, srt, str, stt).
    pub motion: MotionNoise,
    /// Least motion standard deviations (m, rad) used in the proposal's motion prior,
    /// for updates forced after almost no motion.
    pub min_motion_sigma: [f64; 2],
    /// Beams beyond this range (m) are not used.
    pub usable_range: f64,
    /// Use every `beam_stride`-th beam in the likelihood (beams far apart are closer to
    /// independent, which the product of beam likelihoods assumes).
    pub beam_stride: usize,
    /// Standard deviation of a beam end point around the surface (m).
    pub hit_sigma: f64,
    /// Weight of the uniform "random reading" component of a beam's likelihood.
    pub random_weight: f64,
    /// A cell is a surface if hits / visits exceeds this.
    pub occupied_threshold: f64,
    /// Initial hill-climbing steps (m, rad), halved when no move improves.
    pub search_step: [f64; 2],
    /// Number of step halvings before the search stops.
    pub refinements: usize,
    /// Matching fails (and the motion sample is kept) when fewer than this fraction of
    /// the beams match a surface at the optimum.
    pub min_matched: f64,
    /// Spacing (m, rad) of the 3×3×3 grid around the optimum on which the proposal
    /// Gaussian is fitted.
    pub proposal_step: [f64; 2],
    /// Fit the odometry noise's translation and rotation variance scales as the filter
    /// runs ([`super::motion_fit`]). On by default: gmapping's fixed noise lets a
    /// single update turn by 20–55° on Killian, whose odometry is better than it says,
    /// and diffuses the particles along the sparse-lidar scenario's corridor, whose
    /// odometry is better too; fitted, both hold (README, "SLAM: big loops").
    pub fit_motion_noise: bool,
    /// Fit the odometry's scale as the filter runs ([`super::odometry_scale`]). On by
    /// default: a travel read long or short bends a big loop before it closes (the
    /// ring scenario's odometry reads 2 % long).
    pub fit_odometry_scale: bool,
    /// The search for returns to old ground ([`LoopSearch`], `[loop_closure]`).
    pub loop_closure: LoopSearch,
}

impl Default for SlamParams {
    fn default() -> Self {
        Self {
            particles: 30,
            resolution: 0.05,
            linear_update: 1.0,
            angular_update: 0.5,
            resample_threshold: 0.5,
            motion: MotionNoise::default(),
            min_motion_sigma: [0.01, 0.005],
            usable_range: 30.0,
            beam_stride: 3,
            hit_sigma: 0.05,
            random_weight: 0.1,
            occupied_threshold: 0.25,
            search_step: [0.05, 0.05],
            refinements: 5,
            min_matched: 0.1,
            proposal_step: [0.02, 0.01],
            fit_motion_noise: true,
            fit_odometry_scale: true,
            loop_closure: LoopSearch::default(),
        }
    }
}

impl SlamParams {
    /// The parameters in the TOML file `path`: any of the fields (the others keep their
    /// defaults), checked ([`SlamParams::validate`]), a refusal pointing at the field's
    /// line and column.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        Self::read_or_default(Some(path))
    }

    /// [`SlamParams::read`] of `path` if given, else the defaults.
    pub fn read_or_default(path: Option<&Path>) -> Result<Self, ConfigError> {
        let Some(path) = path else {
            return Ok(Self::default());
        };
        let file = SourceFile::read(path)?;
        let params: Self = file.parse()?;
        params
            .validate()
            .map_err(|e| file.error(e.name, e.to_string()))?;
        Ok(params)
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = ParamCheck("slam");
        let positive = [
            ("resolution", self.resolution),
            ("usable_range", self.usable_range),
            ("hit_sigma", self.hit_sigma),
            ("min_motion_sigma[0]", self.min_motion_sigma[0]),
            ("min_motion_sigma[1]", self.min_motion_sigma[1]),
            ("search_step[0]", self.search_step[0]),
            ("search_step[1]", self.search_step[1]),
            ("proposal_step[0]", self.proposal_step[0]),
            ("proposal_step[1]", self.proposal_step[1]),
        ];
        for (name, value) in positive {
            check.positive(name, value)?;
        }
        let particles = "at least one particle is needed";
        check.at_least_one("particles", self.particles, particles)?;
        let many = "must be at most 10000 (each particle keeps its own map; gmapping runs 30)";
        check.require(
            self.particles <= MAX_PARTICLES,
            "particles",
            self.particles as f64,
            many,
        )?;
        let fine = "must be in [0.005, 10] m (finer cells outgrow memory: a 100 m world is 4·10⁸ cells a particle at 5 mm)";
        let cell = (MIN_RESOLUTION..=10.0).contains(&self.resolution);
        check.require(cell, "resolution", self.resolution, fine)?;
        check.at_least_one("beam_stride", self.beam_stride, "must be at least 1")?;
        let fractions = [
            ("resample_threshold", self.resample_threshold),
            ("random_weight", self.random_weight),
            ("occupied_threshold", self.occupied_threshold),
            ("min_matched", self.min_matched),
        ];
        for (name, value) in fractions {
            check.fraction(name, value)?;
        }
        check.non_negative("linear_update", self.linear_update)?;
        check.non_negative("angular_update", self.angular_update)?;
        self.loop_closure.validate()
    }
}

/// Pseudo-updates at the odometry's nominal noise and scale that the online fits start
/// from (`fit_motion_noise`, `fit_odometry_scale`): ten updates, about 10 m of path at
/// gmapping's update distance, before the data outweigh the defaults.
pub const FIT_PRIOR: f64 = 10.0;

/// The most particles a filter may run.
pub const MAX_PARTICLES: usize = 10_000;
/// The finest map cell (m).
pub const MIN_RESOLUTION: f64 = 0.005;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SourceFile;

    #[test]
    fn the_shipped_no_loop_closure_file_turns_off_the_search_and_both_fits() {
        let read = SlamParams::read(Path::new("params/no-loop-closure.toml")).unwrap();
        let want = SlamParams {
            fit_motion_noise: false,
            fit_odometry_scale: false,
            loop_closure: LoopSearch {
                enabled: false,
                ..LoopSearch::default()
            },
            ..SlamParams::default()
        };
        assert_eq!(read, want);
    }

    #[test]
    fn a_bad_loop_search_field_is_refused_at_its_line() {
        let text = "particles = 5\n[loop_closure]\nenabled = true\nmin_gap = 3\n";
        let file = SourceFile::from_text("p.toml", text);
        let params: SlamParams = file.parse().unwrap();
        let e = params.validate().unwrap_err();
        assert_eq!(e.name, "loop_closure.min_gap");
        let message = file.error(e.name, e.to_string()).to_string();
        assert!(message.contains("p.toml:4"), "{message}");
    }
}
