//! `spcoslam segment --session DIR` and `--lattices DIR`: print and write what
//! [`spcoslam::experiment::segment_session`] measures and what
//! [`spcoslam::experiment::segment_lattices`] finds.

use super::output::Progress;
use anyhow::{Context, Result};
use spcoslam::experiment::{
    segment_csv, segment_lattices, segment_session, SegmentSessionParams, SegmentedSession,
};
use spcoslam::io::write_atomic;
use spcoslam::session::load_session;
use spcoslam::speech::ids_to_romaji;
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
    summarize(&segmented);
    eprintln!("last utterances (truth → words):");
    let segmenter = segmented.segmenter();
    let truths = &session.truth.utterances;
    let first = truths.len().saturating_sub(args.show);
    for (t, truth) in truths.iter().enumerate().skip(first) {
        let words: Vec<String> = segmenter
            .words(t)
            .iter()
            .map(|w| ids_to_romaji(w))
            .collect();
        eprintln!(
            "  {:>3} {} → {}",
            t + 1,
            truth.spoken.phrase_words.join("|"),
            words.join("|")
        );
    }
    if let Some(out) = args.out {
        write_atomic(out, segment_csv(&segmented.rows).as_bytes())?;
        eprintln!("per-step scores: {}", out.display());
    }
    Ok(())
}

/// Runs lattice mode on the lattice files of `dir`: each step's words, then the lexicon.
pub fn run_lattices(args: &SessionArgs, dir: &Path, format: &LatticeFormat) -> Result<()> {
    let segmented = segment_lattices(dir, format, &args.params, &Progress::new(false))?;
    let encodings: std::collections::BTreeSet<String> =
        segmented.files.iter().map(|(_, e)| e.to_string()).collect();
    let lexicon = segmented.lexicon();
    let log_joint = segmented.log_joints.last().copied().unwrap_or(0.0);
    eprintln!(
        "{} utterances ({}), {} words of {} types; chain {} of {} (log joint {log_joint:.1})",
        segmented.files.len(),
        encodings.into_iter().collect::<Vec<_>>().join(", "),
        lexicon.iter().map(|(_, n)| n).sum::<usize>(),
        lexicon.len(),
        segmented.best + 1,
        segmented.chains.chains().len()
    );
    let shown: Vec<String> = lexicon.iter().map(|(w, n)| format!("{w} {n}")).collect();
    eprintln!(
        "lexicon (word count, most frequent first): {}",
        shown.join(", ")
    );
    if let Some(out) = args.out {
        let mut text = String::from("file,words\n");
        for (t, (path, _)) in segmented.files.iter().enumerate() {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            text.push_str(&format!("{name},{}\n", segmented.words(t).join(" ")));
        }
        write_atomic(out, text.as_bytes())?;
        eprintln!("segmentations: {}", out.display());
    }
    Ok(())
}

fn summarize(segmented: &SegmentedSession) {
    let rows = &segmented.rows;
    let last_row = &rows[rows.len() - 1];
    let last = &last_row.scores;
    let mean = |f: fn(&spcoslam::experiment::SegmentRow) -> f64| {
        rows.iter().map(f).sum::<f64>() / rows.len() as f64
    };
    let seconds: f64 = rows.iter().map(|r| r.seconds).sum();
    eprintln!(
        "step {}: {} words (phrase segmentation {}, morphemes {}: {:+.0}% of phrase), token F {:.3}, names {}/{}, name PAR {:.3}",
        last.step,
        last.words,
        last.phrase_words,
        last.morphemes,
        100.0 * (last.words as f64 / last.phrase_words as f64 - 1.0),
        last.token.f,
        last.names_found,
        last.names_taught,
        last.name_par
    );
    eprintln!(
        "chain {} of {} (log joint {:.1}); mean PAR over steps: 1-best {:.3}, recognized with LM_(t-1) {:.3}; {} steps in {:.2} s ({:.1} ms per step)",
        last_row.chain + 1,
        segmented.chains.chains().len(),
        last_row.log_joint,
        mean(|r| r.par_heard),
        mean(|r| r.par_recognized),
        rows.len(),
        seconds,
        1e3 * seconds / rows.len() as f64
    );
    let model = segmented.segmenter().model();
    let mut lexicon: Vec<String> = model.known_words().map(|(_, w)| ids_to_romaji(w)).collect();
    lexicon.sort_by_key(|w| std::cmp::Reverse(w.len()));
    lexicon.truncate(15);
    eprintln!("longest discovered words: {}", lexicon.join(" "));
}
