//! Between the library's types and Python's: errors as [`SpcoslamError`] with the CLI's
//! message, serde values as the dicts `json.loads` makes, poses as numpy rows.

use crate::SpcoslamError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use spcoslam::math::Pose2;

/// `error` as a Python exception whose message is the error and its causes, each after a
/// colon, as the command-line tool prints them.
pub fn refused(error: &dyn std::error::Error) -> PyErr {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        source = cause.source();
    }
    SpcoslamError::new_err(message)
}

/// `value` (anything serde writes) as the Python object its JSON text loads as.
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| refused(&e))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python object (dicts, lists, numbers, strings) as JSON text.
pub fn to_json(value: &Bound<'_, PyAny>) -> PyResult<String> {
    let json = value.py().import("json")?;
    json.call_method1("dumps", (value,))?.extract()
}

/// Poses as an `n × 3` array of `x, y, θ` rows.
pub fn pose_rows<'py>(
    py: Python<'py>,
    poses: impl ExactSizeIterator<Item = Pose2>,
) -> Bound<'py, PyArray2<f64>> {
    let n = poses.len();
    let flat: Vec<f64> = poses.flat_map(|p| [p.x, p.y, p.theta]).collect();
    Array2::from_shape_vec((n, 3), flat)
        .expect("three values per pose")
        .into_pyarray(py)
}

/// The rows of an `n × 3` array (`x, y, θ`) as poses; `what` names the argument in an
/// error.
pub fn poses_of(array: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<Pose2>> {
    let a = array.as_array();
    if a.ncols() != 3 {
        return Err(SpcoslamError::new_err(format!(
            "{what}: {} columns; give x, y, theta per row (n × 3)",
            a.ncols()
        )));
    }
    a.rows()
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            let pose = Pose2::new(r[0], r[1], r[2]);
            if [r[0], r[1], r[2]].iter().all(|v| v.is_finite()) {
                Ok(pose)
            } else {
                Err(SpcoslamError::new_err(format!(
                    "{what}[{k}]: not a finite pose"
                )))
            }
        })
        .collect()
}

/// Checks Ctrl-C from inside work that let go of the interpreter: holds it just long
/// enough to run Python's signal handlers.
pub fn interrupted() -> Option<PyErr> {
    Python::attach(|py| py.check_signals().err())
}
