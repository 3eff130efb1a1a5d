//! The bivariate Student-t distribution, log space first.

use crate::math::Pose2;
use statrs::function::gamma::ln_gamma;

/// `St(x | μ, Σ, ν)` in two dimensions: location `μ`, scale matrix `Σ` (symmetric,
/// positive definite), `ν` degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudentT2 {
    mean: [f64; 2],
    /// Σ⁻¹.
    precision: [[f64; 2]; 2],
    log_det: f64,
    dof: f64,
}

/// Why a Student-t cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StudentTError {
    /// The scale matrix is not symmetric positive definite.
    #[error("scale matrix {0:?} is not positive definite")]
    Scale([[f64; 2]; 2]),
    /// Degrees of freedom not positive.
    #[error("degrees of freedom {0} must be positive")]
    Dof(f64),
}

impl StudentT2 {
    /// Validates and builds the distribution.
    pub fn new(mean: [f64; 2], scale: [[f64; 2]; 2], dof: f64) -> Result<Self, StudentTError> {
        if !(dof.is_finite() && dof > 0.0) {
            return Err(StudentTError::Dof(dof));
        }
        let det = scale[0][0] * scale[1][1] - scale[0][1] * scale[1][0];
        let symmetric = (scale[0][1] - scale[1][0]).abs()
            <= 1e-12 * scale[0][0].abs().max(scale[1][1].abs()).max(1.0);
        if !(scale[0][0] > 0.0 && det > 0.0 && det.is_finite() && symmetric) {
            return Err(StudentTError::Scale(scale));
        }
        let precision = [
            [scale[1][1] / det, -scale[0][1] / det],
            [-scale[1][0] / det, scale[0][0] / det],
        ];
        Ok(Self {
            mean,
            precision,
            log_det: det.ln(),
            dof,
        })
    }

    /// `ln St(x | μ, Σ, ν) = ln Γ((ν+2)/2) − ln Γ(ν/2) − ln(νπ) − ½ ln|Σ|
    ///  − (ν+2)/2 · ln(1 + (x−μ)ᵀ Σ⁻¹ (x−μ) / ν)` (Murphy 2012, eq. 2.71, D = 2).
    pub fn ln_pdf(&self, x: [f64; 2]) -> f64 {
        let d = [x[0] - self.mean[0], x[1] - self.mean[1]];
        let p = &self.precision;
        let q = d[0] * (p[0][0] * d[0] + p[0][1] * d[1]) + d[1] * (p[1][0] * d[0] + p[1][1] * d[1]);
        let nu = self.dof;
        ln_gamma((nu + 2.0) / 2.0)
            - ln_gamma(nu / 2.0)
            - (nu * std::f64::consts::PI).ln()
            - 0.5 * self.log_det
            - (nu + 2.0) / 2.0 * (q / nu).ln_1p()
    }

    /// The location.
    pub fn mean(&self) -> [f64; 2] {
        self.mean
    }

    /// `ln_pdf` at a pose's position.
    pub fn ln_pdf_pose(&self, x: &Pose2) -> f64 {
        self.ln_pdf([x.x, x.y])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_to_one_and_peaks_at_the_mean() {
        let t = StudentT2::new([1.0, -0.5], [[0.3, 0.1], [0.1, 0.2]], 4.0).unwrap();
        // Midpoint rule over a wide box (tails of ν = 4 fall off like r⁻⁶ in density).
        let (h, half) = (0.02, 40.0);
        let n = (2.0 * half / h) as i64;
        let mut total = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = [
                    1.0 - half + (i as f64 + 0.5) * h,
                    -0.5 - half + (j as f64 + 0.5) * h,
                ];
                total += t.ln_pdf(x).exp() * h * h;
            }
        }
        assert!((total - 1.0).abs() < 2e-3, "{total}");
        assert!(t.ln_pdf([1.0, -0.5]) > t.ln_pdf([1.1, -0.5]));
    }

    #[test]
    fn large_dof_approaches_the_gaussian() {
        let t = StudentT2::new([0.0, 0.0], [[1.0, 0.0], [0.0, 4.0]], 1e7).unwrap();
        let x = [0.7, -1.2];
        let gauss =
            -(2.0 * std::f64::consts::PI).ln() - 0.5 * 4f64.ln() - 0.5 * (0.49 + 1.44 / 4.0);
        assert!((t.ln_pdf(x) - gauss).abs() < 1e-5);
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(StudentT2::new([0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]], 3.0).is_err());
        assert!(StudentT2::new([0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]], 0.0).is_err());
    }
}
