//! Scoring estimates against ground truth.

pub mod ate;
pub mod clustering;
pub mod learning;
pub mod map_quality;
pub mod place_recognition;
pub mod queries;
pub mod relations;
pub mod segmentation;
pub mod shared_concepts;
