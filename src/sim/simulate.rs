//! The simulation pipeline: scenario in, session out.

use super::drive::follow;
use super::lidar::{exact_scan, noisy_scan};
use super::odometry::integrate_odometry;
use super::planner::plan_path;
use super::scenario::{Scenario, Tour};
use super::scene::Scene;
use super::vision::{prototype, view};
use super::SimError;
use crate::math::Pose2;
use crate::rng::{stream, Channel};
use crate::session::{
    GroundTruth, Observation, Session, SessionMeta, Sources, Teaching, TruthEvent, UtteranceTruth,
    FORMAT_VERSION,
};
use crate::speech::{hear, parse_romaji, Lattice, Phrase, TEST_PHRASE};
use rand::seq::SliceRandom;
use rand::RngExt;
use rayon::prelude::*;

/// Frames scanned between two progress reports.
const SCAN_CHUNK: usize = 256;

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
/// their goals are drawn, so they are planned in parallel.
pub fn plan_tour(scenario: &Scenario) -> Result<Vec<Leg>, SimError> {
    let places = tour(scenario);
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
        .map(|(k, &place)| {
            let from = if k == 0 { start } else { goals[k - 1] };
            let free = &scenario.phase_at(k + 1).terrain.free;
            let waypoints = plan_path(free, from, goals[k]).ok_or_else(|| SimError::NoPath {
                step: k + 1,
                place: scenario.world.places[place].id.clone(),
            })?;
            Ok(Leg {
                step: k + 1,
                place,
                waypoints,
            })
        })
        .collect()
}

/// Simulates `scenario` into a session. `progress` is told of each stage's advance.
pub fn simulate(scenario: &Scenario, progress: Progress<'_>) -> Result<Session, SimError> {
    let legs = plan_tour(scenario)?;
    let mut scene = Scene::new(
        &scenario.world.obstacles,
        scenario.robot.radius,
        scenario.world.start,
    );
    let drive = drive_tour(scenario, &legs, &mut scene, progress)?;
    let odometry = integrate_odometry(&drive.poses, &scenario.odometry, scenario.seed);
    let ranges = scan_frames(scenario, &mut scene, &drive, progress);
    let dt = frame_period(scenario);
    let mut observations: Vec<Observation> = odometry
        .into_iter()
        .zip(ranges)
        .enumerate()
        .map(|(frame, (odometry, ranges))| Observation {
            frame,
            time: frame as f64 * dt,
            odometry,
            ranges,
            teaching: None,
        })
        .collect();
    let (events, utterances) = teach(scenario, &legs, &drive, &mut observations)?;
    let (queries, query_truth) = test_utterances(scenario)?;
    Ok(Session {
        meta: session_meta(scenario, drive.poses.len()),
        observations,
        queries,
        truth: GroundTruth {
            poses: drive.poses,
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

/// Seconds between frames: one frame per lidar scan.
fn frame_period(scenario: &Scenario) -> f64 {
    1.0 / scenario.lidar.rate_hz
}

/// The tour as driven: the true pose of every frame.
struct Drive {
    /// True pose per frame, the start first.
    poses: Vec<Pose2>,
    /// The frame of each teaching event (the last frame of its leg).
    teaching_frames: Vec<usize>,
    /// `(first frame, phase index)` of each layout the frames were driven in.
    layouts: Vec<(usize, usize)>,
}

/// Stage 3: drives each leg within the robot's speed limits; the last frame of a leg is
/// its teaching event. The world changes (if the scenario says so) as the drive to a
/// step begins. A leg that takes far longer than its length and turns allow, or a pose
/// overlapping a wall, is an error.
fn drive_tour(
    scenario: &Scenario,
    legs: &[Leg],
    scene: &mut Scene,
    progress: Progress<'_>,
) -> Result<Drive, SimError> {
    let dt = frame_period(scenario);
    let robot = &scenario.robot;
    let mut poses = vec![scenario.world.start];
    let mut teaching_frames = Vec::with_capacity(legs.len());
    let mut layouts: Vec<(usize, usize)> = Vec::new();
    for leg in legs {
        let phase = scenario.phase_index(leg.step);
        if layouts.last().map(|l| l.1) != Some(phase) {
            scene.set_layout(&scenario.phases[phase].layout);
            let first_frame = if layouts.is_empty() { 0 } else { poses.len() };
            layouts.push((first_frame, phase));
        }
        progress("driving", leg.step - 1, legs.len());
        let length: f64 = leg
            .waypoints
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let turns = leg.waypoints.len() as f64 * std::f64::consts::PI / robot.max_angular;
        let allowed = 10.0 * (length / robot.max_linear + turns) + 60.0;
        let start = *poses.last().unwrap_or(&scenario.world.start);
        let driven = follow(
            start,
            &leg.waypoints,
            robot.max_linear,
            robot.max_angular,
            dt,
            (allowed / dt) as usize,
        )
        .ok_or_else(|| SimError::Stuck {
            step: leg.step,
            place: scenario.world.places[leg.place].id.clone(),
            seconds: allowed,
        })?;
        for pose in driven {
            scene.set_robot_pose(&pose);
            if scene.disc_collides([pose.x, pose.y]) {
                return Err(SimError::Collision {
                    frame: poses.len(),
                    x: pose.x,
                    y: pose.y,
                });
            }
            poses.push(pose);
        }
        if teaching_frames.last() == Some(&(poses.len() - 1)) {
            // Taught twice in a row at one spot: the second event gets its own frame.
            poses.push(*poses.last().unwrap_or(&scenario.world.start));
        }
        teaching_frames.push(poses.len() - 1);
    }
    progress("driving", legs.len(), legs.len());
    Ok(Drive {
        poses,
        teaching_frames,
        layouts,
    })
}

/// Stage 5: the lidar scan of every frame, in parallel, in the layout the frame was
/// driven in; frame k always draws from its own stream.
fn scan_frames(
    scenario: &Scenario,
    scene: &mut Scene,
    drive: &Drive,
    progress: Progress<'_>,
) -> Vec<Vec<f32>> {
    let (poses, lidar) = (&drive.poses, &scenario.lidar);
    let mut ranges: Vec<Vec<f32>> = Vec::with_capacity(poses.len());
    for (n, &(begin, phase)) in drive.layouts.iter().enumerate() {
        let end = drive.layouts.get(n + 1).map_or(poses.len(), |l| l.0);
        scene.set_layout(&scenario.phases[phase].layout);
        for chunk_start in (begin..end).step_by(SCAN_CHUNK) {
            progress("scanning", chunk_start, poses.len());
            let chunk = &poses[chunk_start..end.min(chunk_start + SCAN_CHUNK)];
            let scene = &*scene;
            let scans: Vec<Vec<f32>> = chunk
                .par_iter()
                .enumerate()
                .map(|(k, pose)| {
                    let frame = (chunk_start + k) as u64;
                    let mut rng = stream(scenario.seed, Channel::Lidar, frame);
                    noisy_scan(&exact_scan(scene, pose, lidar), lidar, &mut rng)
                })
                .collect();
            ranges.extend(scans);
        }
    }
    progress("scanning", poses.len(), poses.len());
    ranges
}

/// Stage 6: the teaching events — at each one's frame the image features (one
/// prototype per scene category, in order of first appearance in the world) and the
/// utterance heard go to the observations; the place, its name then, its category and
/// the true pose go to the ground truth, with what was said.
fn teach(
    scenario: &Scenario,
    legs: &[Leg],
    drive: &Drive,
    observations: &mut [Observation],
) -> Result<(Vec<TruthEvent>, Vec<UtteranceTruth>), SimError> {
    let mut categories: Vec<&str> = Vec::new();
    for p in &scenario.world.places {
        if !categories.contains(&p.category.as_str()) {
            categories.push(&p.category);
        }
    }
    let prototypes = (0..categories.len())
        .map(|c| prototype(&scenario.vision, scenario.seed, c))
        .collect::<Result<Vec<_>, _>>()?;
    let mut events = Vec::with_capacity(legs.len());
    let mut utterances = Vec::with_capacity(legs.len());
    for (leg, &frame) in legs.iter().zip(&drive.teaching_frames) {
        let place = &scenario.world.places[leg.place];
        let category = categories
            .iter()
            .position(|c| *c == place.category)
            .unwrap_or(0);
        let image = view(
            &scenario.vision,
            &prototypes[category],
            scenario.seed,
            leg.step,
        )?;
        let name = scenario.name_at(leg.place, leg.step);
        let (lattice, truth) =
            utterance(scenario, leg.place, leg.step, Occasion::Teaching(leg.step))?;
        utterances.push(truth);
        observations[frame].teaching = Some(Teaching {
            step: leg.step,
            image,
            lattice,
        });
        events.push(TruthEvent {
            step: leg.step,
            frame,
            place: place.id.clone(),
            name: name.to_string(),
            category: place.category.clone(),
            pose: drive.poses[frame],
        });
    }
    Ok((events, utterances))
}

/// Stage 7: the place-recognition test utterances: one per place with its final name,
/// then one per name a place bore before a rename.
fn test_utterances(scenario: &Scenario) -> Result<(Vec<Lattice>, Vec<UtteranceTruth>), SimError> {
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
        frame_period: frame_period(scenario),
        robot: scenario.robot,
        lidar: scenario.lidar,
        odometry: scenario.odometry,
        vision: scenario.vision,
        speech: scenario.speech.clone(),
    }
}

/// Stream index of the first test utterance; teaching steps use indices below it.
const QUERY_STREAM_BASE: u64 = 1 << 32;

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

/// When something is said about a place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occasion {
    /// At this teaching step (1-based): a carrier phrase from the scenario's set.
    Teaching(usize),
    /// A test utterance "{name} ni iqte"; the number tells a place's test utterances
    /// (one per name it bore) apart, each with its own stream.
    Test(u64),
}

/// What is said about place `place` with its name at `step`, and what is heard.
pub fn utterance(
    scenario: &Scenario,
    place: usize,
    step: usize,
    occasion: Occasion,
) -> Result<(Lattice, UtteranceTruth), SimError> {
    let places = scenario.world.places.len() as u64;
    let index = match occasion {
        Occasion::Teaching(step) => step as u64,
        Occasion::Test(query) => QUERY_STREAM_BASE + place as u64 + query * places,
    };
    let mut rng = stream(scenario.seed, Channel::Speech, index);
    let (phrase, teaching) = match occasion {
        Occasion::Teaching(step) => (
            scenario.phrases[rng.random_range(0..scenario.phrases.len())].clone(),
            Some(step),
        ),
        Occasion::Test(_) => (Phrase::parse(TEST_PHRASE)?, None),
    };
    let name = scenario.name_at(place, step);
    let syllables =
        parse_romaji(name).map_err(|e| SimError::Config(scenario.error("world", e.to_string())))?;
    let spoken = phrase.say(&syllables);
    let lattice = hear(&spoken.syllables, &scenario.speech.channel, &mut rng)?;
    let truth = UtteranceTruth {
        step: teaching,
        place: scenario.world.places[place].id.clone(),
        name: name.to_string(),
        phrase: phrase.template.clone(),
        held: None,
        spoken,
    };
    Ok((lattice, truth))
}
