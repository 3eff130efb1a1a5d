//! File formats shared by every stage: atomic writes, CARMEN logs, TUM trajectories,
//! ROS map_server occupancy maps.

pub mod atomic;
pub mod carmen;
pub mod map_server;
pub mod npy;
pub mod tum;

pub use atomic::{
    check_inputs_survive, is_non_empty_dir, remove_unfinished, write_atomic, StagedDir,
};

use std::path::{Path, PathBuf};

/// A file that could not be read, written or parsed.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The operating system refused.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A line of the file is malformed.
    #[error("{}:{line}: {field}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The field that is wrong.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl FileError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        FileError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A parse error at `line` of `path`.
    pub fn parse(
        path: &Path,
        line: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        FileError::Parse {
            path: path.to_path_buf(),
            line,
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Reads a whole text file, refused before reading if it is larger than the memory
/// budget.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    crate::config::budget::read_text_file(path).map_err(|e| FileError::io(path, e))
}

/// The bytes of the file at `path`, refused before reading if it is larger than the
/// memory budget.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    crate::config::budget::read_file(path).map_err(|e| FileError::io(path, e))
}

/// Whitespace-separated fields of one line, parsed with errors naming line and field.
pub struct Fields<'a> {
    path: &'a Path,
    line: usize,
    tokens: std::str::SplitWhitespace<'a>,
}

impl<'a> Fields<'a> {
    /// The fields of `text`, line `line` of `path`.
    pub fn new(path: &'a Path, line: usize, text: &'a str) -> Self {
        Self {
            path,
            line,
            tokens: text.split_whitespace(),
        }
    }

    /// An error about `field` on this line.
    pub fn error(&self, field: &str, message: impl Into<String>) -> FileError {
        FileError::parse(self.path, self.line, field, message)
    }

    /// How many fields are left on the line.
    pub fn remaining(&self) -> usize {
        self.tokens.clone().count()
    }

    /// The next field as text.
    pub fn word(&mut self, field: &str) -> Result<&'a str, FileError> {
        let word = self.tokens.next();
        word.ok_or_else(|| self.error(field, "missing"))
    }

    /// The next field parsed as `T`.
    pub fn next<T: std::str::FromStr>(&mut self, field: &str) -> Result<T, FileError> {
        let w = self.word(field)?;
        let kind = std::any::type_name::<T>();
        w.parse()
            .map_err(|_| self.error(field, format!("`{w}` is not a valid {kind}")))
    }

    /// The next field as a finite real number (`NaN` and infinities are refused).
    pub fn real<T>(&mut self, field: &str) -> Result<T, FileError>
    where
        T: std::str::FromStr + Into<f64> + Copy,
    {
        let value: T = self.next(field)?;
        let x: f64 = value.into();
        if x.is_finite() {
            return Ok(value);
        }
        Err(self.error(field, format!("`{x}` is not a finite number")))
    }

    /// Fails if fields remain.
    pub fn end(mut self) -> Result<(), FileError> {
        match self.tokens.next() {
            None => Ok(()),
            Some(w) => Err(self.error("end of line", format!("unexpected `{w}`"))),
        }
    }
}
