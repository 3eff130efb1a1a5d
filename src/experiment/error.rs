//! Why an experiment failed: the error of the stage that failed, with what it was doing.

use crate::config::{ConfigError, ParamError};
use crate::engine::{EngineError, Method};
use crate::io::FileError;
use crate::report::ModelError;
use crate::sim::SimError;
use crate::speech::SyllableError;
use std::path::PathBuf;

/// An experiment that could not be run, read or written.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A file could not be read, written or parsed.
    #[error(transparent)]
    File(#[from] FileError),
    /// A scenario, world or parameter file is malformed.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A model file cannot be used.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The SLAM filter could not be built.
    #[error(transparent)]
    Slam(#[from] crate::slam::SlamError),
    /// The scenario could not be simulated.
    #[error("simulating {}: {source}", scenario.display())]
    Sim {
        /// The scenario file.
        scenario: PathBuf,
        /// Why.
        source: SimError,
    },
    /// A method could not learn from the session.
    #[error("learning with method {method}: {source}")]
    Learn {
        /// The method.
        method: Method,
        /// Why.
        source: EngineError,
    },
    /// The `truth` row could not be formed.
    #[error("fitting the model to the ground truth: {0}")]
    Truth(#[source] SyllableError),
    /// A parameter is out of range.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// An utterance could not be heard.
    #[error("the utterance `{utterance}`: {message}")]
    Utterance {
        /// The utterance as given.
        utterance: String,
        /// What is wrong with it.
        message: String,
    },
    /// An output could not be encoded.
    #[error("encoding {what}: {message}")]
    Encode {
        /// The output.
        what: String,
        /// The encoder's error.
        message: String,
    },
    /// The live stream to the rerun viewer failed.
    #[error("{0}")]
    Stream(String),
    /// The inputs are inconsistent with each other or with the request.
    #[error("{0}")]
    Invalid(String),
    /// The observer asked to stop ([`super::Observer::stopped`]) after this many units of
    /// work (utterances).
    #[error("stopped after {0} utterances")]
    Stopped(usize),
}

impl ExperimentError {
    /// An encoding error of `what`.
    pub fn encode(what: &str, error: impl std::fmt::Display) -> Self {
        ExperimentError::Encode {
            what: what.to_string(),
            message: error.to_string(),
        }
    }
}
