//! Model parameters that cannot work, refused before anything runs: the SLAM filter's
//! ([`crate::slam::SlamParams`]) and the concept model's
//! ([`crate::concepts::ConceptParams`]).

/// A parameter that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{model} parameter `{name}` = {value}: {reason}")]
pub struct ParamError {
    /// The model it belongs to (`slam`, `concept`).
    pub model: &'static str,
    /// The parameter.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// Why it is refused.
    pub reason: &'static str,
}

/// The checks of one model's parameters, each refusing with a [`ParamError`].
#[derive(Debug, Clone, Copy)]
pub struct ParamCheck(pub &'static str);

impl ParamCheck {
    /// Refuses `name` = `value` for `reason` unless `ok`.
    pub fn require(
        self,
        ok: bool,
        name: &'static str,
        value: f64,
        reason: &'static str,
    ) -> Result<(), ParamError> {
        if ok {
            return Ok(());
        }
        Err(ParamError {
            model: self.0,
            name,
            value,
            reason,
        })
    }

    /// Finite and above zero.
    pub fn positive(self, name: &'static str, value: f64) -> Result<(), ParamError> {
        self.require(
            value.is_finite() && value > 0.0,
            name,
            value,
            "must be positive",
        )
    }

    /// Finite and not below zero.
    pub fn non_negative(self, name: &'static str, value: f64) -> Result<(), ParamError> {
        let ok = value.is_finite() && value >= 0.0;
        self.require(ok, name, value, "must be zero or positive")
    }

    /// In `[0, 1]`.
    pub fn fraction(self, name: &'static str, value: f64) -> Result<(), ParamError> {
        self.require(
            (0.0..=1.0).contains(&value),
            name,
            value,
            "must be in [0, 1]",
        )
    }

    /// A count of at least 1.
    pub fn at_least_one(
        self,
        name: &'static str,
        count: usize,
        reason: &'static str,
    ) -> Result<(), ParamError> {
        self.require(count > 0, name, count as f64, reason)
    }
}
