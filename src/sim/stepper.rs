//! The stepping simulator: the world advanced one frame at a time under velocity
//! commands, returning what the robot senses. The system under test decides each
//! command; `simulate` is one such decider (the planned tour) with a session writer.

use super::drive::{integrate, Command};
use super::lidar::{exact_scan, noisy_scan};
use super::odometry::noisy_motion;
use super::scenario::Scenario;
use super::scene::Scene;
use super::utterance::{utterance, Occasion};
use super::vision::{prototype, view};
use super::SimError;
use crate::math::Pose2;
use crate::rng::{stream, Channel};
use crate::session::{Observation, Teaching, TruthEvent, UtteranceTruth};

/// A scenario's world, advanced one frame at a time.
///
/// Every frame draws its lidar and odometry noise from its own streams, and every
/// teaching step its image and utterance from theirs, so the frames of a drive are the
/// same whether they are stepped here or simulated at once.
pub struct Sim {
    scenario: Scenario,
    scene: Scene,
    /// The current frame (0 at the start).
    frame: usize,
    /// The robot's true pose.
    pose: Pose2,
    /// Its odometry reading.
    odometry: Pose2,
    /// Index in `scenario.phases` of the layout standing.
    phase: usize,
    /// Scene category names in order of first appearance, and their image prototypes.
    categories: Vec<String>,
    prototypes: Vec<Vec<f64>>,
}

/// Where the robot is at a frame and what its wheels say there: a frame before its scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameState {
    /// The frame.
    pub frame: usize,
    /// The robot's true pose.
    pub pose: Pose2,
    /// Its odometry reading.
    pub odometry: Pose2,
}

/// What one teaching event gives: the learner's part and the ground truth's.
#[derive(Debug, Clone)]
pub struct Taught {
    /// The image features and the lattice (the observation's teaching).
    pub teaching: Teaching,
    /// The place, its name and the true pose.
    pub event: TruthEvent,
    /// What was said.
    pub utterance: UtteranceTruth,
}

impl Sim {
    /// The world of `scenario` with the robot at the start, in the layout of step 1.
    pub fn new(scenario: Scenario) -> Result<Self, SimError> {
        let start = scenario.world.start;
        let mut scene = Scene::new(&scenario.world.obstacles, scenario.robot.radius, start);
        let phase = scenario.phase_index(1);
        scene.set_layout(&scenario.phases[phase].layout);
        let mut categories: Vec<String> = Vec::new();
        for p in &scenario.world.places {
            if !categories.contains(&p.category) {
                categories.push(p.category.clone());
            }
        }
        let prototypes = (0..categories.len())
            .map(|c| prototype(&scenario.vision, scenario.seed, c))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            scenario,
            scene,
            frame: 0,
            pose: start,
            odometry: start,
            phase,
            categories,
            prototypes,
        })
    }

    /// Puts the robot at true pose `pose` with odometry reading `odometry` at frame
    /// `frame`, in the layout of teaching step `step`: where a drive during or after the
    /// session starts. Later frames draw from their own streams as any frame does.
    pub fn resume(
        &mut self,
        frame: usize,
        pose: Pose2,
        odometry: Pose2,
        step: usize,
    ) -> Result<(), SimError> {
        self.enter_step(step);
        if self.scene.disc_collides([pose.x, pose.y]) {
            return Err(SimError::Collision {
                frame,
                x: pose.x,
                y: pose.y,
            });
        }
        self.scene.set_robot_pose(&pose);
        (self.frame, self.pose, self.odometry) = (frame, pose, odometry);
        Ok(())
    }

    /// The scenario simulated.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The current frame.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// Seconds between frames: one frame per lidar scan.
    pub fn frame_period(&self) -> f64 {
        self.scenario.lidar.frame_period()
    }

    /// The robot's true pose: ground truth, for scoring and for a tour that follows its
    /// plan exactly — never part of an observation.
    pub fn true_pose(&self) -> Pose2 {
        self.pose
    }

    /// The current odometry reading (what the robot's wheels say, drift and all).
    pub fn odometry(&self) -> Pose2 {
        self.odometry
    }

    /// What the robot senses at the current frame: its odometry and a lidar scan.
    pub fn observe(&self) -> Observation {
        self.observe_at(&self.state())
    }

    /// The current frame's kinematic state.
    pub fn state(&self) -> FrameState {
        FrameState {
            frame: self.frame,
            pose: self.pose,
            odometry: self.odometry,
        }
    }

    /// What the robot sensed at `state`, a frame of the layout standing now: the same
    /// observation [`Sim::observe`] gave then, since a frame's scan noise comes of its own
    /// stream.
    pub fn observe_at(&self, state: &FrameState) -> Observation {
        let lidar = &self.scenario.lidar;
        let mut rng = stream(self.scenario.seed, Channel::Lidar, state.frame as u64);
        let ranges = noisy_scan(
            &exact_scan(&self.scene, &state.pose, lidar),
            lidar,
            &mut rng,
        );
        Observation {
            frame: state.frame,
            time: state.frame as f64 * self.frame_period(),
            odometry: state.odometry,
            ranges,
            teaching: None,
        }
    }

    /// Sets the layout in which the drive to teaching step `step` happens (the world
    /// changes as that drive begins).
    pub fn enter_step(&mut self, step: usize) {
        let phase = self.scenario.phase_index(step);
        if phase != self.phase {
            self.scene.set_layout(&self.scenario.phases[phase].layout);
            self.phase = phase;
        }
    }

    /// Advances one frame under `command` and returns what the robot senses there. A
    /// pose whose disc overlaps a wall or box is refused (the frame does not advance).
    pub fn step(&mut self, command: Command) -> Result<Observation, SimError> {
        self.advance(command)?;
        Ok(self.observe())
    }

    /// [`Sim::step`] without the scan: the frame's state, to be observed later (frames
    /// observed together, in parallel, by [`Sim::observe_at`]).
    pub fn advance(&mut self, command: Command) -> Result<FrameState, SimError> {
        let next = integrate(&self.pose, command, self.frame_period());
        self.move_to(next)?;
        Ok(self.state())
    }

    /// Advances one frame without moving (a second teaching event at the same spot).
    pub fn stay(&mut self) -> Result<Observation, SimError> {
        self.move_to(self.pose)?;
        Ok(self.observe())
    }

    /// Moves the robot to `next` (refused if its disc overlaps a wall or box) and its
    /// odometry by the noisy motion there: the next frame, not yet observed.
    fn move_to(&mut self, next: Pose2) -> Result<(), SimError> {
        self.scene.set_robot_pose(&next);
        if self.scene.disc_collides([next.x, next.y]) {
            self.scene.set_robot_pose(&self.pose);
            return Err(SimError::Collision {
                frame: self.frame + 1,
                x: next.x,
                y: next.y,
            });
        }
        let delta = self.pose.between(&next);
        let config = &self.scenario.odometry;
        let frame = self.frame as u64 + 1;
        let noisy = noisy_motion(&delta, config, self.scenario.seed, frame);
        self.odometry = self.odometry.compose(&noisy);
        self.pose = next;
        self.frame += 1;
        Ok(())
    }

    /// Teaching step `step` about place `place`, here and now: the image the robot sees
    /// and the utterance it hears, with their ground truth.
    pub fn teach(&self, step: usize, place: usize) -> Result<Taught, SimError> {
        let scenario = &self.scenario;
        let p = &scenario.world.places[place];
        let category = self
            .categories
            .iter()
            .position(|c| *c == p.category)
            .unwrap_or(0);
        let image = view(
            &scenario.vision,
            &self.prototypes[category],
            scenario.seed,
            step,
        )?;
        let (lattice, utterance) = utterance(scenario, place, step, Occasion::Teaching(step))?;
        Ok(Taught {
            teaching: Teaching {
                step,
                image,
                lattice,
            },
            event: TruthEvent {
                step,
                frame: self.frame,
                place: p.id.clone(),
                name: scenario.name_at(place, step).to_string(),
                category: p.category.clone(),
                pose: self.pose,
            },
            utterance,
        })
    }
}
