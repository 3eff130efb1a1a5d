//! Command-line interface: argument parsing (clap) validates only; each subcommand's
//! `run` does the work. `spcoslam` with no subcommand runs the main job.

/// `println!` that returns the write's error instead of panicking: output piped into a
/// reader that stops early (`| head`) ends the command with [`BROKEN_PIPE`].
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub mod ask;
pub mod eval;
pub mod navigate;
pub mod output;
pub mod run;
pub mod segment;
pub mod segment_session;
pub mod simulate;
pub mod slam;
pub mod speech;
pub mod sweep;
pub mod world;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Online spatial-concept and lexical acquisition with SLAM: a simulation-in-the-loop testbed.
#[derive(Debug, Parser)]
#[command(name = "spcoslam", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// The most memory a command may hold of what grows with its input (a world's
    /// rasters, a session's frames, the SLAM particles' maps), e.g. 512M or 4G; beyond
    /// it, a clear refusal instead of an abort [default: half this machine's memory]
    #[arg(long, global = true, value_parser = spcoslam::config::budget::parse_size)]
    max_memory: Option<u64>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate, learn and evaluate: the scorecard of one or more methods [the default].
    Run(run::RunArgs),
    /// Learn from a saved session and evaluate.
    Learn(run::LearnArgs),
    /// Many seeds of one scenario: the table as mean ± sd and per-step curves.
    Sweep(sweep::SweepArgs),
    /// Merge the trials of several sweep directories (shards) into one table.
    Merge(sweep::MergeArgs),
    /// Place recognition with a saved model: where is the place named in an utterance?
    Ask(ask::AskArgs),
    /// "Go to X" with a saved run: recognize the utterance, drive there on its map.
    Navigate(navigate::NavigateArgs),
    /// Simulate a teaching session into a session directory.
    Simulate(simulate::SimulateArgs),
    /// Inspect world files.
    #[command(subcommand)]
    World(world::WorldCommand),
    /// Run the SLAM filter on a CARMEN log or a simulated session.
    Slam(slam::SlamArgs),
    /// Unsupervised word segmentation of a text corpus or of a session's lattices.
    Segment(segment::SegmentArgs),
    /// Score estimates.
    #[command(subcommand)]
    Eval(eval::EvalCommand),
    /// Inspect the speech channel.
    #[command(subcommand)]
    Speech(speech::SpeechCommand),
}

/// `T` with every option at its default: what clap parses from an empty command line,
/// so that the defaults are written once, in the `#[arg]` attributes.
fn defaults<T: clap::Args + clap::FromArgMatches>() -> T {
    let command = T::augment_args(clap::Command::new("spcoslam"));
    T::from_arg_matches(&command.get_matches_from(["spcoslam"])).unwrap_or_else(|e| e.exit())
}

/// Parses a count that must be at least 1 (clap `value_parser`).
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

/// Parses a finite real number above zero (clap `value_parser`).
fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(_) => Err("must be a positive number".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// The exit status of a command whose output's reader went away (128 + SIGPIPE), as a
/// shell reports one killed writing to a closed pipe.
const BROKEN_PIPE: u8 = 141;

/// Parses arguments and runs; errors are printed with their causes.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Stopped by Ctrl-C or a termination signal, a run leaves what it completed and
    // takes its unfinished output (staging directories, temporary files) with it.
    // Without the handler (it cannot be installed), they stay behind as hidden files.
    let _ = ctrlc::set_handler(|| {
        spcoslam::io::remove_unfinished();
        eprintln!("\ninterrupted: unfinished output removed");
        std::process::exit(130);
    });
    if let Some(bytes) = cli.max_memory {
        spcoslam::config::budget::set_max_memory(bytes);
    }
    let result = match cli.command {
        None => run::run(&defaults::<run::RunArgs>()),
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Learn(args)) => run::run_learn(&args),
        Some(Command::Ask(args)) => ask::run(&args),
        Some(Command::Navigate(args)) => navigate::run(&args),
        Some(Command::Sweep(args)) => sweep::run(&args),
        Some(Command::Merge(args)) => sweep::run_merge(&args),
        Some(Command::Simulate(args)) => simulate::run(&args),
        Some(Command::World(cmd)) => world::run(&cmd),
        Some(Command::Speech(cmd)) => speech::run(&cmd),
        Some(Command::Slam(args)) => slam::run(&args),
        Some(Command::Eval(cmd)) => eval::run(&cmd),
        Some(Command::Segment(args)) => segment::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader has what it wanted: end quietly, unfinished output removed.
        Err(e) if is_broken_pipe(&e) => ExitCode::from(BROKEN_PIPE),
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

/// Whether `e` comes of writing to a pipe whose reader has closed it.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// An error and its causes, `: `-separated, leaving out a cause whose text the message
/// before it already shows (library errors print their source themselves).
fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.ends_with(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::message;
    use anyhow::Context;

    #[test]
    fn a_cause_already_shown_is_not_repeated() {
        let io = std::io::Error::other("disk full");
        let shown = anyhow::Error::new(spcoslam::io::FileError::io("out/a.csv".as_ref(), io))
            .context("writing the report");
        assert_eq!(message(&shown), "writing the report: out/a.csv: disk full");
        let plain = Err::<(), _>(std::io::Error::other("no such file"))
            .context("reading w.toml")
            .unwrap_err();
        assert_eq!(message(&plain), "reading w.toml: no such file");
    }
}
