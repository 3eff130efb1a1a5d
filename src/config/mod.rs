//! Reading hand-written TOML files with errors that name file, line, column and field.

pub mod budget;
pub mod param;
pub mod source;

pub use budget::BudgetError;
pub use param::{ParamCheck, ParamError};
pub use source::SourceFile;

use std::path::PathBuf;

/// A world or scenario file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is malformed or inconsistent.
    #[error("{}:{line}:{column}: {field}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path of the offending field, e.g. `places[3].center`.
        field: String,
        /// What is wrong.
        message: String,
    },
}
