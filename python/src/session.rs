//! `Session` (a teaching session as numpy arrays) and `simulate`.

use crate::convert::{interrupted, pose_rows, refused, to_python};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use spcoslam::grid::GridGeometry;
use spcoslam::session::{
    self, load_session, write_session, write_session_with_carmen, Observation,
};
use spcoslam::sim::{simulate_streamed, Scenario, SimError};
use spcoslam::speech::{to_fst_text, Lattice, Script};
use std::path::PathBuf;
use std::sync::Arc;

/// Frames between two checks for Ctrl-C in long work.
pub const FRAMES_PER_CHECK: usize = 256;

/// A teaching session: what the learner observes, and the truth beside it.
#[pyclass(module = "spcoslam._native", frozen)]
pub struct Session {
    pub inner: Arc<session::Session>,
}

#[pymethods]
impl Session {
    /// Reads a session directory (as `spcoslam simulate --out DIR` writes it).
    #[staticmethod]
    fn load(py: Python<'_>, dir: PathBuf) -> PyResult<Self> {
        let session = py.detach(|| load_session(&dir)).map_err(|e| refused(&e))?;
        Ok(Self {
            inner: Arc::new(session),
        })
    }

    /// Writes the session directory `dir`, as `spcoslam simulate` does (with `carmen`,
    /// also `session.clf`, as `--carmen` does); a non-empty `dir` is refused unless
    /// `force`. Returns the directory written.
    #[pyo3(signature = (dir, force = false, carmen = false))]
    fn save(&self, py: Python<'_>, dir: PathBuf, force: bool, carmen: bool) -> PyResult<PathBuf> {
        let session = Arc::clone(&self.inner);
        let write = if carmen {
            write_session_with_carmen
        } else {
            write_session
        };
        py.detach(|| write(&session, &dir, force))
            .map_err(|e| refused(&e))
    }

    /// `session.json`: scenario, world, seed, counts and the sensors' configurations.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.meta)
    }

    /// Time of each frame (s), shape `(frames,)`.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let times: Vec<f64> = self.inner.observations.iter().map(|o| o.time).collect();
        times.into_pyarray(py)
    }

    /// The odometry reading of each frame, `(frames, 3)`: x, y, θ.
    #[getter]
    fn odometry<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_rows(py, self.inner.observations.iter().map(|o| o.odometry))
    }

    /// The laser ranges of each frame, `(frames, beams)` float32 (m); ray `k` at angle
    /// `min_angle + k · increment` of `meta["lidar"]`, `max_range` meaning no return.
    #[getter]
    fn scans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let observations = &self.inner.observations;
        let beams = self.inner.meta.lidar.beams;
        if observations.iter().any(|o| o.ranges.len() != beams) {
            return Err(crate::SpcoslamError::new_err(
                "this session holds no scans (learning in the loop keeps none unless asked)",
            ));
        }
        let flat: Vec<f32> = observations
            .iter()
            .flat_map(|o| o.ranges.iter().copied())
            .collect();
        let scans = Array2::from_shape_vec((observations.len(), beams), flat)
            .expect("beams ranges per frame");
        Ok(scans.into_pyarray(py))
    }

    /// The frame of each teaching event, `(events,)`.
    #[getter]
    fn teaching_frames<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let frames: Vec<u64> = self
            .inner
            .observations
            .iter()
            .filter(|o| o.teaching.is_some())
            .map(|o| o.frame as u64)
            .collect();
        frames.into_pyarray(py)
    }

    /// The image-feature histogram of each teaching event, `(events, dimensions)`.
    #[getter]
    fn images<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        let dims = self.inner.meta.vision.dimensions;
        let images: Vec<&Vec<u32>> = self.inner.teachings().map(|t| &t.image).collect();
        let flat: Vec<u32> = images.iter().flat_map(|i| i.iter().copied()).collect();
        Array2::from_shape_vec((images.len(), dims), flat)
            .expect("dimensions counts per image")
            .into_pyarray(py)
    }

    /// The syllable lattice heard at each teaching event (see `lattice_arcs`).
    #[getter]
    fn lattices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let lattices: Vec<&Lattice> = self.inner.teachings().map(|t| &t.lattice).collect();
        lattice_list(py, &lattices)
    }

    /// The place-recognition test utterances ("{name} ni iqte"), as heard.
    #[getter]
    fn queries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let lattices: Vec<&Lattice> = self.inner.queries.iter().collect();
        lattice_list(py, &lattices)
    }

    /// The ground truth: `poses` `(frames, 3)`, `events` (place, name, category, pose per
    /// teaching event), `utterances` and `queries` (what was said), and `map`
    /// (`occupied`, a `(height, width)` bool array whose row 0 is the bottom row,
    /// `origin` of its lower-left corner and `resolution`, m).
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let truth = &self.inner.truth;
        let dict = PyDict::new(py);
        dict.set_item("poses", pose_rows(py, truth.poses.iter().copied()))?;
        dict.set_item("events", to_python(py, &truth.events)?)?;
        dict.set_item("utterances", to_python(py, &truth.utterances)?)?;
        dict.set_item("queries", to_python(py, &truth.queries)?)?;
        let map = grid_dict(py, "occupied", truth.map.geometry, truth.map.cells.clone())?;
        dict.set_item("map", map)?;
        Ok(dict)
    }

    /// The world and scenario files the session was made from, as written.
    #[getter]
    fn sources<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        dict.set_item("world", &self.inner.sources.world)?;
        dict.set_item("scenario", &self.inner.sources.scenario)?;
        Ok(dict)
    }

    fn __len__(&self) -> usize {
        self.inner.observations.len()
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.meta;
        format!(
            "Session(scenario={:?}, seed={}, steps={}, frames={})",
            m.scenario, m.seed, m.steps, m.frames
        )
    }
}

/// Each lattice as a dict: `nodes`, its arcs as arrays `source`, `target` (node ids;
/// start 0, final `nodes − 1`), `syllable` (romaji) and `log_prob` (natural log), and
/// `fst`, the OpenFst text the session's `lattices/*.fst` hold.
fn lattice_list<'py>(py: Python<'py>, lattices: &[&Lattice]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for lattice in lattices {
        list.append(lattice_dict(py, lattice)?)?;
    }
    Ok(list)
}

/// One lattice as [`lattice_list`] describes it.
pub fn lattice_dict<'py>(py: Python<'py>, lattice: &Lattice) -> PyResult<Bound<'py, PyDict>> {
    let arcs = lattice.arcs();
    let dict = PyDict::new(py);
    dict.set_item("nodes", lattice.nodes())?;
    let source: Vec<u64> = arcs.iter().map(|a| a.from as u64).collect();
    let target: Vec<u64> = arcs.iter().map(|a| a.to as u64).collect();
    let log_prob: Vec<f64> = arcs.iter().map(|a| a.log_prob).collect();
    let syllables: Vec<&str> = arcs.iter().map(|a| a.syllable.romaji()).collect();
    dict.set_item("source", source.into_pyarray(py))?;
    dict.set_item("target", target.into_pyarray(py))?;
    dict.set_item("syllable", syllables)?;
    dict.set_item("log_prob", log_prob.into_pyarray(py))?;
    dict.set_item("fst", to_fst_text(lattice, Script::Romaji))?;
    Ok(dict)
}

/// A grid as a dict: its `cells` under `key`, `(height, width)` (row 0 the bottom row),
/// and its `origin` and `resolution`.
pub fn grid_dict<'py, T: numpy::Element>(
    py: Python<'py>,
    key: &str,
    geometry: GridGeometry,
    cells: Vec<T>,
) -> PyResult<Bound<'py, PyDict>> {
    let g = geometry;
    let dict = PyDict::new(py);
    let cells = Array2::from_shape_vec((g.height, g.width), cells).expect("width × height cells");
    dict.set_item(key, cells.into_pyarray(py))?;
    dict.set_item("origin", (g.origin[0], g.origin[1]))?;
    dict.set_item("resolution", g.resolution)?;
    Ok(dict)
}

/// The scenario file `path` (the embedded default if `None`), with seed `seed` if given.
pub fn scenario_of(path: Option<PathBuf>, seed: Option<u64>) -> PyResult<Scenario> {
    let scenario = match path {
        Some(p) => Scenario::load(&p),
        None => Scenario::embedded_default(),
    }
    .map_err(|e| refused(&e))?;
    Ok(match seed {
        Some(s) => scenario.with_seed(s),
        None => scenario,
    })
}

/// Why the simulation in the loop stopped.
enum Stopped {
    Sim(SimError),
    Python(PyErr),
}

impl From<SimError> for Stopped {
    fn from(e: SimError) -> Self {
        Stopped::Sim(e)
    }
}

/// Simulates the scenario file `scenario` (the embedded default office if `None`) with
/// seed `seed` (the scenario's if `None`); `on_frame`, if given, is called with each
/// frame's observation as the robot senses it (a learner in the loop).
#[pyfunction]
#[pyo3(signature = (scenario = None, seed = None, on_frame = None))]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<PathBuf>,
    seed: Option<u64>,
    on_frame: Option<Py<PyAny>>,
) -> PyResult<Session> {
    let scenario = scenario_of(scenario, seed)?;
    let mut sink = |o: &Observation| {
        if let Some(callback) = &on_frame {
            Python::attach(|py| {
                let observation = crate::sim::observation_dict(py, o)?;
                callback.call1(py, (observation,)).map(|_| ())
            })
            .map_err(Stopped::Python)?;
        } else if o.frame % FRAMES_PER_CHECK == 0 {
            if let Some(e) = interrupted() {
                return Err(Stopped::Python(e));
            }
        }
        Ok(())
    };
    let session = py
        .detach(|| simulate_streamed(&scenario, &|_, _, _| {}, true, &mut sink))
        .map_err(|e| match e {
            Stopped::Sim(e) => refused(&e),
            Stopped::Python(e) => e,
        })?;
    Ok(Session {
        inner: Arc::new(session),
    })
}
