//! # spcoslam
//!
//! A simulation-in-the-loop testbed for online spatial-concept and lexical acquisition
//! with SLAM (SpCoSLAM; Taniguchi et al., IROS 2017).
//!
//! Data flows one way: world + scenario → [`sim`] → [`session`] (observations | ground
//! truth) → learner → estimates → evaluation → report. See `ARCHITECTURE.md`.
#![deny(missing_docs)]

pub mod concepts;
pub mod config;
pub mod det;
pub mod engine;
pub mod eval;
pub mod experiment;
pub mod grid;
pub mod io;
pub mod lexicon;
pub mod math;
pub mod nav;
pub mod render;
pub mod report;
pub mod rng;
pub mod sensors;
pub mod session;
pub mod sim;
pub mod slam;
pub mod speech;
