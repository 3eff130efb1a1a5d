//! Scoring estimates against ground truth.

pub mod ate;
pub mod ceiling;
pub mod clustering;
pub mod labels;
pub mod learning;
pub mod map_quality;
pub mod name_evidence;
pub mod naming;
pub mod navigation;
pub mod place_recognition;
pub mod queries;
pub mod relations;
pub mod segmentation;
pub mod shared_concepts;
pub mod slam_run;
