//! Reports for people and for programs: the scorecard table, per-step CSV, the learned
//! model as JSON, and a self-contained HTML page of a run.

pub mod estimates;
pub mod html;
pub mod model;
pub mod sweep;
pub mod tables;

pub use estimates::{estimates, ConceptEstimate, Estimates, PositionEstimate};
pub use html::{base64, html_report, MethodReport};
pub use model::{
    parse_model, read_model, write_model, ConceptEntry, ModelError, ModelFile, Recognition,
    SavedLanguageModel, MODEL_FORMAT_VERSION,
};
pub use sweep::{
    sweep_curves, sweep_curves_csv, sweep_table, Curve, CurvePoint, SweepSetup, TrialResult,
    CURVE_METRICS,
};
pub use tables::{missed_query, scorecard_table, steps_csv};
