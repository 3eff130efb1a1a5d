//! `spcoslam world ...`.

use super::simulate::load_scenario;
use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use spcoslam::config::SourceFile;
use spcoslam::render::render_world;
use spcoslam::sim::{plan_tour, World};
use std::path::PathBuf;

/// Subcommands of `spcoslam world`.
#[derive(Debug, Subcommand)]
pub enum WorldCommand {
    /// Draw a world (and a scenario's planned tour) as PNG.
    Render(RenderArgs),
}

/// Arguments of `spcoslam world render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// World file.
    pub world: PathBuf,
    /// Output PNG.
    #[arg(long)]
    pub png: PathBuf,
    /// Scenario whose planned tour is drawn, with its own walls and boxes and scene
    /// categories (its world must be this one).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Pixels per metre.
    #[arg(long, default_value_t = 40.0)]
    pub scale: f64,
}

/// Runs a `spcoslam world` subcommand.
pub fn run(cmd: &WorldCommand) -> Result<()> {
    let WorldCommand::Render(args) = cmd;
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 400.0) {
        bail!(
            "--scale must be in (0, 400] pixels per metre, got {}",
            args.scale
        );
    }
    let inputs = std::iter::once(&args.world).chain(&args.scenario);
    spcoslam::io::check_inputs_survive(&args.png, inputs)?;
    let file = SourceFile::read(&args.world)?;
    let world = World::from_source(&file)?;
    // With a scenario, its version of the world: its scene categories, its own walls
    // and boxes (those that change drawn apart), and its tour.
    let (world, legs, changing) = match &args.scenario {
        Some(path) => {
            let scenario = load_scenario(Some(path))?;
            if scenario.world_source.text() != file.text() {
                bail!(
                    "{}: its world is {}, not {}",
                    path.display(),
                    scenario.world_source.path().display(),
                    args.world.display()
                );
            }
            let changing = scenario.changing_obstacles();
            (
                scenario.world.clone(),
                plan_tour(&scenario, &|_, _, _| ())?,
                changing,
            )
        }
        None => (world, Vec::new(), Vec::new()),
    };
    render_world(&world, &legs, &changing, args.scale).save_png(&args.png)?;
    eprintln!("wrote {}", args.png.display());
    Ok(())
}
