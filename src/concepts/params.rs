//! Checking the hyperparameters of the concept model before they are used: the CRP
//! concentrations (eqs. 13–15) and Dirichlet parameters (eqs. 16–17) must be positive,
//! and the NIW prior (eqs. 19–23) must have κ0 > 0, ν0 > d − 1 (so the Student-t of
//! eq. 18 has positive degrees of freedom) and a symmetric positive-definite V0.

use super::niw::NiwPrior;
use super::state::ConceptParams;
use crate::config::{ParamCheck, ParamError};

const CHECK: ParamCheck = ParamCheck("concept");

impl ConceptParams {
    /// Checks every hyperparameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        CHECK.positive("alpha", self.alpha)?;
        CHECK.positive("gamma", self.gamma)?;
        CHECK.positive("beta", self.beta)?;
        CHECK.positive("chi", self.chi)?;
        if let Some(memory) = self.memory {
            CHECK.at_least_one("memory", memory, "must be at least 1 event")?;
        }
        self.niw.validate()
    }
}

impl NiwPrior {
    /// Checks `m0`, `κ0`, `V0` and `ν0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value) in [("niw.mean[0]", self.mean[0]), ("niw.mean[1]", self.mean[1])] {
            CHECK.require(value.is_finite(), name, value, "must be finite")?;
        }
        CHECK.positive("niw.kappa", self.kappa)?;
        let nu = self.nu;
        CHECK.require(
            nu.is_finite() && nu > 1.0,
            "niw.nu",
            nu,
            "must exceed d − 1 = 1",
        )?;
        let [[a, b], [c, d]] = self.scale;
        CHECK.require(b == c, "niw.scale[1][0]", c, "must equal niw.scale[0][1]")?;
        let definite = "V0 must be positive definite";
        CHECK.require(a.is_finite() && a > 0.0, "niw.scale[0][0]", a, definite)?;
        let det = a * d - b * c;
        CHECK.require(det.is_finite() && det > 0.0, "niw.scale[1][1]", d, definite)
    }
}
