//! `spcoslam eval ...`: scoring estimates.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use spcoslam::eval::labels::read_labels;
use spcoslam::eval::relations::{parse_relations, score_relations};
use spcoslam::eval::slam_run::score_slam_run;
use spcoslam::experiment::model_path;
use spcoslam::io::{read_text, tum};
use spcoslam::report::{missed_query, read_model};
use spcoslam::session::load_session;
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

/// Runs `eval labels`.
fn score_labels(args: &LabelsEvalArgs) -> Result<()> {
    let session = load_session(&args.session)?;
    let labels = read_labels(&args.labels, &session)?;
    let s = spcoslam::eval::labels::score_labels(&session, &labels);
    if args.json {
        say!("{}", serde_json::to_string_pretty(&s)?)?;
        return Ok(());
    }
    let c = &s.best;
    let optional = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    say!(
        "NMI(C) {:.3} NMI(i) {:.3} ARI(C) {:.3} ARI(i) {:.3} EAR(L) {:.3} EAR(K) {:.3} PRR {} PRRr {} NAM {}",
        c.nmi_c, c.nmi_i, c.ari_c, c.ari_i, c.ear_l, c.ear_k, optional(s.prr), optional(s.prr_retired), optional(s.naming)
    )?;
    if let Some(w) = &s.words {
        say!(
            "words {}/{} (phrase segmentation), token F {:.3}, names found {}/{}",
            w.words,
            w.phrase_words,
            w.token.f,
            w.names_found,
            w.names_taught
        )?;
    }
    for [p, q] in &s.shared_concepts {
        say!("{p} and {q} share a concept")?;
    }
    Ok(())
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
    /// Seed of the place-recognition candidates [default: the session's, as the
    /// scorecard's]. PRR can still differ from the scorecard's: `model.json` holds the
    /// lexicon's unigram counts, not the particle's whole language model.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `eval model`.
fn score_model(args: &ModelEvalArgs) -> Result<()> {
    let session = load_session(&args.session)?;
    let path = model_path(&args.model)?;
    let model = read_model(&path)?;
    let seed = args.seed.unwrap_or(session.meta.seed);
    let scores = spcoslam::experiment::score_model(&session, &model, &path, seed)
        .with_context(|| format!("scoring on {}", args.session.display()))?;
    let s = &scores.concepts;
    say!(
        "NMI(C) {:.3} NMI(i) {:.3} ARI(C) {:.3} ARI(i) {:.3} EAR(L) {:.3} EAR(K) {:.3} PRR {:.2} (recognized with the saved unigram model)",
        s.nmi_c, s.nmi_i, s.ari_c, s.ari_i, s.ear_l, s.ear_k, scores.prr
    )?;
    for q in scores.queries.iter().filter(|q| q.correct == Some(false)) {
        say!("missed {}", missed_query(q))?;
    }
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
    let args = match cmd {
        EvalCommand::Relations(args) => args,
        EvalCommand::Model(args) => return score_model(args),
        EvalCommand::Labels(args) => return score_labels(args),
        EvalCommand::Slam(args) => {
            let session = load_session(&args.session)?;
            let s = score_slam_run(&session, &args.session, &args.run)?;
            if args.json {
                say!("{}", serde_json::to_string_pretty(&s)?)?;
            } else {
                say!(
                    "ATE RMSE: final best path (scans.tum, every frame) {:.4} m, at the updates (trajectory.tum) {:.4} m, online estimate (online.tum) {:.4} m, odometry {:.4} m\nmap: surface match {:.3} (P·R/(P+R−P·R); precision {:.3}, recall {:.3}, one-cell tolerance), occupied IoU {:.3} (cell-exact), free-space coverage {:.3}",
                    s.ate_final_m, s.ate_updates_m, s.ate_online_m, s.ate_odometry_m, s.map.surface_match, s.map.precision, s.map.recall, s.map.occupied_iou, s.map.coverage
                )?;
            }
            return Ok(());
        }
    };
    let trajectory = tum::parse_trajectory(&args.trajectory, &read_text(&args.trajectory)?)?;
    let relations = parse_relations(&args.relations, &read_text(&args.relations)?)?;
    let s = score_relations(&trajectory, &relations, args.tolerance);
    if s.relations == 0 {
        let span = match (trajectory.first(), trajectory.last()) {
            (Some((a, _)), Some((b, _))) => format!("its poses span t = {a:.3} … {b:.3} s"),
            _ => "it has no poses".into(),
        };
        bail!(
            "{}: none of the {} relations of {} has both times among its poses within --tolerance {} s ({span}): a trajectory of another log?",
            args.trajectory.display(),
            s.unmatched,
            args.relations.display(),
            args.tolerance
        );
    }
    if args.json {
        say!("{}", serde_json::to_string_pretty(&s)?)?;
    } else {
        say!(
            "{} relations ({} unmatched): translation {:.4} ± {:.4} m, rotation {:.3} ± {:.3} deg (mean ± population sd)",
            s.relations,
            s.unmatched,
            s.translation_mean,
            s.translation_sd,
            s.rotation_mean,
            s.rotation_sd
        )?;
    }
    Ok(())
}
