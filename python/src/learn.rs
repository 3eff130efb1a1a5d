//! `learn`, `truth`, `score`, `ate`, `relations_error`: the learners and the scoring.

use crate::convert::{interrupted, poses_of, refused, to_json, to_python};
use crate::session::Session;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spcoslam::engine::{learn_watched, EngineError, EngineParams, Learned, Method};
use spcoslam::eval::ate::ate_rmse;
use spcoslam::eval::labels::{parse_labels, score_labels};
use spcoslam::eval::relations::{parse_relations, score_matched, DEFAULT_TOLERANCE};
use spcoslam::experiment::{labels_of, model_file, truth_card, Scored};
use spcoslam::io::map_server;
use spcoslam::slam::map_server_grid;
use spcoslam::slam::SlamParams;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::Mutex;

/// Why learning stopped.
enum Stopped {
    Engine(EngineError),
    Python(PyErr),
}

/// Learns `session` with `method` (`A`, `A-paper`, `B`, `C`, `D`, `A-no-images`,
/// `A-no-lm-update`, `A+`) and `particles` particles, the learner's streams seeded by
/// `seed` (the session's if `None`), the SLAM filter's parameters read from the TOML
/// file `slam_params` if given (as `--slam-params`: any field of `SlamParams`, e.g.
/// `params/no-loop-closure.toml`; `particles` overrides its `particles`), and scores it as
/// `spcoslam learn` does. Returns a
/// dict: `scorecard`, `steps` (per teaching step), `model` (as `model.json`), `labels`
/// (as `labels.json`), `path` (`(n, 4)`: time, x, y, θ of the max-weight particle at
/// the filter updates) and `map` (its occupancy grid, map_server values: 0 free, 100
/// occupied, −1 unknown; row 0 the bottom row).
#[pyfunction]
#[pyo3(signature = (session, method = "A", particles = 30, seed = None, slam_params = None))]
pub fn learn<'py>(
    py: Python<'py>,
    session: &Session,
    method: &str,
    particles: usize,
    seed: Option<u64>,
    slam_params: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let method: Method = method.parse().map_err(|e| refused(&e))?;
    let session = Arc::clone(&session.inner);
    let mut params = EngineParams::with_seed(seed.unwrap_or(session.meta.seed));
    params.slam = SlamParams::read_or_default(slam_params.as_deref()).map_err(|e| refused(&e))?;
    params.slam.particles = particles;
    params.validate().map_err(|e| refused(&e))?;
    if method.online() && session.observations.iter().any(|o| o.ranges.is_empty()) {
        return Err(crate::SpcoslamError::new_err(
            "this session holds no scans: an online method needs them",
        ));
    }
    let learned = py
        .detach(|| learned(&session, method, &params))
        .map_err(|e| match e {
            Stopped::Engine(e) => refused(&e),
            Stopped::Python(e) => e,
        })?;
    let scored = py.detach(|| spcoslam::experiment::score(&session, learned, &params));
    result_dict(py, &session, method, &params, &scored)
}

/// What `method` learns from `session`, Ctrl-C checked at each progress report (every
/// 256 frames online, every 64 scans of the batch method's SLAM).
fn learned(
    session: &spcoslam::session::Session,
    method: Method,
    params: &EngineParams,
) -> Result<Learned, Stopped> {
    let watch = Interruptible::default();
    let progress = |_: usize, _: usize| {
        use spcoslam::experiment::Observer;
        if watch.stopped() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let result = learn_watched(session, method, params, &progress, &|_| {});
    match watch.take() {
        Some(e) => Err(Stopped::Python(e)),
        None => result.map_err(Stopped::Engine),
    }
}

/// The dict [`learn`] returns.
fn result_dict<'py>(
    py: Python<'py>,
    session: &spcoslam::session::Session,
    method: Method,
    params: &EngineParams,
    scored: &Scored,
) -> PyResult<Bound<'py, PyDict>> {
    let learned = &scored.learned;
    let best = &learned.learners[learned.best];
    let dict = PyDict::new(py);
    dict.set_item("scorecard", to_python(py, &scored.card)?)?;
    dict.set_item("steps", to_python(py, &scored.steps)?)?;
    let model = model_file(learned, method, params);
    dict.set_item("model", to_python(py, &model)?)?;
    dict.set_item("labels", to_python(py, &labels_of(best, &scored.card))?)?;
    let path: Vec<f64> = learned
        .path
        .iter()
        .flat_map(|&(f, p)| [session.observations[f].time, p.x, p.y, p.theta])
        .collect();
    let path = Array2::from_shape_vec((learned.path.len(), 4), path).expect("four values per pose");
    dict.set_item("path", path.into_pyarray(py))?;
    let grid = map_server_grid(&learned.map, params.slam.occupied_threshold);
    let occupancy: Vec<i8> = grid.cells.iter().map(|&v| occupancy_value(v)).collect();
    let map = crate::session::grid_dict(py, "occupancy", grid.geometry, occupancy)?;
    dict.set_item("map", map)?;
    Ok(dict)
}

/// A map_server (PGM) value as an OccupancyGrid one: 100 occupied, 0 free, −1 unknown.
fn occupancy_value(pgm: u8) -> i8 {
    match pgm {
        map_server::OCCUPIED => 100,
        map_server::FREE => 0,
        _ => -1,
    }
}

/// The `truth` row of the scorecard: the model fitted to the session's ground truth,
/// scored as the learners are (what the model itself can reach on this session).
#[pyfunction]
#[pyo3(signature = (session, seed = None))]
pub fn truth<'py>(
    py: Python<'py>,
    session: &Session,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let session = Arc::clone(&session.inner);
    let params = EngineParams::with_seed(seed.unwrap_or(session.meta.seed));
    let card = py
        .detach(|| truth_card(&session, &params))
        .map_err(|e| refused(&e))?;
    to_python(py, &card)
}

/// Scores a learner's labels of `session` as `spcoslam eval labels` does: `labels` is
/// the labels file's content (a dict: `format_version` 1, `events` with `concept`,
/// `position` and optionally `words`; optionally `names` and `answers`) or the path of
/// such a file.
#[pyfunction]
pub fn score<'py>(
    py: Python<'py>,
    session: &Session,
    labels: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (path, text) = match labels.extract::<PathBuf>() {
        Ok(path) => {
            let text = spcoslam::io::read_text(&path).map_err(|e| refused(&e))?;
            (path, text)
        }
        Err(_) => (PathBuf::from("<labels>"), to_json(labels)?),
    };
    let labels = parse_labels(&path, &text, &session.inner).map_err(|e| refused(&e))?;
    let scores = score_labels(&session.inner, &labels);
    to_python(py, &scores)
}

/// The absolute trajectory error: the RMSE (m) of `estimate`'s positions against
/// `truth`'s (both `(n, 3)`: x, y, θ, pose for pose) after the rigid SE(2) alignment
/// without scale that fits them best.
#[pyfunction]
pub fn ate(estimate: PyReadonlyArray2<'_, f64>, truth: PyReadonlyArray2<'_, f64>) -> PyResult<f64> {
    let (estimate, truth) = (poses_of(&estimate, "estimate")?, poses_of(&truth, "truth")?);
    if estimate.len() != truth.len() || estimate.is_empty() {
        return Err(crate::SpcoslamError::new_err(format!(
            "ate: {} estimated poses against {} true ones: give as many, at least one",
            estimate.len(),
            truth.len()
        )));
    }
    Ok(ate_rmse(&estimate, &truth))
}

/// Kümmerle et al.'s relation error of `trajectory` (`(n, 4)`: time, x, y, θ) against the
/// relations file `relations` (e.g. `mit-csail.relations`), as `spcoslam eval relations`
/// computes it: a dict of `relations`, `unmatched`, `translation_mean`/`_sd` (m),
/// `rotation_mean`/`_sd` (degrees), `translation_median`/`_max` (m) and the worst
/// relation's times `worst_t1`, `worst_t2`.
#[pyfunction]
pub fn relations_error<'py>(
    py: Python<'py>,
    trajectory: PyReadonlyArray2<'py, f64>,
    relations: PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = trajectory.as_array();
    if rows.ncols() != 4 {
        return Err(crate::SpcoslamError::new_err(format!(
            "trajectory: {} columns; give time, x, y, theta per row (n × 4)",
            rows.ncols()
        )));
    }
    let poses: Vec<(f64, spcoslam::math::Pose2)> = rows
        .rows()
        .into_iter()
        .map(|r| (r[0], spcoslam::math::Pose2::new(r[1], r[2], r[3])))
        .collect();
    let text = spcoslam::io::read_text(&relations).map_err(|e| refused(&e))?;
    let list = parse_relations(&relations, &text).map_err(|e| refused(&e))?;
    let scores = score_matched(&poses, "trajectory", &list, &relations, DEFAULT_TOLERANCE)
        .map_err(|e| refused(&e))?;
    to_python(py, &scores)
}

/// Segments a recognizer's lattices online as `spcoslam segment --lattices DIR` does:
/// the `*.fst` files of `lattices` in name order, `encoding` (`"utf-8"`, `"shift-jis"`,
/// `"euc-jp"`; detected if `None`), `weights` `"cost"` or `"loglik"`, the most probable
/// of `chains` chains seeded by `seed`. Returns a dict: `files`, `encodings`, `words` (per
/// utterance, romaji), `lexicon` (`(word, count)`, most frequent first), `log_joints`.
#[pyfunction]
#[pyo3(signature = (lattices, encoding = None, weights = "cost", chains = spcoslam::lexicon::SEARCH_CHAINS, seed = 1))]
pub fn segment<'py>(
    py: Python<'py>,
    lattices: PathBuf,
    encoding: Option<&str>,
    weights: &str,
    chains: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let bad = |e: String| crate::SpcoslamError::new_err(e);
    let format = spcoslam::speech::LatticeFormat {
        encoding: encoding.map(str::parse).transpose().map_err(bad)?,
        weights: weights.parse().map_err(bad)?,
    };
    let params = spcoslam::experiment::SegmentSessionParams {
        options: spcoslam::lexicon::OnlineOptions::session_search(),
        chains,
        seed,
        no_lm_update: false,
    };
    let watch = Interruptible::default();
    let segmented = py
        .detach(|| spcoslam::experiment::segment_lattices(&lattices, &format, &params, &watch))
        .map_err(|e| watch.take().unwrap_or_else(|| refused(&e)))?;
    let dict = PyDict::new(py);
    let files: Vec<&PathBuf> = segmented.files.iter().map(|(p, _)| p).collect();
    let encodings: Vec<String> = segmented.files.iter().map(|(_, e)| e.to_string()).collect();
    let words: Vec<Vec<String>> = (0..files.len()).map(|t| segmented.words(t)).collect();
    dict.set_item("files", files)?;
    dict.set_item("encodings", encodings)?;
    dict.set_item("words", words)?;
    dict.set_item("lexicon", segmented.lexicon())?;
    dict.set_item("log_joints", segmented.log_joints.clone())?;
    Ok(dict)
}

/// An observer that stops the experiment when Python has a signal pending (Ctrl-C), and
/// keeps the exception to raise.
#[derive(Default)]
struct Interruptible {
    error: Mutex<Option<PyErr>>,
}

impl Interruptible {
    /// The exception that stopped the experiment, if one did.
    fn take(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }
}

impl spcoslam::experiment::Observer for Interruptible {
    fn stopped(&self) -> bool {
        match interrupted() {
            Some(e) => {
                if let Ok(mut slot) = self.error.lock() {
                    *slot = Some(e);
                }
                true
            }
            None => false,
        }
    }
}
