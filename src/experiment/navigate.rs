//! "Go to X" after learning: each place's test utterance (its final name) recognized
//! with the max-weight particle's model, the goal driven to on that particle's map, in
//! the simulated world, from where the session left the robot; scored by the true pose.

use super::ExperimentError;
use crate::engine::{EngineParams, Learned, Method};
use crate::eval::navigation::{DriveScore, NavScores};
use crate::eval::place_recognition::{answers, name_rectangles};
use crate::math::Pose2;
use crate::nav::{drive_to, free_space, FilterTracker, Localizer, NavLimits, Tracker, Tracking};
use crate::rng::{stream, Channel};
use crate::session::Session;
use crate::sim::{geodesic_distance, FreeSpace, Scenario, Sim};
use crate::slam::{OccupancyMap, SlamParams};

/// When and how a learner drives: after the session, and at the teaching steps
/// `at_steps` (from where the robot stood then, on the map it had then), each drive
/// within `limits`, its pose kept by `tracking`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Navigation {
    /// The limits of each drive.
    pub limits: NavLimits,
    /// Teaching steps at which to drive too.
    pub at_steps: Vec<usize>,
    /// What keeps the pose while driving.
    pub tracking: Tracking,
}

/// A set of drives and their scores (`None` for no drives).
pub type Drives = (Vec<DriveScore>, Option<NavScores>);

/// Stream offset between two drives' frames: each drive's lidar and odometry noise come
/// from frames no other drive (nor the session) uses.
pub(super) const DRIVE_FRAMES: usize = 1 << 24;

/// The drives of `method`'s learning (`learned`, from `session` of `scenario`) after the
/// session, one per test utterance of a name in use at the end, and their scores: a
/// drive succeeds as an answer is right, by stopping inside the rectangle of a place
/// bearing the name. The goals are the scorecard's answers (the same candidates drawn),
/// so that a drive fails beyond recognition only by driving.
pub fn navigate(
    scenario: &Scenario,
    session: &Session,
    method: Method,
    learned: &Learned,
    params: &EngineParams,
    navigation: &Navigation,
) -> Result<Drives, ExperimentError> {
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
    let last = session.observations.len() - 1;
    let estimate = learned
        .path
        .last()
        .map_or(session.observations[last].odometry, |p| p.1);
    let from = DriveStart {
        step: session.meta.steps,
        frame: last,
        estimate,
    };
    drive_all(
        scenario,
        session,
        &goals,
        &learned.map,
        &from,
        params,
        navigation,
    )
}

/// The drives at teaching step `step` of `learned`'s run (a snapshot kept at that step):
/// from where the robot stood then, on the map it had, to the goals its answers then
/// gave (the step's PRR answers), scored in the layout of that step.
pub fn navigate_at(
    scenario: &Scenario,
    session: &Session,
    learned: &Learned,
    step: usize,
    params: &EngineParams,
    navigation: &Navigation,
) -> Result<Option<Drives>, ExperimentError> {
    let snapshot = learned.snapshots.iter().find(|s| s.step == step);
    let record = learned.steps.iter().find(|r| r.step == step);
    let (Some(snapshot), Some(record)) = (snapshot, record) else {
        return Ok(None);
    };
    let from = DriveStart {
        step,
        frame: record.frame,
        estimate: record.pose,
    };
    let drives = drive_all(
        scenario,
        session,
        &record.answers,
        &snapshot.map,
        &from,
        params,
        navigation,
    )?;
    Ok(Some(drives))
}

/// Where a set of drives starts: at teaching step `step`'s frame, the robot believing
/// itself at `estimate`.
pub(super) struct DriveStart {
    pub step: usize,
    pub frame: usize,
    pub estimate: Pose2,
}

/// One drive per test utterance of a name in use at `from.step` to its goal in `goals`
/// on `map`, each from the true pose of `from.frame`, and their scores.
fn drive_all(
    scenario: &Scenario,
    session: &Session,
    goals: &[Option<[f64; 2]>],
    map: &OccupancyMap,
    from: &DriveStart,
    params: &EngineParams,
    navigation: &Navigation,
) -> Result<Drives, ExperimentError> {
    let on = (map, &params.slam);
    let mut driver = Driver::new(
        scenario,
        session,
        on,
        from,
        (navigation.tracking, params.seed),
    )?;
    let mut drives = Vec::new();
    for (q, (truth, goal)) in session.truth.queries.iter().zip(goals).enumerate() {
        // Where a drive for this name ends well: as its answer is right (the PRR rule).
        let Some(rectangles) = name_rectangles(session, from.step, q) else {
            continue;
        };
        let target = Target {
            place: &truth.place,
            rectangles: Some(&rectangles),
            frame: from.frame + (q + 1) * DRIVE_FRAMES,
        };
        drives.push(driver.drive(*goal, &target, &navigation.limits)?);
    }
    let scores = NavScores::of(&drives);
    Ok((drives, scores))
}

/// What a drive is for: the place meant, where arriving counts (`None`: not known, so
/// not scored) and the first frame of its noise streams.
pub(super) struct Target<'t> {
    pub place: &'t str,
    pub rectangles: Option<&'t [[f64; 4]]>,
    pub frame: usize,
}

/// Drives from one start on one map, in one simulator restarted for each drive.
pub(super) struct Driver<'a> {
    scenario: &'a Scenario,
    session: &'a Session,
    map: &'a OccupancyMap,
    free: FreeSpace,
    from: &'a DriveStart,
    slam: SlamParams,
    tracking: (Tracking, u64),
    sim: Sim,
}

impl<'a> Driver<'a> {
    /// Drives from `from` in `session` of `scenario`, on `map` (a learner's, with its
    /// filter's parameters `slam`), the pose kept by `tracking` (with the learner's seed,
    /// for the filter's draws).
    pub fn new(
        scenario: &'a Scenario,
        session: &'a Session,
        (map, slam): (&'a OccupancyMap, &SlamParams),
        from: &'a DriveStart,
        tracking: (Tracking, u64),
    ) -> Result<Self, ExperimentError> {
        let robot = scenario.robot;
        let clearance = robot.radius + robot.margin;
        Ok(Self {
            free: free_space(map, slam.occupied_threshold, clearance),
            sim: Sim::new(scenario.clone()).map_err(|source| sim_error(scenario, source))?,
            scenario,
            session,
            map,
            from,
            slam: *slam,
            tracking,
        })
    }

    /// Drives to `goal` for `target` within `limits`, scored by the true pose.
    pub fn drive(
        &mut self,
        goal: Option<[f64; 2]>,
        target: &Target<'_>,
        limits: &NavLimits,
    ) -> Result<DriveScore, ExperimentError> {
        let (scenario, from) = (self.scenario, self.from);
        let start = self.session.truth.poses[from.frame];
        let odometry = self.session.observations[from.frame].odometry;
        self.sim
            .resume(target.frame, start, odometry, from.step)
            .map_err(|source| sim_error(scenario, source))?;
        let lidar = &scenario.lidar;
        let (map, slam, estimate) = (self.map, self.slam, from.estimate);
        let mut tracker: Box<dyn Tracker + '_> = match self.tracking {
            (Tracking::ScanMatching, _) => {
                Box::new(Localizer::new(map, slam, lidar, estimate, odometry))
            }
            (Tracking::Filter, seed) => Box::new(FilterTracker::new(
                slam,
                lidar,
                (seed, target.frame),
                (map, estimate, odometry),
            )?),
        };
        let drive = drive_to(&mut self.sim, tracker.as_mut(), &self.free, goal, limits);
        let end = self.sim.true_pose();
        let inside = |p: [f64; 2]| {
            let within =
                |r: &[f64; 4]| (r[0]..=r[2]).contains(&p[0]) && (r[1]..=r[3]).contains(&p[1]);
            target.rectangles.is_some_and(|rs| rs.iter().any(within))
        };
        let truth_free = &scenario.phase_at(from.step).terrain.free;
        let shortest = target
            .rectangles
            .and_then(|_| geodesic_distance(truth_free, [start.x, start.y], &inside));
        Ok(DriveScore {
            place: target.place.to_string(),
            outcome: drive.outcome,
            goal: drive.goal,
            end: [end.x, end.y],
            path: drawn(&drive.poses),
            success: inside([end.x, end.y]),
            length: drive.length(),
            shortest,
            bumps: drive.bumps,
            stops: drive.stops,
            seconds: drive.seconds,
        })
    }
}

fn sim_error(scenario: &Scenario, source: crate::sim::SimError) -> ExperimentError {
    ExperimentError::Sim {
        scenario: scenario.source.path().to_path_buf(),
        source,
    }
}

/// Every fifth pose of `poses` and the last, as points: a drive's path to draw.
fn drawn(poses: &[Pose2]) -> Vec<[f64; 2]> {
    let mut points: Vec<[f64; 2]> = poses.iter().step_by(5).map(|p| [p.x, p.y]).collect();
    if poses.len() % 5 != 1 {
        points.extend(poses.last().map(|p| [p.x, p.y]));
    }
    points
}
