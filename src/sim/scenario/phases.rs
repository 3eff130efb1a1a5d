//! The world's layouts over a session (`[[change]]`): which walls and boxes stand from
//! which teaching step, each layout rasterised for the robot and checked.

use super::super::raster::RASTER_RESOLUTION;
use super::super::terrain::{terrain_bytes, Terrain};
use super::super::world::World;
use super::file::{ChangeFile, ScenarioFile};
use crate::config::{budget, ConfigError, SourceFile};

/// The world from one teaching step on: which walls and boxes stand, and the terrain
/// they leave.
#[derive(Debug, Clone)]
pub struct Phase {
    /// First teaching step (1-based) whose drive happens in this layout.
    pub from_step: usize,
    /// Per obstacle of the world, whether it stands.
    pub layout: Vec<bool>,
    /// The world rasterised with this layout.
    pub terrain: Terrain,
}

/// The phase of teaching step `step`.
pub(super) fn phase_at(phases: &[Phase], step: usize) -> &Phase {
    &phases[phase_index(phases, step)]
}

/// The index of [`phase_at`].
pub(super) fn phase_index(phases: &[Phase], step: usize) -> usize {
    phases
        .iter()
        .rposition(|p| p.from_step <= step)
        .unwrap_or(0)
}

/// The layouts of the world over the session, checked: the robot fits at the start in
/// the first, and every place can be reached from the start in at least one.
pub(super) fn phases(
    src: &SourceFile,
    world_source: &SourceFile,
    world: &World,
    file: &ScenarioFile,
) -> Result<Vec<Phase>, ConfigError> {
    let (cells, bytes) = terrain_bytes(world);
    let layouts = 1 + file.change.len();
    let what = || {
        format!("the world's {layouts} layout(s) rasterised at {RASTER_RESOLUTION} m ({cells:.2e} cells each)")
    };
    budget::check(what, layouts as f64 * bytes)
        .map_err(|e| world_source.error("bounds", e.to_string()))?;
    let start = [world.start.x, world.start.y];
    let robot = &file.robot;
    let rasterise = |layout: Vec<bool>, from_step: usize| {
        Terrain::new(world, &layout, robot, start).map(|terrain| Phase {
            from_step,
            layout,
            terrain,
        })
    };
    let no_fit = format!(
        "a robot of radius {} m with margin {} m does not fit at the start",
        robot.radius, robot.margin
    );
    let first = rasterise(world.present.clone(), 1)
        .ok_or_else(|| world_source.error("start.position", no_fit.clone()))?;
    let mut phases = vec![first];
    let mut order: Vec<(usize, &ChangeFile)> = file.change.iter().enumerate().collect();
    order.sort_by_key(|(_, c)| c.step);
    for (i, change) in order {
        let field = format!("change[{i}]");
        if change.step == 0 || change.step > file.steps {
            return Err(src.error(
                &format!("{field}.step"),
                format!("step {} is outside 1..={}", change.step, file.steps),
            ));
        }
        let mut layout = phases.last().map(|p| p.layout.clone()).unwrap_or_default();
        for (key, ids, stands) in [
            ("remove", &change.remove, false),
            ("add", &change.add, true),
        ] {
            for (j, id) in ids.iter().enumerate() {
                let index = world.obstacle_index(id).ok_or_else(|| {
                    src.error(
                        &format!("{field}.{key}[{j}]"),
                        format!("no wall or box has id `{id}`"),
                    )
                })?;
                if layout[index] == stands {
                    let state = if stands {
                        "already stands"
                    } else {
                        "is not there"
                    };
                    return Err(src.error(
                        &format!("{field}.{key}[{j}]"),
                        format!("`{id}` {state} before step {}", change.step),
                    ));
                }
                layout[index] = stands;
            }
        }
        let phase = rasterise(layout, change.step)
            .ok_or_else(|| src.error(&field, format!("after this change {no_fit}")))?;
        if phases.last().is_some_and(|p| p.from_step == change.step) {
            phases.pop();
        }
        phases.push(phase);
    }
    for (k, place) in world.places.iter().enumerate() {
        if phases.iter().all(|p| p.terrain.goals[k].is_empty()) {
            return Err(world_source.error(
                &format!("places[{k}]"),
                format!(
                    "place `{}` cannot be reached from the start by a robot of radius {} m with margin {} m",
                    place.id, robot.radius, robot.margin
                ),
            ));
        }
    }
    Ok(phases)
}

/// Every place of a listed tour can be reached at the step it is taught, in the layout
/// of that step.
pub(super) fn check_tour_reachable(
    src: &SourceFile,
    world: &World,
    phases: &[Phase],
    list: &[usize],
    steps: usize,
) -> Result<(), ConfigError> {
    for (k, &place) in list.iter().cycle().take(steps).enumerate() {
        if phase_at(phases, k + 1).terrain.goals[place].is_empty() {
            return Err(src.error(
                &format!("tour[{}]", k % list.len()),
                format!(
                    "step {}: place `{}` cannot be reached then",
                    k + 1,
                    world.places[place].id
                ),
            ));
        }
    }
    Ok(())
}
