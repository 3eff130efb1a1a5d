//! Scoring estimates against ground truth.

pub mod relations;
