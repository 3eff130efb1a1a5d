//! Scoring estimates against ground truth.

pub mod ate;
pub mod clustering;
pub mod map_quality;
pub mod relations;
pub mod segmentation;
