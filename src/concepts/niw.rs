//! Position distributions: a Gaussian with a Normal-inverse-Wishart prior, its posterior
//! (SpCoSLAM eqs. 19–23) and posterior predictive Student-t (eq. 18; Murphy 2012
//! §4.6.3.6).

use super::student_t::{StudentT2, StudentTError};
use serde::{Deserialize, Serialize};

/// Dimension of positions.
const D: f64 = 2.0;

/// The NIW prior `Σ ~ IW(V0, ν0)`, `μ ~ N(m0, Σ/κ0)`; defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NiwPrior {
    /// `m0`.
    pub mean: [f64; 2],
    /// `κ0`.
    pub kappa: f64,
    /// `V0`.
    pub scale: [[f64; 2]; 2],
    /// `ν0`.
    pub nu: f64,
}

impl Default for NiwPrior {
    fn default() -> Self {
        Self {
            mean: [0.0, 0.0],
            kappa: 0.001,
            scale: [[2.0, 0.0], [0.0, 2.0]],
            nu: 3.0,
        }
    }
}

/// Sufficient statistics of the positions assigned to one distribution.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionStats {
    /// Number of positions.
    pub n: u32,
    /// Their sum.
    pub sum: [f64; 2],
    /// Sum of `x xᵀ`.
    pub scatter: [[f64; 2]; 2],
}

impl PositionStats {
    /// Adds a position.
    pub fn add(&mut self, x: [f64; 2]) {
        self.n += 1;
        for a in 0..2 {
            self.sum[a] += x[a];
            for b in 0..2 {
                self.scatter[a][b] += x[a] * x[b];
            }
        }
    }

    /// Removes a position added before.
    pub fn remove(&mut self, x: [f64; 2]) {
        self.n = self.n.saturating_sub(1);
        if self.n == 0 {
            // Exactly empty, not the rounding left by subtracting.
            *self = Self::default();
            return;
        }
        for a in 0..2 {
            self.sum[a] -= x[a];
            for b in 0..2 {
                self.scatter[a][b] -= x[a] * x[b];
            }
        }
    }
}

/// Posterior parameters `(m_k, κ_k, ν_k, V_k)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NiwPosterior {
    /// `m_k = (n x̄ + κ0 m0) / (n + κ0)`.
    pub mean: [f64; 2],
    /// `κ_k = n + κ0`.
    pub kappa: f64,
    /// `ν_k = ν0 + n`.
    pub nu: f64,
    /// `V_k = V0 + Σ x xᵀ + κ0 m0 m0ᵀ − κ_k m_k m_kᵀ`.
    pub scale: [[f64; 2]; 2],
}

impl NiwPosterior {
    /// The posterior mean of the covariance, `V_k / (ν_k − d − 1)` (d = 2): Σ_k of Θ.
    /// `None` where it does not exist, `ν_k ≤ d + 1` (with the paper's ν0 = 3, a
    /// distribution without events).
    pub fn covariance_mean(&self) -> Option<[[f64; 2]; 2]> {
        let f = 1.0 / (self.nu - D - 1.0);
        let v = self.scale;
        (self.nu > D + 1.0).then(|| [[v[0][0] * f, v[0][1] * f], [v[1][0] * f, v[1][1] * f]])
    }
}

impl NiwPrior {
    /// The posterior given `stats` (eqs. 19–23).
    pub fn posterior(&self, stats: &PositionStats) -> NiwPosterior {
        let n = f64::from(stats.n);
        let kappa = n + self.kappa;
        let mean = [
            (stats.sum[0] + self.kappa * self.mean[0]) / kappa,
            (stats.sum[1] + self.kappa * self.mean[1]) / kappa,
        ];
        let mut scale = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                scale[a][b] = self.scale[a][b]
                    + stats.scatter[a][b]
                    + self.kappa * self.mean[a] * self.mean[b]
                    - kappa * mean[a] * mean[b];
            }
        }
        // Symmetric by construction; remove rounding asymmetry.
        let off = 0.5 * (scale[0][1] + scale[1][0]);
        scale[0][1] = off;
        scale[1][0] = off;
        NiwPosterior {
            mean,
            kappa,
            nu: self.nu + n,
            scale,
        }
    }

    /// The posterior predictive `St(x | m_k, V_k (κ_k + 1) / (κ_k (ν_k − d + 1)), ν_k − d + 1)`
    /// (eq. 18; the `V_q⁻¹` printed in the paper's eq. 24 is the inverse-Wishart scale
    /// itself, as in eq. 18).
    pub fn predictive(&self, stats: &PositionStats) -> Result<StudentT2, StudentTError> {
        let p = self.posterior(stats);
        let dof = p.nu - D + 1.0;
        let f = (p.kappa + 1.0) / (p.kappa * dof);
        let s = p.scale;
        StudentT2::new(
            p.mean,
            [[s[0][0] * f, s[0][1] * f], [s[1][0] * f, s[1][1] * f]],
            dof,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::function::gamma::ln_gamma;

    fn ln_det(m: [[f64; 2]; 2]) -> f64 {
        (m[0][0] * m[1][1] - m[0][1] * m[1][0]).ln()
    }

    /// `ln p(X)` under the NIW prior (Murphy 2007, "Conjugate Bayesian analysis of the
    /// Gaussian distribution", eq. 266), written independently of `posterior`.
    fn ln_marginal(prior: &NiwPrior, xs: &[[f64; 2]]) -> f64 {
        let mut stats = PositionStats::default();
        for &x in xs {
            stats.add(x);
        }
        let post = prior.posterior(&stats);
        let n = xs.len() as f64;
        let ln_gamma2 = |a: f64| 0.5 * std::f64::consts::PI.ln() + ln_gamma(a) + ln_gamma(a - 0.5);
        -n * std::f64::consts::PI.ln() + ln_gamma2(post.nu / 2.0) - ln_gamma2(prior.nu / 2.0)
            + prior.nu / 2.0 * ln_det(prior.scale)
            - post.nu / 2.0 * ln_det(post.scale)
            + (prior.kappa / post.kappa).ln()
    }

    #[test]
    fn predictive_equals_the_ratio_of_marginal_likelihoods() {
        let prior = NiwPrior::default();
        let xs = [[1.0, 2.0], [1.5, 2.2], [0.8, 1.7], [1.2, 2.5]];
        let mut stats = PositionStats::default();
        for (k, &x) in xs.iter().enumerate() {
            let predictive = prior.predictive(&stats).unwrap().ln_pdf(x);
            let ratio = ln_marginal(&prior, &xs[..=k]) - ln_marginal(&prior, &xs[..k]);
            assert!(
                (predictive - ratio).abs() < 1e-9,
                "point {k}: {predictive} vs {ratio}"
            );
            stats.add(x);
        }
    }

    #[test]
    fn posterior_mean_moves_to_the_data_and_removal_restores_it() {
        let prior = NiwPrior::default();
        let mut stats = PositionStats::default();
        for x in [[4.0, 1.0], [4.2, 1.2], [3.8, 0.8]] {
            stats.add(x);
        }
        let p = prior.posterior(&stats);
        assert!((p.mean[0] - 4.0).abs() < 0.01 && (p.mean[1] - 1.0).abs() < 0.01);
        assert_eq!((p.kappa, p.nu), (3.001, 6.0));
        let before = stats;
        stats.add([10.0, -3.0]);
        stats.remove([10.0, -3.0]);
        assert_eq!(stats.n, before.n);
        for a in 0..2 {
            assert!((stats.sum[a] - before.sum[a]).abs() < 1e-12);
        }
    }
}
