//! Grid-based FastSLAM 2.0 (Montemerlo et al. 2003; Grisetti, Stachniss & Burgard 2007),
//! the SLAM half of SpCoSLAM: a Rao-Blackwellized particle filter with one occupancy map
//! per particle, maps shared between particles in copy-on-write patches, particles
//! updated in parallel, each from its own random stream.
//!
//! One update ([`ParticleFilter::update`]), per particle:
//! 1. `sample_motion_model` — the previous pose moved by noisy odometry;
//! 2. `scan_matching` — hill climbing on the scan likelihood against the particle's map;
//! 3. the improved proposal — a Gaussian fitted to likelihood × motion prior around the
//!    optimum, sampled; `measurement_model`: ω_z = the proposal's normaliser;
//! 4. `updated_occupancy_grid` — the scan traced into the particle's map.
//!
//! Then other weight factors may be added, and [`ParticleFilter::resample_if_needed`].

pub mod filter;
pub mod loop_closure;
pub mod map;
pub mod matcher;
pub mod motion;
pub mod motion_fit;
pub mod odometry_scale;
pub mod params;
pub mod pose_graph;
pub mod resample;
pub mod run;
pub mod scan;
mod surfaces;

pub use crate::config::ParamError;
pub use filter::{
    integrate_scan, map_along, FilterStats, Particle, ParticleFilter, PathNode, SlamError,
};
pub use map::{Cell, OccupancyMap};
pub use matcher::{fit_proposal, BeamModel, Likelihood, Match, PoseGaussian};
pub use motion::{motion_log_prior, sample_motion_model};
pub use params::SlamParams;
pub use resample::{effective_sample_size, normalized_weights, systematic_resample};
pub use run::{map_server_grid, run_scans, session_scans, RunOutput, ScanInput};
pub use scan::{BeamTable, PreparedScan};
pub use surfaces::Surface;
