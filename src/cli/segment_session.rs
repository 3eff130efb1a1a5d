//! `spcoslam segment --session DIR` and `--lattices DIR`: print and write what
//! [`spcoslam::experiment::segment_session`] measures and what
//! [`spcoslam::experiment::segment_lattices`] finds.

use super::output::Progress;
use anyhow::{Context, Result};
use spcoslam::experiment::{segment_csv, segment_lattices, segment_session, SegmentSessionParams};
use spcoslam::io::write_atomic;
use spcoslam::session::load_session;
use spcoslam::speech::LatticeFormat;
use std::path::Path;

/// What session mode runs.
pub struct SessionArgs<'a> {
    /// The segmentation.
    pub params: SegmentSessionParams,
    /// Print the segmentations of this many last utterances.
    pub show: usize,
    /// Where to write the per-step table.
    pub out: Option<&'a Path>,
}

/// Runs session mode on the session in `dir`.
pub fn run(args: &SessionArgs, dir: &Path) -> Result<()> {
    let session = load_session(dir)?;
    let segmented = segment_session(&session, &args.params, &Progress::new(false))
        .with_context(|| format!("{}", dir.display()))?;
    eprintln!("{}", segmented.summary(&session, args.show));
    if let Some(out) = args.out {
        write_atomic(out, segment_csv(&segmented.rows).as_bytes())?;
        eprintln!("per-step scores: {}", out.display());
    }
    Ok(())
}

/// Runs lattice mode on the lattice files of `dir`: each step's words, then the lexicon.
pub fn run_lattices(args: &SessionArgs, dir: &Path, format: &LatticeFormat) -> Result<()> {
    let segmented = segment_lattices(dir, format, &args.params, &Progress::new(false))?;
    eprintln!("{}", segmented.summary());
    if let Some(out) = args.out {
        write_atomic(out, segmented.csv().as_bytes())?;
        eprintln!("segmentations: {}", out.display());
    }
    Ok(())
}
