//! `spcoslam eval ...`: scoring estimates.

use anyhow::Result;
use clap::{Args, Subcommand};
use spcoslam::eval::relations::{parse_relations, score_relations};
use spcoslam::io::{read_text, tum};
use std::path::PathBuf;

/// Subcommands of `spcoslam eval`.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// The relation metric of Kümmerle et al. 2009 on a time-stamped trajectory.
    Relations(RelationsArgs),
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
    #[arg(long, default_value_t = 1e-3)]
    pub tolerance: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs a `spcoslam eval` subcommand.
pub fn run(cmd: &EvalCommand) -> Result<()> {
    let EvalCommand::Relations(args) = cmd;
    let trajectory = tum::parse_trajectory(&args.trajectory, &read_text(&args.trajectory)?)?;
    let relations = parse_relations(&args.relations, &read_text(&args.relations)?)?;
    let s = score_relations(&trajectory, &relations, args.tolerance);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!(
            "{} relations ({} unmatched): translation {:.4} ± {:.4} m, rotation {:.3} ± {:.3} deg",
            s.relations,
            s.unmatched,
            s.translation_mean,
            s.translation_sd,
            s.rotation_mean,
            s.rotation_sd
        );
    }
    Ok(())
}
