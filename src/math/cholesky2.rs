//! The Cholesky factor of a symmetric 2×2 matrix, `Σ = L Lᵀ`: what drawing from, scoring
//! under and drawing the contour of a Gaussian in the plane need.

/// Lower-triangular `L = [[l00, 0], [l10, l11]]` with `L Lᵀ = Σ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cholesky2 {
    l00: f64,
    l10: f64,
    l11: f64,
}

impl Cholesky2 {
    /// The factor of `cov` (its lower triangle is read), if it is positive definite.
    pub fn new(cov: [[f64; 2]; 2]) -> Option<Self> {
        let l00 = cov[0][0].sqrt();
        let l10 = cov[1][0] / l00;
        let l11 = (cov[1][1] - l10 * l10).sqrt();
        (l00 > 0.0 && l11 > 0.0 && l11.is_finite()).then_some(Self { l00, l10, l11 })
    }

    /// The factor of a positive semidefinite `cov`, a direction of zero variance (or a
    /// negative one from rounding) left at zero: for drawing, never for densities.
    pub fn semidefinite(cov: [[f64; 2]; 2]) -> Self {
        let l00 = cov[0][0].max(0.0).sqrt();
        let l10 = if l00 > 0.0 { cov[1][0] / l00 } else { 0.0 };
        let l11 = (cov[1][1] - l10 * l10).max(0.0).sqrt();
        Self { l00, l10, l11 }
    }

    /// `L z`: a standard normal `z` made one of covariance `Σ`.
    pub fn scale(&self, z: [f64; 2]) -> [f64; 2] {
        [self.l00 * z[0], self.l10 * z[0] + self.l11 * z[1]]
    }

    /// `L⁻¹ d`, whose squared length is the Mahalanobis distance `dᵀ Σ⁻¹ d`.
    pub fn whiten(&self, d: [f64; 2]) -> [f64; 2] {
        let z0 = d[0] / self.l00;
        [z0, (d[1] - self.l10 * z0) / self.l11]
    }

    /// `½ ln |Σ| = ln(l00 · l11)`.
    pub fn half_ln_det(&self) -> f64 {
        (self.l00 * self.l11).ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_factor_multiplies_back_and_whitens_what_it_scales() {
        let cov = [[4.0, 1.2], [1.2, 0.9]];
        let l = Cholesky2::new(cov).unwrap();
        // Columns of L are L e₀ and L e₁: L Lᵀ recomposed entry by entry.
        let (c0, c1) = (l.scale([1.0, 0.0]), l.scale([0.0, 1.0]));
        let entry = |i: usize, j: usize| c0[i] * c0[j] + c1[i] * c1[j];
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            assert!((entry(i, j) - cov[i][j]).abs() < 1e-14, "({i}, {j})");
        }
        let z = l.whiten(l.scale([0.3, -1.7]));
        assert!((z[0] - 0.3).abs() < 1e-14 && (z[1] + 1.7).abs() < 1e-14);
        let det: f64 = 4.0 * 0.9 - 1.2 * 1.2;
        assert!((l.half_ln_det() - 0.5 * det.ln()).abs() < 1e-14);
        assert_eq!(Cholesky2::new([[1.0, 2.0], [2.0, 1.0]]), None, "indefinite");
        assert_eq!(Cholesky2::new([[0.0, 0.0], [0.0, 1.0]]), None, "singular");
        let flat = Cholesky2::semidefinite([[1.0, 1.0], [1.0, 1.0]]);
        assert_eq!(
            flat.scale([0.0, 1.0]),
            [0.0, 0.0],
            "no variance across the line"
        );
    }
}
