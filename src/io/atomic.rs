//! Writing files so that an interrupted run never leaves a half-written one: each file
//! goes to a temporary name and is renamed into place; a whole output directory is built
//! under a temporary name and renamed when complete. The temporary files and
//! directories in use are listed, so that a run stopped by a signal can remove them
//! ([`remove_unfinished`]) and leave only what it completed.

use super::FileError;
use rayon::prelude::*;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Temporary files and staging directories of this process not yet renamed into place.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn unfinished() -> MutexGuard<'static, Vec<PathBuf>> {
    UNFINISHED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn forget(path: &Path) {
    unfinished().retain(|p| p != path);
}

/// Removes every temporary file and staging directory still in use, for a run that is
/// being stopped (a signal handler's job: outputs being renamed into place finish
/// first, and nothing can be written after this but through a new temporary).
pub fn remove_unfinished() {
    for path in unfinished().drain(..) {
        let _ = if path.is_dir() {
            fs::remove_dir_all(&path)
        } else {
            fs::remove_file(&path)
        };
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    unfinished().push(tmp.clone());
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        let _renaming = unfinished();
        fs::rename(&tmp, path)
    })();
    forget(&tmp);
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        FileError::io(path, e)
    })
}

/// Fails if writing `target` could destroy one of `inputs`: `target` is an input, holds
/// one (an output directory replaced with `--force` is deleted first, an output file
/// overwritten), or lies inside an input directory (whose files it would add to or
/// replace). Inputs that do not exist are no danger.
pub fn check_inputs_survive<P: AsRef<Path>>(
    target: &Path,
    inputs: impl IntoIterator<Item = P>,
) -> Result<(), FileError> {
    let out = resolved(target);
    for input in inputs {
        let input = input.as_ref();
        let Ok(inside) = input.canonicalize() else {
            continue;
        };
        let message = if inside == out {
            "is an input, which writing the output here would destroy; choose another output"
                .to_string()
        } else if inside.starts_with(&out) {
            format!(
                "holds the input {}, which writing the output here would delete; choose another output",
                input.display()
            )
        } else if out.starts_with(&inside) {
            format!(
                "lies inside the input {}, which writing the output here would change; choose another output",
                input.display()
            )
        } else {
            continue;
        };
        let e = std::io::Error::new(std::io::ErrorKind::InvalidInput, message);
        return Err(FileError::io(target, e));
    }
    Ok(())
}

/// `path` made absolute with its links resolved as far as it exists: its nearest
/// existing ancestor canonicalized, the rest appended (`..` taken lexically there).
fn resolved(path: &Path) -> PathBuf {
    let given = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut absolute = PathBuf::new();
    for part in given.components() {
        match part {
            std::path::Component::ParentDir => {
                absolute.pop();
            }
            std::path::Component::CurDir => {}
            other => absolute.push(other),
        }
    }
    let mut rest = Vec::new();
    let mut at = absolute.as_path();
    loop {
        if let Ok(real) = at.canonicalize() {
            return rest.iter().rev().fold(real, |p, part| p.join(part));
        }
        match (at.parent(), at.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                at = parent;
            }
            _ => return absolute,
        }
    }
}

/// Removes the staging directories of `name` in `parent` (`.NAME.partial-PID`) that a
/// process no longer running left behind (killed before it could remove them). Where
/// the running processes cannot be listed (no `/proc`), nothing is removed.
fn remove_stale_staging(parent: &Path, name: &str) {
    let proc = Path::new("/proc");
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    if !proc.join("self").exists() {
        return;
    }
    let prefix = format!(".{name}.partial-");
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(pid) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let is_pid = !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit());
        if is_pid && !proc.join(pid).exists() && entry.path().is_dir() {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

/// An output directory under construction: files go into a hidden sibling directory,
/// which [`StagedDir::commit`] renames onto the target. Staging directories that killed
/// runs left beside the target are removed when a new one starts.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    /// Replace a non-empty target at commit.
    force: bool,
    committed: bool,
    /// Files [`StagedDir::write`] wrote, flushed to disk at commit.
    written: Mutex<Vec<PathBuf>>,
}

impl StagedDir {
    /// Starts building `target`. Fails if `target` exists and is not empty, unless `force`
    /// (then it is replaced at commit).
    pub fn new(target: &Path, force: bool) -> Result<Self, FileError> {
        Self::check(target, force)?;
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(|e| FileError::io(parent, e))?;
        let name = target
            .file_name()
            .map_or("out".into(), |n| n.to_string_lossy().into_owned());
        remove_stale_staging(parent, &name);
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| FileError::io(&staging, e))?;
        }
        unfinished().push(staging.clone());
        fs::create_dir_all(&staging).map_err(|e| FileError::io(&staging, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            force,
            committed: false,
            written: Mutex::new(Vec::new()),
        })
    }

    /// Whether [`StagedDir::new`] would accept `target` (not a file; empty, unless
    /// `force`): for commands that check their output before long work.
    pub fn check(target: &Path, force: bool) -> Result<(), FileError> {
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
        Ok(())
    }

    /// The staging directory, where files go until [`StagedDir::commit`].
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Writes `relative` (e.g. `truth/map.pgm`) inside the staged directory. No one reads
    /// it before the commit, so it is written in place; the commit flushes it to disk
    /// (with the others, at once) before the directory appears.
    pub fn write(&self, relative: &str, bytes: &[u8]) -> Result<(), FileError> {
        let path = self.staging.join(relative);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).map_err(|e| FileError::io(dir, e))?;
        }
        fs::write(&path, bytes).map_err(|e| FileError::io(&path, e))?;
        self.written
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(path);
        Ok(())
    }

    /// Flushes every file [`StagedDir::write`] wrote to disk, in parallel: a directory
    /// renamed into place after a crash holds whole files.
    fn sync_written(&self) -> Result<(), FileError> {
        let written = std::mem::take(&mut *self.written.lock().unwrap_or_else(|e| e.into_inner()));
        written.par_iter().try_for_each(|path| {
            fs::File::open(path)
                .and_then(|f| f.sync_all())
                .map_err(|e| FileError::io(path, e))
        })
    }

    /// Moves the finished directory onto the target and returns where it went. With
    /// `force`, what was there is replaced. Without, a target that another process
    /// filled while this one worked is kept, and the output goes beside it, to the
    /// first free `TARGET-2`, `TARGET-3`, …: nothing is lost either way.
    pub fn commit(mut self) -> Result<PathBuf, FileError> {
        self.sync_written()?;
        let mut list = unfinished();
        if self.force && self.target.exists() {
            fs::remove_dir_all(&self.target).map_err(|e| FileError::io(&self.target, e))?;
        }
        let mut target = self.target.clone();
        let mut k = 2;
        // A rename onto a non-empty directory fails; onto an empty one it succeeds.
        while let Err(e) = fs::rename(&self.staging, &target) {
            if self.force || !is_non_empty_dir(&target) {
                return Err(FileError::io(&target, e));
            }
            target = PathBuf::from(format!("{}-{k}", self.target.display()));
            k += 1;
        }
        list.retain(|p| *p != self.staging);
        self.committed = true;
        Ok(target)
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
            forget(&self.staging);
        }
    }
}

/// Whether `path` is a directory holding anything.
pub fn is_non_empty_dir(path: &Path) -> bool {
    fs::read_dir(path).is_ok_and(|mut d| d.next().is_some())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staging_left_by_a_process_no_longer_running_is_removed_by_the_next_run() {
        assert!(Path::new("/proc/self").exists(), "this test reads /proc");
        let tmp = tempfile::tempdir().unwrap();
        let stale = tmp.path().join(".run.partial-4294967295");
        let running = tmp.path().join(".run.partial-1");
        let other = tmp.path().join(".other.partial-4294967295");
        for dir in [&stale, &running, &other] {
            fs::create_dir_all(dir).unwrap();
            fs::write(dir.join("half.csv"), b"1,2").unwrap();
        }
        let staged = StagedDir::new(&tmp.path().join("run"), false).unwrap();
        assert!(!stale.exists(), "the killed run's staging stays");
        assert!(running.exists() && other.exists());
        assert!(staged.path().exists());
    }

    #[test]
    fn a_target_filled_while_staging_is_kept_and_the_output_goes_beside_it() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        let staged = StagedDir::new(&target, false).unwrap();
        staged.write("mine.txt", b"mine").unwrap();
        // Another process writes the same target meanwhile (two runs, one fresh name).
        fs::create_dir_all(target.join("sub")).unwrap();
        fs::write(target.join("theirs.txt"), b"theirs").unwrap();
        fs::create_dir_all(tmp.path().join("run-2/x")).unwrap();
        let written = staged.commit().unwrap();
        assert_eq!(written, tmp.path().join("run-3"));
        assert_eq!(fs::read(target.join("theirs.txt")).unwrap(), b"theirs");
        assert_eq!(fs::read(written.join("mine.txt")).unwrap(), b"mine");
        assert!(!target.join("mine.txt").exists());
    }

    #[test]
    fn with_force_the_target_is_replaced_and_an_empty_one_taken() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        fs::create_dir_all(&target).unwrap();
        fs::write(target.join("old.txt"), b"old").unwrap();
        let staged = StagedDir::new(&target, true).unwrap();
        staged.write("new.txt", b"new").unwrap();
        assert_eq!(staged.commit().unwrap(), target);
        assert!(!target.join("old.txt").exists() && target.join("new.txt").exists());
        // Without force, an empty target directory is simply taken.
        let empty = tmp.path().join("empty");
        fs::create_dir_all(&empty).unwrap();
        let staged = StagedDir::new(&empty, false).unwrap();
        staged.write("a.txt", b"a").unwrap();
        assert_eq!(staged.commit().unwrap(), empty);
        assert!(empty.join("a.txt").exists());
    }

    #[test]
    fn an_output_that_is_holds_or_lies_inside_an_input_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let session = tmp.path().join("session");
        fs::create_dir_all(session.join("lattices")).unwrap();
        fs::write(session.join("observations.jsonl"), b"{}").unwrap();
        let world = tmp.path().join("world.toml");
        fs::write(&world, b"").unwrap();
        let refused = |target: &Path, input: &Path, says: &str| {
            let e = check_inputs_survive(target, [input])
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{}: {e}", target.display());
        };
        refused(&world, &world, "is an input");
        refused(tmp.path(), &session, "holds the input");
        refused(&session.join("lattices"), &session, "lies inside the input");
        refused(&session.join("observations.jsonl"), &session, "lies inside");
        // Not yet there, and reached through `..`: still inside.
        refused(&session.join("new/out.csv"), &session, "lies inside");
        refused(&tmp.path().join("x/../session/y"), &session, "lies inside");
        // Beside an input, or an input that does not exist, is fine.
        check_inputs_survive(&tmp.path().join("out"), [&session, &world]).unwrap();
        check_inputs_survive(&session, [tmp.path().join("absent")]).unwrap();
    }
}
