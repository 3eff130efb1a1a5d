//! The Rao-Blackwellized particle filter: the SLAM part of SpCoSLAM's Algorithm 1.

use super::loop_closure::{find_loop, LoopMatch, LoopOutcome, ScanPoints};
use super::map::{live_patches, OccupancyMap};
use super::matcher::{fit_proposal, BeamModel, Likelihood, PoseGaussian};
use super::motion::{motion_log_prior, sample_motion_model};
use super::motion_fit::MotionNoiseFit;
use super::odometry_scale::{scaled, weighted_scale, ScaleFit};
use super::params::{SlamParams, FIT_PRIOR};
use super::pose_graph::{optimize, path_edges, Edge};
use super::resample::{effective_sample_size, normalized_weights, systematic_resample};
use super::scan::{end_points, BeamTable, PreparedScan};
use crate::config::{budget, BudgetError, ParamError};
use crate::math::{MotionNoise, Pose2};
use crate::rng::{stream, Channel};
use crate::sensors::LaserGeometry;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// One hypothesis: a pose, a map, a log-weight and its place in the trajectory tree.
#[derive(Debug, Clone)]
pub struct Particle {
    /// Pose at the last update.
    pub pose: Pose2,
    /// Unnormalised log-weight (normalised so that the maximum is 0 after each update).
    pub log_weight: f64,
    /// The particle's own map.
    pub map: OccupancyMap,
    /// Its latest node in the trajectory tree.
    pub node: usize,
    /// Its fit of the odometry's scale (used when `fit_odometry_scale` is set).
    pub odometry_scale: ScaleFit,
}

/// A node of the trajectory tree: the pose a particle had at one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathNode {
    /// Pose.
    pub pose: Pose2,
    /// Update index.
    pub update: usize,
    /// The node of the same lineage at the previous update.
    pub parent: Option<usize>,
}

/// Counters of a run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct FilterStats {
    /// Filter updates done.
    pub updates: usize,
    /// Particle updates where matching failed and the motion sample was kept.
    pub fallbacks: usize,
    /// Resamplings done.
    pub resamplings: usize,
    /// N_eff after each update, before resampling.
    pub effective_sample_sizes: Vec<f64>,
    /// Loop searches made (`loop_closure.enabled`).
    pub loop_searches: usize,
    /// Loops closed: searches that corrected the path.
    pub loop_closures: usize,
}

/// Why the filter cannot be built or fed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SlamError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A scan has another number of beams than the laser.
    #[error("scan has {got} beams, the laser {want}")]
    BeamCount {
        /// In the scan.
        got: usize,
        /// Of the laser.
        want: usize,
    },
    /// Whoever watched the progress asked to stop.
    #[error("stopped after scan {done} of {total}")]
    Stopped {
        /// Scans processed.
        done: usize,
        /// Scans in all.
        total: usize,
    },
    /// The particles' maps have outgrown the memory budget.
    #[error(transparent)]
    Memory(#[from] BudgetError),
    /// A factor vector has the wrong length.
    #[error("{got} weight factors for {want} particles")]
    FactorCount {
        /// Given.
        got: usize,
        /// Particles.
        want: usize,
    },
}

/// The grid-based FastSLAM 2.0 filter.
#[derive(Debug, Clone)]
pub struct ParticleFilter {
    params: SlamParams,
    model: BeamModel,
    table: BeamTable,
    laser: Pose2,
    seed: u64,
    particles: Vec<Particle>,
    tree: Vec<PathNode>,
    /// Odometry reading at each update.
    update_odometry: Vec<Pose2>,
    /// The ranges of each update's scan, kept for the loop search.
    update_ranges: Vec<Vec<f32>>,
    /// Every loop closed so far, as pose-graph edges between update indices.
    loop_edges: Vec<Edge>,
    /// The last search's match, if it was larger than the drift bound.
    unconfirmed: Option<LoopMatch>,
    /// The odometry noise's fit so far (used when `fit_motion_noise` is set).
    noise_fit: MotionNoiseFit,
    stats: FilterStats,
}

impl ParticleFilter {
    /// A filter for a laser of `beams` rays with `geometry`, mounted at `laser` in the
    /// robot frame; every random draw comes from streams of `seed`.
    pub fn new(
        params: SlamParams,
        geometry: LaserGeometry,
        beams: usize,
        laser: Pose2,
        seed: u64,
    ) -> Result<Self, SlamError> {
        params.validate()?;
        Ok(Self {
            model: BeamModel::new(&params),
            table: BeamTable::new(geometry, beams),
            params,
            laser,
            seed,
            particles: Vec::new(),
            tree: Vec::new(),
            update_odometry: Vec::new(),
            update_ranges: Vec::new(),
            loop_edges: Vec::new(),
            unconfirmed: None,
            noise_fit: MotionNoiseFit::new(FIT_PRIOR),
            stats: FilterStats::default(),
        })
    }

    /// A filter for a simulated lidar mounted at the robot's centre.
    pub fn for_lidar(
        params: SlamParams,
        lidar: &crate::sensors::LidarConfig,
        seed: u64,
    ) -> Result<Self, SlamError> {
        Self::new(
            params,
            lidar.geometry(),
            lidar.beams,
            Pose2::default(),
            seed,
        )
    }

    /// A filter for `lidar` that goes on from `pose` on `map`, the odometry reading there
    /// `odometry`: every particle starts with them, as a learner's filter would keep
    /// running after its session (its best particle's pose and map).
    pub fn resumed(
        params: SlamParams,
        lidar: &crate::sensors::LidarConfig,
        seed: u64,
        (map, pose, odometry): (&OccupancyMap, Pose2, Pose2),
    ) -> Result<Self, SlamError> {
        let mut filter = Self::for_lidar(params, lidar, seed)?;
        filter.particles = (0..params.particles)
            .map(|node| Particle {
                pose,
                log_weight: 0.0,
                map: map.clone(),
                node,
                odometry_scale: ScaleFit::new(FIT_PRIOR),
            })
            .collect();
        let root = PathNode {
            pose,
            update: 0,
            parent: None,
        };
        filter.tree = vec![root; params.particles];
        filter.update_odometry.push(odometry);
        Ok(filter)
    }

    /// The parameters.
    pub fn params(&self) -> &SlamParams {
        &self.params
    }

    /// The particles (empty before the first scan).
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// The tabulated beam model.
    pub fn beam_model(&self) -> &BeamModel {
        &self.model
    }

    /// The laser's per-beam table.
    pub fn beam_table(&self) -> &BeamTable {
        &self.table
    }

    /// The laser's pose in the robot frame.
    pub fn laser(&self) -> &Pose2 {
        &self.laser
    }

    /// Counters so far.
    pub fn stats(&self) -> &FilterStats {
        &self.stats
    }

    /// Odometry reading at the last update, if any.
    pub fn last_update_odometry(&self) -> Option<Pose2> {
        self.update_odometry.last().copied()
    }

    /// Whether the odometry has moved past the update thresholds since the last update.
    pub fn needs_update(&self, odometry: &Pose2) -> bool {
        match self.last_update_odometry() {
            None => true,
            Some(last) => {
                let u = last.between(odometry);
                u.translation_norm() >= self.params.linear_update
                    || u.theta.abs() >= self.params.angular_update
            }
        }
    }

    /// The particle of highest weight.
    pub fn best_index(&self) -> usize {
        self.particles
            .iter()
            .enumerate()
            .max_by(|a, b| {
                a.1.log_weight
                    .total_cmp(&b.1.log_weight)
                    .then(b.0.cmp(&a.0))
            })
            .map_or(0, |(i, _)| i)
    }

    /// The pose of particle `i` at the time of `odometry`: its pose at the last update
    /// moved by the odometry since.
    pub fn pose_at(&self, i: usize, odometry: &Pose2) -> Pose2 {
        let last = self.last_update_odometry().unwrap_or(*odometry);
        self.particles[i].pose.compose(&last.between(odometry))
    }

    /// One filter update (Algorithm 1, lines 5–10 and 16, for every particle in parallel):
    /// `sample_motion_model`, `scan_matching`, the improved proposal and `measurement_model`
    /// (ω_z), and `updated_occupancy_grid`. Weights are left unresampled, so other factors
    /// can be multiplied in ([`ParticleFilter::add_log_weights`]) before
    /// [`ParticleFilter::resample_if_needed`].
    pub fn update(&mut self, odometry: Pose2, ranges: &[f32]) -> Result<(), SlamError> {
        if ranges.len() != self.table.beams() {
            return Err(SlamError::BeamCount {
                got: ranges.len(),
                want: self.table.beams(),
            });
        }
        let p = self.params;
        let scan = PreparedScan::new(
            ranges,
            &self.table,
            &self.laser,
            p.usable_range,
            p.beam_stride,
        );
        let update = self.update_odometry.len();
        match self.last_update_odometry() {
            None => {
                let mut map = OccupancyMap::new(p.resolution, p.occupied_threshold);
                integrate_scan(&mut map, &odometry, &scan);
                self.particles = (0..p.particles)
                    .map(|_| Particle {
                        pose: odometry,
                        log_weight: 0.0,
                        map: map.clone(),
                        node: 0,
                        odometry_scale: ScaleFit::new(FIT_PRIOR),
                    })
                    .collect();
            }
            Some(last) => self.move_particles(&last.between(&odometry), &scan),
        }
        // Kept while they cover every update: a resumed filter lacks its map's scans.
        if p.loop_closure.enabled && self.update_ranges.len() == update {
            self.update_ranges.push(ranges.to_vec());
        }
        let (patches, bytes) = live_patches();
        let kept = self.update_ranges.len() * ranges.len() * size_of::<f32>();
        let what = || {
            let scans = if kept > 0 {
                " and the scans kept for the loop search"
            } else {
                ""
            };
            format!(
                "the maps after filter update {update} ({patches} patches of 32 × 32 cells, in every map alive){scans}"
            )
        };
        budget::check(what, (bytes + kept) as f64)?;
        for particle in &mut self.particles {
            let parent = (update > 0).then_some(particle.node);
            self.tree.push(PathNode {
                pose: particle.pose,
                update,
                parent,
            });
            particle.node = self.tree.len() - 1;
        }
        self.update_odometry.push(odometry);
        let max = self
            .particles
            .iter()
            .map(|q| q.log_weight)
            .fold(f64::NEG_INFINITY, f64::max);
        for q in &mut self.particles {
            q.log_weight -= max;
        }
        self.stats.updates += 1;
        Ok(())
    }

    /// Every particle moved by the odometry motion `odometry` and updated with `scan`
    /// (in parallel); with `fit_odometry_scale` the motion is the odometry's times the
    /// fitted scale, with `fit_motion_noise` its noise the fitted one, and both fits
    /// then learn from the moves made.
    fn move_particles(&mut self, odometry: &Pose2, scan: &PreparedScan) {
        let p = self.params;
        let noise = if p.fit_motion_noise {
            self.noise_fit.noise(&p.motion)
        } else {
            p.motion
        };
        let u = if p.fit_odometry_scale {
            let fits = self.particles.iter().map(|q| &q.odometry_scale);
            scaled(odometry, weighted_scale(fits, &self.weights()))
        } else {
            *odometry
        };
        let previous: Vec<Pose2> = self.particles.iter().map(|q| q.pose).collect();
        let (seed, model, update) = (self.seed, &self.model, self.update_odometry.len());
        let fallbacks = self
            .particles
            .par_iter_mut()
            .enumerate()
            .map(|(i, particle)| {
                let mut rng = stream(seed, Channel::Slam, (update * p.particles + i) as u64);
                update_particle(particle, (&u, &noise), scan, &p, model, &mut rng)
            })
            .filter(|&fell_back| fell_back)
            .count();
        self.stats.fallbacks += fallbacks;
        let moves: Vec<Pose2> = previous
            .iter()
            .zip(&self.particles)
            .map(|(from, q)| from.between(&q.pose))
            .collect();
        if p.fit_odometry_scale {
            for (q, moved) in self.particles.iter_mut().zip(&moves) {
                q.odometry_scale.add(odometry, moved);
            }
        }
        if p.fit_motion_noise {
            let weights = self.weights();
            let floor = p.min_motion_sigma;
            self.noise_fit.add(&p.motion, floor, &u, &moves, &weights);
        }
    }

    /// The loop search at the best particle's newest pose ([`find_loop`]); when it
    /// finds a loop (or confirms the last search's [`LoopOutcome::Unconfirmed`] match,
    /// returning it as found), the best particle's path is corrected as the pose graph of its
    /// steps and every loop closed so far says, its map drawn again along the corrected
    /// path, and every particle becomes a copy of it. Returns the search's outcome
    /// (`None` when the filter was resumed on a map it did not draw, whose scans it
    /// does not have).
    pub fn close_loop(&mut self) -> Option<LoopOutcome> {
        let best = self.best_index();
        let nodes = self.lineage(self.particles.get(best)?.node);
        if nodes.len() != self.update_ranges.len() {
            return None;
        }
        let path: Vec<Pose2> = nodes.iter().map(|&n| self.tree[n].pose).collect();
        let mut walked = Vec::with_capacity(path.len());
        let mut length = 0.0;
        for (k, pose) in path.iter().enumerate() {
            if k > 0 {
                length += path[k - 1].between(pose).translation_norm();
            }
            walked.push(length);
        }
        let usable = self.params.usable_range;
        let of_update =
            |k: usize| end_points(&self.update_ranges[k], &self.table, &self.laser, usable);
        let points = ScanPoints {
            of_update: &of_update,
            reach: usable.min(self.table.geometry().max_range) + self.laser.translation_norm(),
        };
        let mut outcome = find_loop(&path, &points, &walked, &self.params.loop_closure);
        self.stats.loop_searches += 1;
        // A match beyond the drift bound counts if the next search confirms it.
        let earlier = self.unconfirmed.take();
        if let LoopOutcome::Unconfirmed(later) = outcome {
            match earlier {
                Some(earlier) if later.confirms(&earlier, &path) => {
                    outcome = LoopOutcome::Found(later);
                }
                _ => self.unconfirmed = Some(later),
            }
        }
        if let LoopOutcome::Found(found) = outcome {
            self.loop_edges.push(found.edge(&path));
            let mut edges = path_edges(&path);
            edges.extend_from_slice(&self.loop_edges);
            let corrected = optimize(&path, &edges);
            let p = self.params;
            let mut map = OccupancyMap::new(p.resolution, p.occupied_threshold);
            for (k, (&n, pose)) in nodes.iter().zip(&corrected).enumerate() {
                self.tree[n].pose = *pose;
                integrate_scan(&mut map, pose, &self.prepared(k, p.beam_stride));
            }
            let template = Particle {
                pose: *corrected.last()?,
                log_weight: 0.0,
                map,
                ..self.particles[best].clone()
            };
            self.particles = vec![template; self.particles.len()];
            self.stats.loop_closures += 1;
        }
        Some(outcome)
    }

    /// Update `k`'s scan, prepared with every `stride`-th beam for the likelihood.
    fn prepared(&self, k: usize, stride: usize) -> PreparedScan {
        let usable = self.params.usable_range;
        PreparedScan::new(
            &self.update_ranges[k],
            &self.table,
            &self.laser,
            usable,
            stride,
        )
    }

    /// The nodes of the lineage ending at `node`, oldest first.
    fn lineage(&self, node: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut next = Some(node);
        while let Some(n) = next {
            out.push(n);
            next = self.tree[n].parent;
        }
        out.reverse();
        out
    }

    /// Multiplies other factors into the weights: `log w_i += factors[i]`.
    pub fn add_log_weights(&mut self, factors: &[f64]) -> Result<(), SlamError> {
        if factors.len() != self.particles.len() {
            return Err(SlamError::FactorCount {
                got: factors.len(),
                want: self.particles.len(),
            });
        }
        for (q, f) in self.particles.iter_mut().zip(factors) {
            q.log_weight += f;
        }
        Ok(())
    }

    /// Normalised weights of the particles.
    pub fn weights(&self) -> Vec<f64> {
        normalized_weights(
            &self
                .particles
                .iter()
                .map(|q| q.log_weight)
                .collect::<Vec<_>>(),
        )
    }

    /// Systematic resampling when `N_eff < resample_threshold · R` (Algorithm 1, lines
    /// 22–25); returns the ancestor index of each new particle, or `None` if no
    /// resampling was needed. Resampled particles restart with equal weights.
    pub fn resample_if_needed(&mut self) -> Option<Vec<usize>> {
        let w = self.weights();
        let n_eff = effective_sample_size(&w);
        self.stats.effective_sample_sizes.push(n_eff);
        if n_eff >= self.params.resample_threshold * self.particles.len() as f64 {
            return None;
        }
        let mut rng = stream(self.seed, Channel::Resample, self.stats.updates as u64);
        let ancestors = systematic_resample(&w, rng.random::<f64>());
        self.particles = ancestors
            .iter()
            .map(|&a| Particle {
                log_weight: 0.0,
                ..self.particles[a].clone()
            })
            .collect();
        self.stats.resamplings += 1;
        Some(ancestors)
    }

    /// The whole path of particle `i`: `(update index, pose, odometry at that update)`.
    pub fn path(&self, i: usize) -> Vec<(usize, Pose2, Pose2)> {
        let Some(particle) = self.particles.get(i) else {
            return Vec::new();
        };
        self.lineage(particle.node)
            .into_iter()
            .map(|n| {
                let p = self.tree[n];
                (p.update, p.pose, self.update_odometry[p.update])
            })
            .collect()
    }
}

/// The particle part of one update; returns whether matching failed.
fn update_particle<R: Rng + ?Sized>(
    particle: &mut Particle,
    (u, noise): (&Pose2, &MotionNoise),
    scan: &PreparedScan,
    p: &SlamParams,
    model: &BeamModel,
    rng: &mut R,
) -> bool {
    let previous = particle.pose;
    let predicted = sample_motion_model(&previous, u, noise, rng);
    let likelihood = Likelihood::new(&particle.map, scan, model);
    let best = likelihood.scan_matching(predicted, p);
    let fell_back = best.matched < p.min_matched;
    if fell_back {
        particle.pose = predicted;
        particle.log_weight += likelihood.evaluate(&predicted).0;
    } else {
        let prior = |x: &Pose2| motion_log_prior(&previous, u, x, noise, p.min_motion_sigma);
        let (gaussian, log_eta) = fit_proposal(&likelihood, &best.pose, prior, p);
        particle.pose = sample_pose(&gaussian, rng);
        particle.log_weight += log_eta;
    }
    integrate_scan(&mut particle.map, &particle.pose.clone(), scan);
    fell_back
}

/// `updated_occupancy_grid`: every usable beam of `scan` traced from the laser at `pose`.
pub fn integrate_scan(map: &mut OccupancyMap, pose: &Pose2, scan: &PreparedScan) {
    let to_world = pose.transform();
    let origin = to_world.apply(scan.origin);
    for (&q, direction) in scan.points.iter().zip(&scan.directions) {
        let world = direction.map(|d| d + pose.theta);
        map.integrate_beam(origin, to_world.apply(q), true, world);
    }
}

/// The map of a particle whose path was `path`: each scan integrated at its pose in
/// turn, as the filter's updates did (`updated_occupancy_grid`), for a lidar at the
/// robot's centre. A saved path (`trajectory.tum`) with its session's scans gives back
/// the particle's map.
pub fn map_along<'a>(
    path: impl IntoIterator<Item = (Pose2, &'a [f32])>,
    params: &SlamParams,
    lidar: &crate::sensors::LidarConfig,
) -> OccupancyMap {
    let table = BeamTable::new(lidar.geometry(), lidar.beams);
    let mut map = OccupancyMap::new(params.resolution, params.occupied_threshold);
    for (pose, ranges) in path {
        let (usable, stride) = (params.usable_range, params.beam_stride);
        let scan = PreparedScan::new(ranges, &table, &Pose2::default(), usable, stride);
        integrate_scan(&mut map, &pose, &scan);
    }
    map
}

/// A draw from the pose Gaussian (Cholesky factor of its covariance; directions of zero
/// variance stay at the mean).
fn sample_pose<R: Rng + ?Sized>(g: &PoseGaussian, rng: &mut R) -> Pose2 {
    let c = &g.covariance;
    let mut l = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let sum: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = c[i][i] - sum;
                l[i][j] = if d > 1e-18 { d.sqrt() } else { 0.0 };
            } else if l[j][j] > 0.0 {
                l[i][j] = (c[i][j] - sum) / l[j][j];
            }
        }
    }
    let z: [f64; 3] = [
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
    ];
    let mut d = [0.0; 3];
    for i in 0..3 {
        d[i] = (0..=i).map(|k| l[i][k] * z[k]).sum();
    }
    Pose2::new(g.mean.x + d[0], g.mean.y + d[1], g.mean.theta + d[2])
}
