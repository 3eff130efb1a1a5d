//! The simulation pipeline: scenario in, session out.

use super::drive::follow;
use super::lidar::{exact_scan, noisy_scan};
use super::odometry::integrate_odometry;
use super::planner::plan_path;
use super::scenario::{Scenario, Tour};
use super::scene::Scene;
use super::vision::{prototype, view};
use super::SimError;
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
    let n = scenario.world.places.len();
    match &scenario.tour {
        Tour::Places(list) => list.iter().copied().cycle().take(scenario.steps).collect(),
        Tour::Balanced => {
            let mut rng = stream(scenario.seed, Channel::Tour, 0);
            let mut order: Vec<usize> = Vec::with_capacity(scenario.steps + n);
            while order.len() < scenario.steps {
                let mut round: Vec<usize> = (0..n).collect();
                round.shuffle(&mut rng);
                if n > 1 && order.last() == round.first() {
                    round.swap(0, n - 1);
                }
                order.extend(round);
            }
            order.truncate(scenario.steps);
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
            let candidates = &scenario.terrain.goals[place];
            let mut rng = stream(scenario.seed, Channel::Goals, k as u64 + 1);
            candidates[rng.random_range(0..candidates.len())]
        })
        .collect();
    places
        .par_iter()
        .enumerate()
        .map(|(k, &place)| {
            let from = if k == 0 { start } else { goals[k - 1] };
            let waypoints = plan_path(&scenario.terrain.free, from, goals[k]).ok_or_else(|| {
                SimError::NoPath {
                    step: k + 1,
                    place: scenario.world.places[place].id.clone(),
                }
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
    let dt = 1.0 / scenario.lidar.rate_hz;
    let robot = &scenario.robot;
    let mut scene = Scene::new(
        &scenario.world.obstacles,
        robot.radius,
        scenario.world.start,
    );

    // Stage 3: drive each leg; the last frame of a leg is its teaching event.
    let mut poses = vec![scenario.world.start];
    let mut teaching_frames = Vec::with_capacity(legs.len());
    for leg in &legs {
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

    // Stage 4: odometry.
    let odometry = integrate_odometry(&poses, &scenario.odometry, scenario.seed);

    // Stage 5: lidar, in parallel; frame k always draws from its own stream.
    let lidar = &scenario.lidar;
    let mut ranges: Vec<Vec<f32>> = Vec::with_capacity(poses.len());
    for (c, chunk) in poses.chunks(SCAN_CHUNK).enumerate() {
        progress("scanning", c * SCAN_CHUNK, poses.len());
        let first = c * SCAN_CHUNK;
        let scans: Vec<Vec<f32>> = chunk
            .par_iter()
            .enumerate()
            .map(|(k, pose)| {
                let mut rng = stream(scenario.seed, Channel::Lidar, (first + k) as u64);
                noisy_scan(&exact_scan(&scene, pose, lidar), lidar, &mut rng)
            })
            .collect();
        ranges.extend(scans);
    }
    progress("scanning", poses.len(), poses.len());

    // Stage 6: image features, one prototype per category in order of first appearance.
    let mut categories: Vec<&str> = Vec::new();
    for p in &scenario.world.places {
        if !categories.contains(&p.category.as_str()) {
            categories.push(&p.category);
        }
    }
    let prototypes = (0..categories.len())
        .map(|c| prototype(&scenario.vision, scenario.seed, c))
        .collect::<Result<Vec<_>, _>>()?;

    let mut observations: Vec<Observation> = poses
        .iter()
        .zip(odometry)
        .zip(ranges)
        .enumerate()
        .map(|(frame, ((_, odometry), ranges))| Observation {
            frame,
            time: frame as f64 * dt,
            odometry,
            ranges,
            teaching: None,
        })
        .collect();
    let mut events = Vec::with_capacity(legs.len());
    let mut utterances = Vec::with_capacity(legs.len());
    for (leg, &frame) in legs.iter().zip(&teaching_frames) {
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
        let (lattice, truth) = utterance(scenario, leg.place, leg.step, Some(leg.step))?;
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
            pose: poses[frame],
        });
    }
    // Stage 7: one place-recognition test utterance per place, with its final name.
    let (queries, query_truth): (Vec<_>, Vec<_>) = (0..scenario.world.places.len())
        .map(|k| utterance(scenario, k, scenario.steps, None))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let meta = SessionMeta {
        format_version: FORMAT_VERSION,
        generator: format!("spcoslam {}", env!("CARGO_PKG_VERSION")),
        scenario: scenario.name.clone(),
        world: scenario.world.name.clone(),
        seed: scenario.seed,
        steps: scenario.steps,
        frames: poses.len(),
        frame_period: dt,
        robot: scenario.robot,
        lidar: scenario.lidar,
        odometry: scenario.odometry,
        vision: scenario.vision,
        speech: scenario.speech.clone(),
    };
    Ok(Session {
        meta,
        observations,
        queries,
        truth: GroundTruth {
            poses,
            events,
            map: scenario.terrain.occupancy.clone(),
            utterances,
            queries: query_truth,
        },
        sources: Sources {
            world: scenario.world_source.text().to_string(),
            scenario: scenario.source.text().to_string(),
        },
    })
}

/// Stream index of the first test utterance; teaching steps use indices below it.
const QUERY_STREAM_BASE: u64 = 1 << 32;

/// What is said about place `place` with its name at `step`, and what is heard: at a
/// teaching step (`teaching = Some(step)`) a carrier phrase drawn from the scenario's
/// set; otherwise the test phrase "{name} ni iqte".
pub fn utterance(
    scenario: &Scenario,
    place: usize,
    step: usize,
    teaching: Option<usize>,
) -> Result<(Lattice, UtteranceTruth), SimError> {
    let index = teaching.map_or(QUERY_STREAM_BASE + place as u64, |s| s as u64);
    let mut rng = stream(scenario.seed, Channel::Speech, index);
    let phrase = match teaching {
        Some(_) => scenario.phrases[rng.random_range(0..scenario.phrases.len())].clone(),
        None => Phrase::parse(TEST_PHRASE)?,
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
        spoken,
    };
    Ok((lattice, truth))
}
