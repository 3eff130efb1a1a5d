//! `segment --lattices DIR`: a real recognizer's lattices (one OpenFst file per
//! utterance, taken in name order) segmented online as `segment --session` segments a
//! session's. There is no truth to score against: each step reports its words and the
//! log joint, the end the lexicon.

use super::segment_session::SegmentSessionParams;
use super::{ExperimentError, Observer};
use crate::io::FileError;
use crate::lexicon::{Chains, OnlineSegmenter};
use crate::speech::{ids_to_romaji, read_lattice, Encoding, Lattice, LatticeFormat};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Lattice files segmented: what was read, and the chains at the end.
pub struct SegmentedLattices {
    /// The files, in the order segmented, with the encoding each was read in.
    pub files: Vec<(PathBuf, Encoding)>,
    /// The chains.
    pub chains: Chains,
    /// The chain reported at the last step (the most probable).
    pub best: usize,
    /// Per step, the reported chain's log joint.
    pub log_joints: Vec<f64>,
}

impl SegmentedLattices {
    /// The segmenter reported at the last step.
    pub fn segmenter(&self) -> &OnlineSegmenter {
        &self.chains.chains()[self.best]
    }

    /// The words of utterance `t` (romaji).
    pub fn words(&self, t: usize) -> Vec<String> {
        let words = self.segmenter().words(t);
        words.iter().map(|w| ids_to_romaji(w)).collect()
    }

    /// Every word segmented, with how often: most frequent first, then by spelling.
    pub fn lexicon(&self) -> Vec<(String, usize)> {
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for t in 0..self.files.len() {
            for w in self.words(t) {
                *counts.entry(w).or_default() += 1;
            }
        }
        let mut lexicon: Vec<(String, usize)> = counts.into_iter().collect();
        lexicon.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        lexicon
    }

    /// What `segment --lattices` prints: the files, words and chains, then the lexicon.
    pub fn summary(&self) -> String {
        let encodings: std::collections::BTreeSet<String> =
            self.files.iter().map(|(_, e)| e.to_string()).collect();
        let lexicon = self.lexicon();
        let shown: Vec<String> = lexicon.iter().map(|(w, n)| format!("{w} {n}")).collect();
        format!(
            "{} utterances ({}), {} words of {} types; chain {} of {} (log joint {:.1})\nlexicon (word count, most frequent first): {}",
            self.files.len(),
            encodings.into_iter().collect::<Vec<_>>().join(", "),
            lexicon.iter().map(|(_, n)| n).sum::<usize>(),
            lexicon.len(),
            self.best + 1,
            self.chains.chains().len(),
            self.log_joints.last().copied().unwrap_or(0.0),
            shown.join(", ")
        )
    }

    /// The segmentations as CSV: per file its name and words.
    pub fn csv(&self) -> String {
        let mut text = String::from("file,words\n");
        for (t, (path, _)) in self.files.iter().enumerate() {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            text += &format!("{name},{}\n", self.words(t).join(" "));
        }
        text
    }
}

/// The lattice files (`*.fst`) of `dir`, in name order.
pub fn lattice_files(dir: &Path) -> Result<Vec<PathBuf>, ExperimentError> {
    let entries = std::fs::read_dir(dir).map_err(|e| FileError::io(dir, e))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| FileError::io(dir, e))?.path();
        if path.extension().is_some_and(|x| x == "fst") && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(ExperimentError::Invalid(format!(
            "{}: no lattice files (*.fst)",
            dir.display()
        )));
    }
    Ok(files)
}

/// Reads every lattice file of `dir` (in `format`; all of them before any work, so a
/// malformed one is reported first) and segments them online in name order; each step is
/// told to `observer`.
pub fn segment_lattices(
    dir: &Path,
    format: &LatticeFormat,
    params: &SegmentSessionParams,
    observer: &dyn Observer,
) -> Result<SegmentedLattices, ExperimentError> {
    params.validate()?;
    let mut files = Vec::new();
    let mut lattices = Vec::new();
    for path in lattice_files(dir)? {
        let (lattice, encoding) = read_lattice(&path, format)?;
        lattices.push(lattice);
        files.push((path, encoding));
    }
    let mut chains = Chains::new(params.options, params.chains, params.seed);
    let mut log_joints = Vec::with_capacity(lattices.len());
    let mut best = 0;
    for (t, lattice) in lattices.into_iter().enumerate() {
        if observer.stopped() {
            return Err(ExperimentError::Stopped(t));
        }
        let input = if params.no_lm_update {
            Lattice::from_sequence(&lattice.best_path())
                .map_err(|e| ExperimentError::Invalid(format!("{}: {e}", files[t].0.display())))?
        } else {
            lattice
        };
        chains.observe(Arc::new(input));
        let (chain, log_joint) = chains.best();
        best = chain;
        log_joints.push(log_joint);
        let words = chains.chains()[chain].words(t);
        let spelled: Vec<String> = words.iter().map(|w| ids_to_romaji(w)).collect();
        let name = files[t].0.file_name().unwrap_or_default().to_string_lossy();
        observer.note(&format!(
            "{:>4} {name}: {} (chain {}, log joint {log_joint:.1})",
            t + 1,
            spelled.join("|"),
            chain + 1
        ));
    }
    Ok(SegmentedLattices {
        files,
        chains,
        best,
        log_joints,
    })
}
