//! `Sim`: the stepping simulator, driven from Python one frame at a time.

use crate::convert::{pose_rows, poses_of, refused, to_python};
use crate::session::{lattice_dict, scenario_of};
use crate::Collision;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spcoslam::experiment::drive_on_path;
use spcoslam::math::Pose2;
use spcoslam::nav::NavLimits;
use spcoslam::session::Observation;
use spcoslam::sim::{self, Command, SimError};
use spcoslam::slam::SlamParams;
use std::path::PathBuf;

/// The world of a scenario, advanced one frame per `step(v, w)`: the robot's odometry
/// and lidar come back; its true pose is kept beside them for scoring.
#[pyclass(module = "spcoslam._native", unsendable)]
pub struct Sim {
    sim: sim::Sim,
    /// Per frame so far, the true pose and the ranges sensed there (what a map is built
    /// from); `None` for the frames a `navigate` drove through, whose scans it used.
    scans: Vec<Option<(Pose2, Vec<f32>)>>,
    /// Teaching events given so far.
    taught: usize,
}

#[pymethods]
impl Sim {
    /// The world of the scenario file `scenario` (the embedded default office if `None`),
    /// with seed `seed` (the scenario's if `None`), the robot at the start.
    #[new]
    #[pyo3(signature = (scenario = None, seed = None))]
    fn new(scenario: Option<PathBuf>, seed: Option<u64>) -> PyResult<Self> {
        let sim = sim::Sim::new(scenario_of(scenario, seed)?).map_err(|e| refused(&e))?;
        let first = sim.observe();
        Ok(Self {
            scans: vec![Some((sim.true_pose(), first.ranges))],
            sim,
            taught: 0,
        })
    }

    /// Advances one frame at forward speed `v` (m/s) and turning rate `w` (rad/s);
    /// returns the observation (`frame`, `time`, `odometry` `[x, y, θ]`, `ranges`).
    /// Raises `Collision` (the frame does not advance) if the robot would touch a wall.
    fn step<'py>(&mut self, py: Python<'py>, v: f64, w: f64) -> PyResult<Bound<'py, PyDict>> {
        if !(v.is_finite() && w.is_finite()) {
            return Err(crate::SpcoslamError::new_err(format!(
                "step: v = {v}, w = {w}: give finite speeds"
            )));
        }
        let command = Command {
            linear: v,
            angular: w,
        };
        let observation = self.sim.step(command).map_err(moved)?;
        self.record(&observation);
        observation_dict(py, &observation)
    }

    /// Advances one frame without moving.
    fn stay<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let observation = self.sim.stay().map_err(moved)?;
        self.record(&observation);
        observation_dict(py, &observation)
    }

    /// A person names place `place` (an index into `places`) here and now: returns the
    /// teaching the learner perceives (`step`, `image`, `lattice`) and, under `truth`,
    /// what really happened (the place, its name, the true pose, what was said).
    fn teach<'py>(&mut self, py: Python<'py>, place: usize) -> PyResult<Bound<'py, PyDict>> {
        let places = self.sim.scenario().world.places.len();
        if place >= places {
            return Err(crate::SpcoslamError::new_err(format!(
                "teach: place {place}: the world has places 0..{places}"
            )));
        }
        let step = self.taught + 1;
        let taught = self.sim.teach(step, place).map_err(|e| refused(&e))?;
        self.taught = step;
        let dict = PyDict::new(py);
        dict.set_item("step", step)?;
        dict.set_item("image", taught.teaching.image.clone().into_pyarray(py))?;
        dict.set_item("lattice", lattice_dict(py, &taught.teaching.lattice)?)?;
        let truth = PyDict::new(py);
        truth.set_item("event", to_python(py, &taught.event)?)?;
        truth.set_item("utterance", to_python(py, &taught.utterance)?)?;
        dict.set_item("truth", truth)?;
        Ok(dict)
    }

    /// Drives to `goal` (`[x, y]`, in the frame of the poses given) on the map made by
    /// the scans of `frames` placed at `poses` (`(n, 3)`: the learner's estimates of
    /// where the robot was), tracked by scan matching from `poses[-1]`, which must be
    /// this frame's estimate. Without `poses`, the true poses of every frame so far make
    /// the map (a learner that does no SLAM). Returns the drive: `outcome`, `goal`,
    /// `path` (true positions), `length`, `bumps`, `stops`, `seconds`.
    #[pyo3(signature = (goal, poses = None, frames = None, seconds = 120.0))]
    fn navigate<'py>(
        &mut self,
        py: Python<'py>,
        goal: [f64; 2],
        poses: Option<PyReadonlyArray2<'py, f64>>,
        frames: Option<Vec<usize>>,
        seconds: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !(goal.iter().all(|g| g.is_finite()) && seconds.is_finite() && seconds > 0.0) {
            return Err(crate::SpcoslamError::new_err(
                "navigate: goal and seconds must be finite, seconds positive",
            ));
        }
        let now = self.sim.frame();
        let (poses, frames): (Vec<Pose2>, Vec<usize>) = match (poses, frames) {
            (None, None) => self
                .scans
                .iter()
                .enumerate()
                .filter_map(|(f, s)| s.as_ref().map(|(pose, _)| (*pose, f)))
                .unzip(),
            (Some(p), Some(f)) => (poses_of(&p, "poses")?, f),
            _ => {
                return Err(crate::SpcoslamError::new_err(
                    "navigate: give both poses and frames, or neither",
                ))
            }
        };
        if poses.len() != frames.len() || frames.last() != Some(&now) {
            return Err(crate::SpcoslamError::new_err(format!(
                "navigate: {} poses for {} frames; the last frame must be the current one ({now})",
                poses.len(),
                frames.len()
            )));
        }
        let mut mapped: Vec<(Pose2, &[f32])> = Vec::with_capacity(frames.len());
        for (k, (pose, &f)) in poses.iter().zip(&frames).enumerate() {
            match self.scans.get(f) {
                Some(Some((_, ranges))) => mapped.push((*pose, ranges.as_slice())),
                Some(None) => {
                    return Err(crate::SpcoslamError::new_err(format!(
                        "navigate: frames[{k}] = {f} was driven by an earlier navigate, whose scans are not kept"
                    )))
                }
                None => {
                    return Err(crate::SpcoslamError::new_err(format!(
                        "navigate: frames[{k}] = {f} has not been simulated (the current frame is {now})"
                    )))
                }
            }
        }
        let limits = NavLimits {
            seconds,
            ..NavLimits::default()
        };
        let estimate = *poses.last().expect("the current frame's pose");
        let slam = SlamParams::default();
        let drive = drive_on_path(&mut self.sim, mapped, estimate, goal, &limits, &slam);
        // The frames driven through are the drive's own; the one it ended at is sensed.
        self.scans.resize(self.sim.frame(), None);
        let end = self.sim.observe();
        self.scans.push(Some((self.sim.true_pose(), end.ranges)));
        let dict = PyDict::new(py);
        dict.set_item("outcome", to_python(py, &drive.outcome)?)?;
        dict.set_item("goal", drive.goal)?;
        dict.set_item("path", pose_rows(py, drive.poses.iter().copied()))?;
        dict.set_item("length", drive.length())?;
        dict.set_item("bumps", drive.bumps)?;
        dict.set_item("stops", drive.stops)?;
        dict.set_item("seconds", drive.seconds)?;
        Ok(dict)
    }

    /// The robot's true pose `[x, y, θ]`: ground truth, for scoring only.
    fn true_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = self.sim.true_pose();
        vec![p.x, p.y, p.theta].into_pyarray(py)
    }

    /// What the robot senses now, without advancing.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        observation_dict(py, &self.sim.observe())
    }

    /// The current frame (0 at the start).
    #[getter]
    fn frame(&self) -> usize {
        self.sim.frame()
    }

    /// Seconds per frame.
    #[getter]
    fn frame_period(&self) -> f64 {
        self.sim.frame_period()
    }

    /// The world's places: `id`, `name`, `category`, `rect` (`min`, `max` corners).
    #[getter]
    fn places<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.sim.scenario().world.places)
    }

    /// The lidar's configuration (`beams`, `fov_deg`, `max_range`, …).
    #[getter]
    fn lidar<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.sim.scenario().lidar)
    }
}

impl Sim {
    fn record(&mut self, o: &Observation) {
        self.scans
            .push(Some((self.sim.true_pose(), o.ranges.clone())));
    }
}

/// A refused move as `Collision`, anything else as `SpcoslamError`.
fn moved(error: SimError) -> PyErr {
    match error {
        SimError::Collision { .. } => Collision::new_err(error.to_string()),
        other => refused(&other),
    }
}

/// One observation as a dict: `frame`, `time`, `odometry` (`[x, y, θ]`), `ranges`
/// (float32), and `teaching` (`step`, `image`, `lattice`) at a teaching event.
pub fn observation_dict<'py>(py: Python<'py>, o: &Observation) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("frame", o.frame)?;
    dict.set_item("time", o.time)?;
    let odometry = vec![o.odometry.x, o.odometry.y, o.odometry.theta];
    dict.set_item("odometry", odometry.into_pyarray(py))?;
    dict.set_item("ranges", o.ranges.clone().into_pyarray(py))?;
    if let Some(t) = &o.teaching {
        let teaching = PyDict::new(py);
        teaching.set_item("step", t.step)?;
        teaching.set_item("image", t.image.clone().into_pyarray(py))?;
        teaching.set_item("lattice", lattice_dict(py, &t.lattice)?)?;
        dict.set_item("teaching", teaching)?;
    }
    Ok(dict)
}
