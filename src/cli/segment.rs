//! `spcoslam segment`: unsupervised word segmentation of a text corpus, or online
//! segmentation of a simulated session's lattices scored against its truth.

use super::segment_session::SessionArgs;
use anyhow::Result;
use clap::Args;
use spcoslam::experiment::SegmentSessionParams;
use spcoslam::io::write_atomic;
use spcoslam::lexicon::corpus::Corpus;
use spcoslam::lexicon::{segment_text, OnlineOptions, Scales, SegmentOptions, SEARCH_CHAINS};
use spcoslam::speech::{Encoding, LatticeFormat, Weights};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `spcoslam segment`.
#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("input").required(true).args(["text", "session", "lattices"]))]
pub struct SegmentArgs {
    /// Corpus: one utterance per line, words separated by spaces (the truth).
    #[arg(long)]
    pub text: Option<PathBuf>,
    /// A session directory (`spcoslam simulate`): its lattices are segmented online.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// A directory of a recognizer's lattices, one OpenFst text file (`*.fst`) per
    /// utterance, segmented online in name order as a session's are (labels in kana or
    /// romaji, several syllables per arc allowed; `<s>`, `</s>`, `<sp>`, `<eps>` silent).
    #[arg(long)]
    pub lattices: Option<PathBuf>,
    /// --lattices: the files' encoding, `utf-8`, `shift-jis` or `euc-jp` [default:
    /// detected: UTF-8 if valid, else the one of the other two the file reads in].
    #[arg(long)]
    pub encoding: Option<Encoding>,
    /// --lattices: the weights are costs (`cost`, −ln p, as OpenFst and this tool write)
    /// or log-likelihoods (`loglik`, ln p: negative, higher is better, as Julius prints).
    #[arg(long, default_value = "cost")]
    pub weights: Weights,
    /// Session mode: utterances rejuvenated at each step (fixed lag; with 50, every
    /// step of a 50-step session).
    #[arg(long, default_value_t = OnlineOptions::session_search().lag, value_parser = super::at_least_one)]
    pub lag: usize,
    /// Independent chains of the sampler, of which the most probable is reported: in
    /// session mode at each step (highest log joint of lattices and segmentations), in
    /// text mode at the end (highest log joint of the segmentation) [default: 4 for
    /// text, 16 for a session].
    #[arg(long, value_parser = super::at_least_one)]
    pub chains: Option<usize>,
    /// Session mode: inverse temperature of the sampler (above 1: sharpened, a search
    /// for the most probable segmentation).
    #[arg(long, default_value_t = OnlineOptions::session_search().inverse_temperature, value_parser = super::positive)]
    pub beta: f64,
    /// Session mode: steps during which the hyperparameters stay at their initial
    /// values.
    #[arg(long, default_value_t = OnlineOptions::session_search().burn_in)]
    pub burn_in: usize,
    /// Session mode: word pairs tried as one word after each step, kept if that raises
    /// the log joint (0: none).
    #[arg(long, default_value_t = OnlineOptions::session_search().pair_merges)]
    pub pair_merges: usize,
    /// Session mode: word types tried as two words after each step (a type that is
    /// another frequent word with a rest before or after it, `kyuukeijo|desu` for
    /// `kyuukeijodesu`), kept if that raises the log joint (0: none).
    #[arg(long, default_value_t = OnlineOptions::session_search().type_splits)]
    pub type_splits: usize,
    /// Session mode: spellings tried as every word whose lattice span spells them after
    /// each step (a spelling two or more words' spans offer: `jimushitsu` for the
    /// misheard `chimushitsu` and `jimushitsuu`), kept if that raises the log joint (0:
    /// none).
    #[arg(long, default_value_t = OnlineOptions::session_search().respellings)]
    pub respellings: usize,
    /// Session mode: sweeps over the window per step.
    #[arg(long, default_value_t = OnlineOptions::session_search().sweeps)]
    pub sweeps: usize,
    /// Session mode: exponent of the lattices' acoustic probabilities.
    #[arg(long, default_value_t = 1.0, value_parser = super::positive)]
    pub acoustic_scale: f64,
    /// Session mode: segment only each lattice's acoustic 1-best path, i.e. recognition
    /// without the learned language model.
    #[arg(long)]
    pub no_lm_update: bool,
    /// Session mode: print the segmentations of this many last utterances.
    #[arg(long, default_value_t = 10)]
    pub show: usize,
    /// Sweeps of the Gibbs sampler (text mode).
    #[arg(long, default_value_t = SegmentOptions::default().iterations)]
    pub iterations: usize,
    /// Text mode: in the first sweep, utterances segmented again after each one is
    /// added, drawn from those added so far (0: none).
    #[arg(long, default_value_t = SegmentOptions::default().rejuvenation)]
    pub rejuvenation: usize,
    /// Longest word, in characters.
    #[arg(long, default_value_t = 10, value_parser = super::at_least_one)]
    pub max_len: usize,
    /// Order of the character (spelling) model: 2 or 3 [default: 2 for text (on br-phono,
    /// single chains without rejuvenation, mean token F 0.756 over seeds 1–8; with 3,
    /// 0.720 over seeds 1–4), 3 for lattices (with 2 a session's segmentations swing
    /// between gluing and splitting)].
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub char_order: Option<u8>,
    /// Text mode: order of the word model, 2 (bigram) or 3 (trigram). Lattices are
    /// segmented with the bigram.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub word_order: u8,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sweeps at the start whose inverse temperature goes linearly from --anneal-from
    /// to 1 (0: none).
    #[arg(long, default_value_t = SegmentOptions::default().anneal)]
    pub anneal: usize,
    /// Inverse temperature of the first sweep (above 1: sharpened; on br-phono 4 gave
    /// the best token F, a hot start at 0.5 the worst).
    #[arg(long, default_value_t = SegmentOptions::default().anneal_from, value_parser = super::positive)]
    pub anneal_from: f64,
    /// Text mode: write the final segmentation here, one utterance per line. Session
    /// mode: write the per-step scores here (CSV).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print scores every this many sweeps.
    #[arg(long, default_value_t = 10, value_parser = super::at_least_one)]
    pub every: usize,
}

impl SegmentArgs {
    /// The character model's order: the given one, else the default of the mode.
    pub fn char_order(&self) -> usize {
        let default = if self.text.is_some() { 2 } else { 3 };
        self.char_order.map_or(default, usize::from)
    }

    /// The number of chains: the given one, else the default of the mode.
    pub fn chains(&self) -> usize {
        let default = if self.text.is_some() {
            SegmentOptions::default().chains
        } else {
            SEARCH_CHAINS
        };
        self.chains.unwrap_or(default)
    }

    /// Session mode's settings.
    fn session_args(&self) -> SessionArgs<'_> {
        let options = OnlineOptions {
            lag: self.lag,
            sweeps: self.sweeps,
            max_len: self.max_len,
            char_order: self.char_order(),
            scales: Scales {
                lm: 1.0,
                acoustic: self.acoustic_scale,
            },
            inverse_temperature: self.beta,
            burn_in: self.burn_in,
            pair_merges: self.pair_merges,
            type_splits: self.type_splits,
            respellings: self.respellings,
            ..OnlineOptions::session_search()
        };
        SessionArgs {
            params: SegmentSessionParams {
                options,
                chains: self.chains(),
                seed: self.seed,
                no_lm_update: self.no_lm_update,
            },
            show: self.show,
            out: self.out.as_deref(),
        }
    }
}

/// Runs `spcoslam segment`.
pub fn run(args: &SegmentArgs) -> Result<()> {
    if let Some(out) = &args.out {
        let inputs = [&args.text, &args.session, &args.lattices]
            .into_iter()
            .flatten();
        spcoslam::io::check_inputs_survive(out, inputs)?;
    }
    if let Some(dir) = &args.lattices {
        let format = LatticeFormat {
            encoding: args.encoding,
            weights: args.weights,
        };
        return super::segment_session::run_lattices(&args.session_args(), dir, &format);
    }
    match (&args.text, &args.session) {
        (Some(text), _) => run_text(args, text),
        (None, Some(session)) => super::segment_session::run(&args.session_args(), session),
        (None, None) => anyhow::bail!("give --text FILE, --session DIR or --lattices DIR"),
    }
}

fn run_text(args: &SegmentArgs, text: &Path) -> Result<()> {
    let started = Instant::now();
    let corpus = Corpus::read(text)?;
    if !corpus.skipped.is_empty() {
        eprintln!(
            "skipped {} empty lines (first: line {})",
            corpus.skipped.len(),
            corpus.skipped[0]
        );
    }
    let options = SegmentOptions {
        iterations: args.iterations,
        max_len: args.max_len,
        char_order: args.char_order(),
        word_order: usize::from(args.word_order),
        seed: args.seed,
        anneal: args.anneal,
        anneal_from: args.anneal_from,
        rejuvenation: args.rejuvenation,
        chains: args.chains(),
    };
    let every = args.every;
    let report = |chain: usize, r: &spcoslam::lexicon::SweepReport| {
        if r.iteration % every == 0 || r.iteration == 1 || r.iteration == options.iterations {
            eprintln!("chain {chain} {r}");
        }
    };
    let result = segment_text(&corpus, &options, &report);
    eprintln!("{}", result.summary());
    let lengths = &result.best().lengths;
    if let Some(out) = &args.out {
        let text = corpus.segmented_text(lengths);
        write_atomic(out, text.as_bytes())?;
    }
    eprintln!(
        "{} utterances, {} chain{} × {} sweeps in {:.1} s",
        corpus.utterances.len(),
        options.chains,
        if options.chains == 1 { "" } else { "s" },
        options.iterations,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::SegmentArgs;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        args: SegmentArgs,
    }

    fn parsed(args: &[&str]) -> SegmentArgs {
        Wrapper::try_parse_from(std::iter::once("segment").chain(args.iter().copied()))
            .expect("valid arguments")
            .args
    }

    #[test]
    fn the_spelling_model_order_defaults_by_mode_and_a_given_one_wins() {
        assert_eq!(parsed(&["--text", "c.txt"]).char_order(), 2);
        assert_eq!(parsed(&["--session", "runs/s"]).char_order(), 3);
        assert_eq!(
            parsed(&["--text", "c.txt", "--char-order", "3"]).char_order(),
            3
        );
        assert_eq!(
            parsed(&["--session", "s", "--char-order", "2"]).char_order(),
            2
        );
        assert!(Wrapper::try_parse_from(["segment", "--text", "c", "--char-order", "4"]).is_err());
    }

    #[test]
    fn the_chain_count_defaults_by_mode_and_a_given_one_wins() {
        assert_eq!(parsed(&["--text", "c.txt"]).chains(), 4);
        assert_eq!(parsed(&["--session", "s"]).chains(), super::SEARCH_CHAINS);
        assert_eq!(parsed(&["--text", "c.txt", "--chains", "1"]).chains(), 1);
        assert!(Wrapper::try_parse_from(["segment", "--text", "c", "--chains", "0"]).is_err());
    }
}
