//! Scoring estimates against ground truth.

pub mod ate;
pub mod map_quality;
pub mod relations;
