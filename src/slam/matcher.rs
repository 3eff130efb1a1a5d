//! `scan_matching` and `measurement_model` against a particle's own map.
//!
//! Beam likelihood (a likelihood field, Thrun, Burgard & Fox, *Probabilistic Robotics*
//! §6.4, with gmapping's mean-hit-point surface): for an end point `e`, `d` is the
//! distance to the nearest mean hit point of a surface cell in the 3 × 3 cells around
//! `e`, and `p(e) = (1 − z_rand) · N(d; 0, σ_hit) + z_rand / r_usable` (`d = ∞`, only
//! the uniform term, when no surface is near). Distances are point-to-line where a cell
//! knows its surface's direction (see [`OccupancyMap::nearest_surface`]).
//! `log p(z | x)` sums over the likelihood beams.
//!
//! The optimum is found by gmapping's hill climbing (±x, ±y, ±θ moves, steps halved when
//! nothing improves). Around it, the FastSLAM 2.0 improved proposal (Grisetti, Stachniss
//! & Burgard 2007, eqs. 9–12) evaluates `p(z | x_j) · p(x_j | x_{t−1}, u)` on a 3×3×3 grid,
//! fits a Gaussian to it and samples the new pose; the particle's weight is multiplied by
//! the normaliser `η = Σ_j p(z | x_j) p(x_j | x_{t−1}, u)`.

use super::map::OccupancyMap;
use super::params::SlamParams;
use super::scan::PreparedScan;
use crate::math::{ln_sum_exp, log_sum_exp};
use crate::math::{normalize_angle, Pose2};

/// Entries of the tabulated beam log-likelihood.
const TABLE_SIZE: usize = 2048;

/// Beams evaluated between two checks of [`Likelihood::evaluate_above`]'s bound.
const BOUND_CHUNK: usize = 8;

/// The beam model `log p(e) = log((1 − z_rand) N(d; 0, σ_hit) + z_rand / r_usable)` as a
/// function of `d²`, tabulated once per filter with linear interpolation over the
/// distances a 3 × 3 cell search can return (`d² ≤ 8 · resolution²`).
#[derive(Debug, Clone)]
pub struct BeamModel {
    table: Vec<f64>,
    inv_step: f64,
    log_random: f64,
}

impl BeamModel {
    /// The model of `params`.
    pub fn new(params: &SlamParams) -> Self {
        let s = params.hit_sigma;
        let z = params.random_weight;
        let log_hit_norm = ((1.0 - z) / ((2.0 * std::f64::consts::PI).sqrt() * s)).ln();
        let log_random = (z / params.usable_range).ln();
        let d2_max = 8.0 * params.resolution * params.resolution;
        let step = d2_max / (TABLE_SIZE - 1) as f64;
        let table = (0..TABLE_SIZE)
            .map(|k| log_sum_exp(log_hit_norm - k as f64 * step / (2.0 * s * s), log_random))
            .collect();
        Self {
            table,
            inv_step: 1.0 / step,
            log_random,
        }
    }

    /// `log p(e)` for squared distance `d2` to the surface (beyond the table, its last
    /// entry).
    #[inline]
    pub fn log_hit(&self, d2: f64) -> f64 {
        let x = (d2 * self.inv_step).min((TABLE_SIZE - 1) as f64);
        // (Through i32, whose conversion is one instruction: 0 ≤ x < 2048.)
        let k = (x as i32 as usize).min(TABLE_SIZE - 2);
        let f = x - k as f64;
        self.table[k] + f * (self.table[k + 1] - self.table[k])
    }

    /// The most one beam can add: `log p(e)` at distance zero (the table decreases, and
    /// its every entry exceeds the uniform term alone).
    fn max_log_hit(&self) -> f64 {
        self.table[0]
    }
}

/// The log-likelihood model of one scan against one map.
pub struct Likelihood<'a> {
    map: &'a OccupancyMap,
    scan: &'a PreparedScan,
    model: &'a BeamModel,
}

/// The outcome of matching one scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// The optimum pose.
    pub pose: Pose2,
    /// `log p(z | pose)`.
    pub log_likelihood: f64,
    /// Fraction of likelihood beams with a surface near their end point.
    pub matched: f64,
}

impl<'a> Likelihood<'a> {
    /// The model of `scan` against `map`.
    pub fn new(map: &'a OccupancyMap, scan: &'a PreparedScan, model: &'a BeamModel) -> Self {
        Self { map, scan, model }
    }

    /// `log p(z | x)` and the fraction of beams that found a surface.
    pub fn evaluate(&self, x: &Pose2) -> (f64, f64) {
        // Every sum of finite beam terms exceeds −∞, so this bound never stops early and
        // the fallback is never taken.
        self.evaluate_above(x, f64::NEG_INFINITY)
            .unwrap_or((f64::NEG_INFINITY, 0.0))
    }

    /// [`Likelihood::evaluate`] if `log p(z | x) > bound`, else `None` — decided as soon
    /// as the beams left, each adding at most the log-likelihood of a hit at distance zero, cannot lift the
    /// sum above `bound`. The hill climb only needs to know whether a move improves, and
    /// most moves are clearly worse.
    pub fn evaluate_above(&self, x: &Pose2, bound: f64) -> Option<(f64, f64)> {
        let (s, c) = x.theta.sin_cos();
        let (s, c, tx, ty) = (s as f32, c as f32, x.x as f32, x.y as f32);
        let points = &self.scan.likelihood_points;
        let max = self.model.max_log_hit();
        let mut total = 0.0;
        let mut matched = 0usize;
        let mut left = points.len();
        for chunk in points.chunks(BOUND_CHUNK) {
            for p in chunk {
                let e = [tx + c * p[0] - s * p[1], ty + s * p[0] + c * p[1]];
                // Branch-free: whether a surface was found is unpredictable.
                let d2 = self.map.nearest_surface(e);
                let found = d2 < f32::INFINITY;
                matched += usize::from(found);
                // (log_hit of an infinite distance is the table's last entry, unused.)
                let hit = self.model.log_hit(f64::from(d2));
                total += if found { hit } else { self.model.log_random };
            }
            left -= chunk.len();
            if total + left as f64 * max <= bound {
                return None;
            }
        }
        // A scan without likelihood beams (every return out of range or dropped) scores
        // 0 everywhere; no move improves on it, or the hill climb would never stop.
        let n = points.len().max(1);
        (total > bound).then(|| (total, matched as f64 / n as f64))
    }

    /// `scan_matching`: hill climbing from `start` to a local optimum of `log p(z | x)`.
    pub fn scan_matching(&self, start: Pose2, params: &SlamParams) -> Match {
        let (mut best, mut matched) = self.evaluate(&start);
        let mut pose = start;
        let [mut step_xy, mut step_theta] = params.search_step;
        let mut refinements = 0;
        // The move back to where the last improving move came from is known to be worse.
        let mut known_worse: Option<usize> = None;
        while refinements < params.refinements {
            let moves = [
                Pose2::new(pose.x + step_xy, pose.y, pose.theta),
                Pose2::new(pose.x - step_xy, pose.y, pose.theta),
                Pose2::new(pose.x, pose.y + step_xy, pose.theta),
                Pose2::new(pose.x, pose.y - step_xy, pose.theta),
                Pose2::new(pose.x, pose.y, pose.theta + step_theta),
                Pose2::new(pose.x, pose.y, pose.theta - step_theta),
            ];
            let mut chosen = None;
            for (i, m) in moves.into_iter().enumerate() {
                if known_worse == Some(i) {
                    continue;
                }
                if let Some((l, f)) = self.evaluate_above(&m, best) {
                    best = l;
                    matched = f;
                    pose = m;
                    chosen = Some(i);
                }
            }
            // Moves come in opposite pairs (0, 1), (2, 3), (4, 5).
            known_worse = chosen.map(|i| i ^ 1);
            if chosen.is_none() {
                step_xy /= 2.0;
                step_theta /= 2.0;
                refinements += 1;
            }
        }
        Match {
            pose,
            log_likelihood: best,
            matched,
        }
    }
}

/// A Gaussian over poses: mean and 3 × 3 covariance of (x, y, θ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGaussian {
    /// Mean.
    pub mean: Pose2,
    /// Covariance, row-major over (x, y, θ).
    pub covariance: [[f64; 3]; 3],
}

/// The improved proposal around `optimum`: evaluates `log p(z | x_j) + log_prior(x_j)` on
/// the 3×3×3 grid, returns the fitted Gaussian and `log η`.
pub fn fit_proposal(
    likelihood: &Likelihood,
    optimum: &Pose2,
    log_prior: impl Fn(&Pose2) -> f64,
    params: &SlamParams,
) -> (PoseGaussian, f64) {
    let [dxy, dth] = params.proposal_step;
    let mut samples: Vec<([f64; 3], f64)> = Vec::with_capacity(27);
    for i in -1..=1 {
        for j in -1..=1 {
            for k in -1..=1 {
                let offset = [f64::from(i) * dxy, f64::from(j) * dxy, f64::from(k) * dth];
                let x = Pose2::new(
                    optimum.x + offset[0],
                    optimum.y + offset[1],
                    optimum.theta + offset[2],
                );
                let (l, _) = likelihood.evaluate(&x);
                samples.push((offset, l + log_prior(&x)));
            }
        }
    }
    let logs: Vec<f64> = samples.iter().map(|(_, l)| *l).collect();
    let log_eta = ln_sum_exp(&logs);
    let mut mean = [0.0; 3];
    for (o, l) in &samples {
        let w = (l - log_eta).exp();
        for a in 0..3 {
            mean[a] += w * o[a];
        }
    }
    let mut cov = [[0.0; 3]; 3];
    for (o, l) in &samples {
        let w = (l - log_eta).exp();
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] += w * (o[a] - mean[a]) * (o[b] - mean[b]);
            }
        }
    }
    let gaussian = PoseGaussian {
        mean: Pose2::new(
            optimum.x + mean[0],
            optimum.y + mean[1],
            normalize_angle(optimum.theta + mean[2]),
        ),
        covariance: cov,
    };
    (gaussian, log_eta)
}
