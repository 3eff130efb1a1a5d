//! Options every command that writes a run directory shares.

use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Where output goes and how the run talks.
#[derive(Debug, Clone, Default, Args)]
pub struct OutputArgs {
    /// Output directory [default: a fresh directory under runs/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl OutputArgs {
    /// `--out`, or `base` (then `base-2`, `base-3`, … until one does not exist).
    pub fn dir_or_fresh(&self, base: &str) -> PathBuf {
        if let Some(out) = &self.out {
            return out.clone();
        }
        let mut dir = PathBuf::from(base);
        let mut k = 2;
        while dir.exists() {
            dir = PathBuf::from(format!("{base}-{k}"));
            k += 1;
        }
        dir
    }

    /// Whether to draw progress bars (not `--quiet`, and stderr is a terminal).
    pub fn shows_progress(&self) -> bool {
        !self.quiet && std::io::stderr().is_terminal()
    }
}

/// Says so if the output went beside `asked` instead of into it: another process filled
/// `asked` while this one worked (two runs that picked the same fresh name), and
/// [`spcoslam::io::StagedDir::commit`] keeps both.
pub fn note_if_moved(asked: &Path, written: &Path) {
    if asked != written {
        eprintln!(
            "note: {} was filled by another process meanwhile; this output is in {}",
            asked.display(),
            written.display()
        );
    }
}
