//! The simulation pipeline: scenario in, session out.

use super::drive::WaypointFollower;
use super::planner::PathPlanner;
use super::scenario::{Scenario, Tour};
use super::stepper::Sim;
use super::utterance::{utterance, Occasion};
use super::SimError;
use crate::config::budget;
use crate::math::Pose2;
use crate::rng::{stream, Channel};
use crate::session::{
    GroundTruth, Observation, Session, SessionMeta, Sources, TruthEvent, UtteranceTruth,
    FORMAT_VERSION,
};
use crate::speech::Lattice;
use rand::seq::SliceRandom;
use rand::RngExt;
use rayon::prelude::*;

/// Progress of a long simulation, reported as `(stage, done, total)`.
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);

/// One teaching step's drive: from the previous stop to a spot in the place.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Teaching step, from 1.
    pub step: usize,
    /// Index of the place taught.
    pub place: usize,
    /// Way points from the previous stop to the goal.
    pub waypoints: Vec<[f64; 2]>,
}

/// Refuses a tour whose frames (at least its way points' length at full speed, one
/// frame per scan, each with its ranges if `keep_ranges`) the memory budget
/// ([`crate::config::budget`]) cannot hold.
fn check_frame_budget(
    scenario: &Scenario,
    legs: &[Leg],
    keep_ranges: bool,
) -> Result<(), SimError> {
    let length: f64 = legs
        .iter()
        .flat_map(|l| l.waypoints.windows(2))
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let step = scenario.robot.max_linear * scenario.lidar.frame_period();
    let frames = length / step + legs.len() as f64;
    let beams = scenario.lidar.beams;
    let ranges = if keep_ranges {
        beams * size_of::<f32>()
    } else {
        0
    };
    let per_frame = size_of::<Observation>() + size_of::<Pose2>() + ranges;
    let what = || {
        format!(
            "the tour drives {length:.0} m, at least {frames:.2e} frames of {beams} beams at robot.max_linear {} m/s and lidar.rate_hz {}",
            scenario.robot.max_linear, scenario.lidar.rate_hz
        )
    };
    budget::check(what, frames * per_frame as f64).map_err(|e| {
        let advice = "; fewer steps, a faster robot or a slower lidar";
        SimError::Config(scenario.error("steps", format!("{e}{advice}")))
    })
}

/// Stage 1: the place index taught at each step.
fn tour(scenario: &Scenario) -> Vec<usize> {
    match &scenario.tour {
        Tour::Places(list) => list.iter().copied().cycle().take(scenario.steps).collect(),
        Tour::Balanced => {
            let mut rng = stream(scenario.seed, Channel::Tour, 0);
            let reachable = |step: usize, place: usize| {
                !scenario.phase_at(step).terrain.goals[place].is_empty()
            };
            let mut order: Vec<usize> = Vec::with_capacity(scenario.steps);
            while order.len() < scenario.steps {
                // A random order of the places the world lets the robot reach now.
                let first_step = order.len() + 1;
                let mut round: Vec<usize> = (0..scenario.world.places.len())
                    .filter(|&p| reachable(first_step, p))
                    .collect();
                round.shuffle(&mut rng);
                let n = round.len();
                if n > 1 && order.last() == round.first() {
                    round.swap(0, n - 1);
                }
                for place in round {
                    if order.len() < scenario.steps && reachable(order.len() + 1, place) {
                        order.push(place);
                    }
                }
            }
            order
        }
    }
}

/// Stages 1–3 without driving: the tour's legs, as planned. Legs are independent once
/// their goals are drawn, so they are planned in parallel; `progress` is told of each
/// leg planned (stage `planning`: across a large open world a leg takes seconds).
pub fn plan_tour(scenario: &Scenario, progress: Progress<'_>) -> Result<Vec<Leg>, SimError> {
    let places = tour(scenario);
    let planned = std::sync::atomic::AtomicUsize::new(0);
    let start = [scenario.world.start.x, scenario.world.start.y];
    let goals: Vec<[f64; 2]> = places
        .iter()
        .enumerate()
        .map(|(k, &place)| {
            let candidates = &scenario.phase_at(k + 1).terrain.goals[place];
            let mut rng = stream(scenario.seed, Channel::Goals, k as u64 + 1);
            candidates[rng.random_range(0..candidates.len())]
        })
        .collect();
    places
        .par_iter()
        .enumerate()
        .map_init(PathPlanner::default, |planner, (k, &place)| {
            let from = if k == 0 { start } else { goals[k - 1] };
            let free = &scenario.phase_at(k + 1).terrain.free;
            let waypoints = planner
                .plan(free, from, goals[k])
                .ok_or_else(|| SimError::NoPath {
                    step: k + 1,
                    place: scenario.world.places[place].id.clone(),
                })?;
            let done = planned.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress("planning", done, places.len());
            Ok(Leg {
                step: k + 1,
                place,
                waypoints,
            })
        })
        .collect()
}

/// Simulates `scenario` into a session: the planned tour driven in a [`Sim`], frame by
/// frame, the last frame of each leg its teaching event. `progress` is told of each
/// leg driven.
pub fn simulate(scenario: &Scenario, progress: Progress<'_>) -> Result<Session, SimError> {
    simulate_streamed(scenario, progress, true, &mut |_| Ok::<(), SimError>(()))
}

/// [`simulate`], handing each frame's observation (its teaching attached) to `sink` as
/// soon as it is complete, in frame order: a learner in the loop takes the frames as the
/// robot drives. The session returned holds every observation's ranges only if
/// `keep_ranges`; without, its observations carry none (the frames' times, odometry and
/// teaching stay, which is what scoring needs), so memory does not grow with the scans.
pub fn simulate_streamed<E: From<SimError>>(
    scenario: &Scenario,
    progress: Progress<'_>,
    keep_ranges: bool,
    sink: &mut dyn FnMut(&Observation) -> Result<(), E>,
) -> Result<Session, E> {
    let legs = plan_tour(scenario, progress)?;
    check_frame_budget(scenario, &legs, keep_ranges)?;
    let mut sim = Sim::new(scenario.clone())?;
    let mut frames = Frames {
        pending: sim.observe(),
        kept: Vec::new(),
        keep_ranges,
    };
    let mut poses = vec![sim.true_pose()];
    let mut events: Vec<TruthEvent> = Vec::with_capacity(legs.len());
    let mut utterances = Vec::with_capacity(legs.len());
    for leg in &legs {
        progress("driving", leg.step - 1, legs.len());
        sim.enter_step(leg.step);
        drive_leg(&mut sim, leg, &mut |o, pose| {
            poses.push(pose);
            frames.push(o, sink)
        })?;
        if events.last().is_some_and(|e| e.frame == sim.frame()) {
            // Taught twice in a row at one spot: the second event gets its own frame.
            frames.push(sim.stay()?, sink)?;
            poses.push(sim.true_pose());
        }
        let taught = sim.teach(leg.step, leg.place)?;
        frames.pending.teaching = Some(taught.teaching);
        events.push(taught.event);
        utterances.push(taught.utterance);
    }
    let observations = frames.finish(sink)?;
    progress("driving", legs.len(), legs.len());
    let (queries, query_truth) = test_utterances(scenario)?;
    Ok(Session {
        meta: session_meta(scenario, poses.len()),
        observations,
        queries,
        truth: GroundTruth {
            poses,
            events,
            map: scenario.final_phase().terrain.occupancy.clone(),
            utterances,
            queries: query_truth,
        },
        sources: Sources {
            world: scenario.world_source.text().to_string(),
            scenario: scenario.source.text().to_string(),
        },
    })
}

/// The frames simulated so far: the latest is held until no teaching can be attached to
/// it any more, then handed on and kept.
struct Frames {
    pending: Observation,
    kept: Vec<Observation>,
    keep_ranges: bool,
}

impl Frames {
    /// Hands the pending frame to `sink` and keeps it; `next` is pending.
    fn push<E>(
        &mut self,
        next: Observation,
        sink: &mut dyn FnMut(&Observation) -> Result<(), E>,
    ) -> Result<(), E> {
        let done = std::mem::replace(&mut self.pending, next);
        keep(&mut self.kept, self.keep_ranges, done, sink)
    }

    /// Hands the last frame on; every frame, in order.
    fn finish<E>(
        self,
        sink: &mut dyn FnMut(&Observation) -> Result<(), E>,
    ) -> Result<Vec<Observation>, E> {
        let Frames {
            pending,
            mut kept,
            keep_ranges,
        } = self;
        keep(&mut kept, keep_ranges, pending, sink)?;
        Ok(kept)
    }
}

/// Hands `done` to `sink`, then adds it to `kept` (without its scan unless
/// `keep_ranges`).
fn keep<E>(
    kept: &mut Vec<Observation>,
    keep_ranges: bool,
    mut done: Observation,
    sink: &mut dyn FnMut(&Observation) -> Result<(), E>,
) -> Result<(), E> {
    sink(&done)?;
    if !keep_ranges {
        done.ranges = Vec::new();
    }
    kept.push(done);
    Ok(())
}

/// Drives `leg` in `sim` within the robot's speed limits, following its way points from
/// the true pose (the tour is ground truth's plan, not the robot's), each frame handed
/// to `frame` with its true pose. A leg that takes far longer than its length and turns
/// allow is an error, and so is a pose overlapping a wall.
fn drive_leg<E: From<SimError>>(
    sim: &mut Sim,
    leg: &Leg,
    frame: &mut dyn FnMut(Observation, Pose2) -> Result<(), E>,
) -> Result<(), E> {
    let scenario = sim.scenario();
    let robot = scenario.robot;
    let dt = sim.frame_period();
    let length: f64 = leg
        .waypoints
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let turns = leg.waypoints.len() as f64 * std::f64::consts::PI / robot.max_angular;
    let allowed = 10.0 * (length / robot.max_linear + turns) + 60.0;
    let stuck = SimError::Stuck {
        step: leg.step,
        place: scenario.world.places[leg.place].id.clone(),
        seconds: allowed,
    };
    let max_periods = (allowed / dt) as usize;
    let mut follower = WaypointFollower::new(&leg.waypoints, robot.max_linear, robot.max_angular);
    // The drive does not look at its scans, and the layout stays for the leg: the leg is
    // driven first and its frames scanned after, in parallel, then handed on in order.
    let mut states = Vec::new();
    while let Some(command) = follower.command(&sim.true_pose(), dt) {
        if states.len() >= max_periods {
            return Err(stuck.into());
        }
        states.push(sim.advance(command)?);
    }
    let observations: Vec<Observation> = states.par_iter().map(|s| sim.observe_at(s)).collect();
    for (observation, state) in observations.into_iter().zip(&states) {
        frame(observation, state.pose)?;
    }
    Ok(())
}

/// The place-recognition test utterances of `scenario` and what each says: one per place
/// with its final name, then one per name a place bore before a rename. They do not
/// depend on the drive, so a learner in the loop has them from the start.
pub fn test_utterances(
    scenario: &Scenario,
) -> Result<(Vec<Lattice>, Vec<UtteranceTruth>), SimError> {
    Ok(test_names(scenario)
        .into_iter()
        .map(|(place, held, index)| {
            let (lattice, mut truth) = utterance(scenario, place, held[1], Occasion::Test(index))?;
            truth.held = Some(held);
            Ok((lattice, truth))
        })
        .collect::<Result<Vec<_>, SimError>>()?
        .into_iter()
        .unzip())
}

/// The session's metadata: what was simulated, with which sensors, by which version.
fn session_meta(scenario: &Scenario, frames: usize) -> SessionMeta {
    SessionMeta {
        format_version: FORMAT_VERSION,
        generator: format!("spcoslam {}", env!("CARGO_PKG_VERSION")),
        scenario: scenario.name.clone(),
        world: scenario.world.name.clone(),
        seed: scenario.seed,
        steps: scenario.steps,
        frames,
        frame_period: scenario.lidar.frame_period(),
        robot: scenario.robot,
        lidar: scenario.lidar,
        odometry: scenario.odometry,
        vision: scenario.vision,
        speech: scenario.speech.clone(),
    }
}

/// The names to test: per place, `(place, [first, last] step it bears the name, query
/// number)`; the final names first (query number 0), then every earlier name (1, 2, …).
fn test_names(scenario: &Scenario) -> Vec<(usize, [usize; 2], u64)> {
    let places = scenario.world.places.len();
    let mut finals = Vec::with_capacity(places);
    let mut earlier = Vec::new();
    for place in 0..places {
        let mut spans: Vec<[usize; 2]> = Vec::new();
        for step in 1..=scenario.steps {
            match spans.last_mut() {
                Some(span) if scenario.name_at(place, step) == scenario.name_at(place, span[0]) => {
                    span[1] = step
                }
                _ => spans.push([step, step]),
            }
        }
        if let Some(last) = spans.pop() {
            finals.push((place, last, 0));
        }
        earlier.extend(
            spans
                .into_iter()
                .enumerate()
                .map(|(j, span)| (place, span, j as u64 + 1)),
        );
    }
    finals.extend(earlier);
    finals
}
