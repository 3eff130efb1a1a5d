//! Options every command that writes a run directory shares, and how commands show
//! their progress.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use spcoslam::engine::Method;
use spcoslam::experiment::Observer;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Where output goes and how the run talks.
#[derive(Debug, Clone, Args)]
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

/// A progress bar of `len` steps drawn with `template` (indicatif's template syntax).
pub fn progress_bar(len: usize, template: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// The CLI's [`Observer`]: a progress bar per method learned (if shown), notes on
/// stderr.
pub struct Progress {
    show: bool,
    bar: Mutex<Option<(Method, ProgressBar)>>,
}

impl Progress {
    /// Bars drawn if `show`.
    pub fn new(show: bool) -> Self {
        Self {
            show,
            bar: Mutex::new(None),
        }
    }
}

impl Observer for Progress {
    fn progress(&self, method: Method, done: usize, total: usize) {
        if !self.show {
            return;
        }
        let mut bar = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        if bar.as_ref().map(|(m, _)| *m) != Some(method) {
            if done >= total {
                return;
            }
            let template = format!(
                "{:>15} [{{bar:40}}] {{pos}}/{{len}} frames {{elapsed}}",
                method.name()
            );
            *bar = Some((method, progress_bar(total, &template)));
        }
        if let Some((_, b)) = bar.as_ref() {
            b.set_position(done as u64);
            if done >= total {
                b.finish_and_clear();
                *bar = None;
            }
        }
    }

    fn note(&self, line: &str) {
        let bar = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        match bar.as_ref() {
            Some((_, b)) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }
}
