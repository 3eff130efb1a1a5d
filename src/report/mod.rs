//! Reports for people and for programs: the scorecard table, per-step CSV, and the
//! learned model as JSON.

mod estimates;
mod model;
mod sweep;
mod tables;

pub use estimates::{estimates, ConceptEstimate, Estimates, PositionEstimate};
pub use model::{
    read_model, write_model, ConceptEntry, ModelError, ModelFile, MODEL_FORMAT_VERSION,
};
pub use sweep::{
    sweep_curves, sweep_curves_csv, sweep_table, Curve, CurvePoint, TrialResult, CURVE_METRICS,
};
pub use tables::{scorecard_table, steps_csv};
