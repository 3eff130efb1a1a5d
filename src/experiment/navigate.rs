//! "Go to X" after learning: each place's test utterance (its final name) recognized
//! with the max-weight particle's model, the goal driven to on that particle's map, in
//! the simulated world, from where the session left the robot; scored by the true pose.

use super::ExperimentError;
use crate::engine::{EngineParams, Learned, Method};
use crate::eval::navigation::{DriveScore, NavScores};
use crate::eval::place_recognition::{answers, name_rectangles};
use crate::nav::{drive_to, free_space, Localizer, NavLimits};
use crate::rng::{stream, Channel};
use crate::session::Session;
use crate::sim::{geodesic_distance, Scenario, Sim};

/// Stream offset between two drives' frames: each drive's lidar and odometry noise come
/// from frames no other drive (nor the session) uses.
const DRIVE_FRAMES: usize = 1 << 24;

/// The drives of `method`'s learning (`learned`, from `session` of `scenario`), one per
/// test utterance of a name in use at the end, and their scores: a drive succeeds as an
/// answer is right, by stopping inside the rectangle of a place bearing the name.
pub fn navigate(
    scenario: &Scenario,
    session: &Session,
    method: Method,
    learned: &Learned,
    params: &EngineParams,
    limits: &NavLimits,
) -> Result<(Vec<DriveScore>, Option<NavScores>), ExperimentError> {
    let steps = session.meta.steps;
    // The goals are the scorecard's answers (the same candidates drawn), so that a drive
    // fails beyond recognition only by driving.
    let learner = &learned.learners[learned.best];
    let concepts = params.concepts_for(method);
    let mut rng = stream(params.seed, Channel::Evaluation, learned.best as u64);
    let model = learner.segmenter.model();
    let scales = params.lexicon.scales;
    let goals = answers(
        session,
        model,
        &learner.concepts,
        scales,
        &concepts,
        &mut rng,
    );
    let robot = scenario.robot;
    let free = free_space(
        &learned.map,
        params.slam.occupied_threshold,
        robot.radius + robot.margin,
    );
    let truth_free = &scenario.final_phase().terrain.free;
    let last = session.observations.len() - 1;
    let (start, odometry) = (
        session.truth.poses[last],
        session.observations[last].odometry,
    );
    let estimate = learned.path.last().map_or(odometry, |&(_, pose)| pose);
    let mut drives = Vec::new();
    for (q, (truth, goal)) in session.truth.queries.iter().zip(&goals).enumerate() {
        // Where a drive for this name ends well: as its answer is right (the PRR rule).
        let Some(rectangles) = name_rectangles(session, steps, q) else {
            continue;
        };
        let inside = |p: [f64; 2]| {
            let within =
                |r: &[f64; 4]| (r[0]..=r[2]).contains(&p[0]) && (r[1]..=r[3]).contains(&p[1]);
            rectangles.iter().any(within)
        };
        let mut sim = Sim::new(scenario.clone()).map_err(|source| sim_error(scenario, source))?;
        let frame = last + (q + 1) * DRIVE_FRAMES;
        sim.resume(frame, start, odometry)
            .map_err(|source| sim_error(scenario, source))?;
        let mut localizer = Localizer::new(
            &learned.map,
            params.slam,
            &scenario.lidar,
            estimate,
            odometry,
        );
        let drive = drive_to(&mut sim, &mut localizer, &free, *goal, limits);
        let end = sim.true_pose();
        drives.push(DriveScore {
            place: truth.place.clone(),
            outcome: serde_json::to_value(drive.outcome)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            goal: drive.goal,
            end: [end.x, end.y],
            path: drawn(&drive.poses),
            success: inside([end.x, end.y]),
            length: drive.length(),
            shortest: geodesic_distance(truth_free, [start.x, start.y], &inside),
            bumps: drive.bumps,
            seconds: drive.seconds,
        });
    }
    let scores = NavScores::of(&drives);
    Ok((drives, scores))
}

fn sim_error(scenario: &Scenario, source: crate::sim::SimError) -> ExperimentError {
    ExperimentError::Sim {
        scenario: scenario.source.path().to_path_buf(),
        source,
    }
}

/// Every fifth pose of `poses` and the last, as points: a drive's path to draw.
fn drawn(poses: &[crate::math::Pose2]) -> Vec<[f64; 2]> {
    let mut points: Vec<[f64; 2]> = poses.iter().step_by(5).map(|p| [p.x, p.y]).collect();
    if poses.len() % 5 != 1 {
        points.extend(poses.last().map(|p| [p.x, p.y]));
    }
    points
}
