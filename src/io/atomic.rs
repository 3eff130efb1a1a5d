//! Writing files so that an interrupted run never leaves a half-written one: each file
//! goes to a temporary name and is renamed into place; a whole output directory is built
//! under a temporary name and renamed when complete.

use super::FileError;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        FileError::io(path, e)
    })
}

/// An output directory under construction: files go into a hidden sibling directory,
/// which [`StagedDir::commit`] renames onto the target.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts building `target`. Fails if `target` exists and is not empty, unless `force`
    /// (then it is replaced at commit).
    pub fn new(target: &Path, force: bool) -> Result<Self, FileError> {
        if !force && is_non_empty_dir(target) {
            return Err(FileError::io(
                target,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "the output directory is not empty (pass --force to replace it)",
                ),
            ));
        }
        if target.exists() && !target.is_dir() {
            return Err(FileError::io(
                target,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "exists and is not a directory",
                ),
            ));
        }
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(|e| FileError::io(parent, e))?;
        let name = target
            .file_name()
            .map_or("out".into(), |n| n.to_string_lossy().into_owned());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| FileError::io(&staging, e))?;
        }
        fs::create_dir_all(&staging).map_err(|e| FileError::io(&staging, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// The staging directory, where files go until [`StagedDir::commit`].
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Writes `relative` (e.g. `truth/map.pgm`) inside the staged directory.
    pub fn write(&self, relative: &str, bytes: &[u8]) -> Result<(), FileError> {
        let path = self.staging.join(relative);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).map_err(|e| FileError::io(dir, e))?;
        }
        write_atomic(&path, bytes)
    }

    /// Moves the finished directory onto the target, replacing what was there.
    pub fn commit(mut self) -> Result<PathBuf, FileError> {
        if self.target.exists() {
            fs::remove_dir_all(&self.target).map_err(|e| FileError::io(&self.target, e))?;
        }
        fs::rename(&self.staging, &self.target).map_err(|e| FileError::io(&self.target, e))?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

fn is_non_empty_dir(path: &Path) -> bool {
    fs::read_dir(path).is_ok_and(|mut d| d.next().is_some())
}
