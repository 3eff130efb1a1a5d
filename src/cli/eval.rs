//! `spcoslam eval ...`: scoring estimates.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde::Serialize;
use spcoslam::eval::labels::{read_labels, score_labels};
use spcoslam::eval::relations::score_relation_files;
use spcoslam::eval::slam_run::score_slam_run;
use spcoslam::experiment::model_path;
use spcoslam::report::read_model;
use spcoslam::session::load_session;
use std::fmt::Display;
use std::path::PathBuf;

/// Subcommands of `spcoslam eval`.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// The relation metric of Kümmerle et al. 2009 on a time-stamped trajectory.
    Relations(RelationsArgs),
    /// ATE and map quality of a `spcoslam slam` run on a simulated session.
    Slam(SlamEvalArgs),
    /// Concept scores and PRR of a saved model (`model.json`) on its session.
    Model(ModelEvalArgs),
    /// Any learner's labels of a session (`labels.json`, see the README) scored against
    /// its truth.
    Labels(LabelsEvalArgs),
}

/// Arguments of `spcoslam eval labels`.
#[derive(Debug, Args)]
pub struct LabelsEvalArgs {
    /// The session directory the labels are of.
    #[arg(long)]
    pub session: PathBuf,
    /// The labels file.
    #[arg(long)]
    pub labels: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `spcoslam eval model`.
#[derive(Debug, Args)]
pub struct ModelEvalArgs {
    /// The session directory the model was learned from.
    #[arg(long)]
    pub session: PathBuf,
    /// A method's output directory (holding `model.json`) or the model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Seed of the place-recognition candidates [default: the learner's, as the
    /// scorecard's: its PRR and answers are reproduced exactly].
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `eval model`.
fn score_model(args: &ModelEvalArgs) -> Result<()> {
    let session = load_session(&args.session)?;
    let path = model_path(&args.model)?;
    let model = read_model(&path)?;
    let scores = spcoslam::experiment::score_model(&session, &model, &path, args.seed)
        .with_context(|| format!("scoring on {}", args.session.display()))?;
    say!("{scores}")?;
    Ok(())
}

/// Arguments of `spcoslam eval slam`.
#[derive(Debug, Args)]
pub struct SlamEvalArgs {
    /// The session directory.
    #[arg(long)]
    pub session: PathBuf,
    /// The `spcoslam slam --session` output directory.
    #[arg(long)]
    pub run: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `spcoslam eval relations`.
#[derive(Debug, Args)]
pub struct RelationsArgs {
    /// Trajectory, TUM format, one pose per scan (e.g. a slam run's scans.tum).
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Relations file (`t1 t2 x y z roll pitch yaw`).
    #[arg(long)]
    pub relations: PathBuf,
    /// Time-stamp tolerance when matching (s).
    #[arg(long, default_value_t = spcoslam::eval::relations::DEFAULT_TOLERANCE, value_parser = super::positive)]
    pub tolerance: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs a `spcoslam eval` subcommand.
pub fn run(cmd: &EvalCommand) -> Result<()> {
    match cmd {
        EvalCommand::Relations(a) => print(
            a.json,
            &score_relation_files(&a.trajectory, &a.relations, a.tolerance)?,
        ),
        EvalCommand::Slam(a) => {
            let session = load_session(&a.session)?;
            print(a.json, &score_slam_run(&session, &a.session, &a.run)?)
        }
        EvalCommand::Model(a) => score_model(a),
        EvalCommand::Labels(a) => {
            let session = load_session(&a.session)?;
            let labels = read_labels(&a.labels, &session)?;
            print(a.json, &score_labels(&session, &labels))
        }
    }
}

/// Prints `scores` as JSON or as text.
fn print<T: Serialize + Display>(json: bool, scores: &T) -> Result<()> {
    if json {
        say!("{}", serde_json::to_string_pretty(scores)?)?;
    } else {
        say!("{scores}")?;
    }
    Ok(())
}
