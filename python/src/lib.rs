//! `spcoslam._native`: the Python bindings of the spcoslam library. Each function parses
//! its arguments, calls the library and converts the result: sessions as numpy arrays,
//! scorecards and models as the dicts their JSON files hold. The package `spcoslam`
//! (`python/spcoslam/__init__.py`) is the documented face of this module.

mod convert;
mod learn;
mod session;
mod sim;

use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    SpcoslamError,
    pyo3::exceptions::PyException,
    "An input spcoslam refuses, with the message the command-line tool prints."
);
pyo3::create_exception!(
    _native,
    Collision,
    SpcoslamError,
    "A move of the stepping simulator that would put the robot's disc into a wall or box: the frame does not advance."
);

/// A size in bytes, or as text with a unit (`"512M"`, `"4G"`).
#[derive(FromPyObject)]
enum Size {
    Bytes(u64),
    Text(String),
}

/// Sets the memory budget of this process: the most a call may hold of what grows with
/// its input (a world's rasters, a session's frames, the SLAM particles' maps), refused
/// beyond with the estimate, as the command line's `--max-memory`.
#[pyfunction]
fn set_max_memory(size: Size) -> PyResult<()> {
    // A number of bytes is read as its text is, so both meet the same rule.
    let text = match size {
        Size::Bytes(b) => b.to_string(),
        Size::Text(t) => t,
    };
    let bytes = spcoslam::config::budget::parse_size(&text).map_err(SpcoslamError::new_err)?;
    spcoslam::config::budget::set_max_memory(bytes);
    Ok(())
}

/// The memory budget in bytes: as set, else half this machine's memory.
#[pyfunction]
fn max_memory() -> u64 {
    spcoslam::config::budget::max_memory()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SpcoslamError", py.get_type::<SpcoslamError>())?;
    m.add("Collision", py.get_type::<Collision>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<session::Session>()?;
    m.add_class::<sim::Sim>()?;
    m.add_function(wrap_pyfunction!(session::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(learn::learn, m)?)?;
    m.add_function(wrap_pyfunction!(learn::truth, m)?)?;
    m.add_function(wrap_pyfunction!(learn::score, m)?)?;
    m.add_function(wrap_pyfunction!(learn::ate, m)?)?;
    m.add_function(wrap_pyfunction!(learn::relations_error, m)?)?;
    m.add_function(wrap_pyfunction!(learn::segment, m)?)?;
    m.add_function(wrap_pyfunction!(set_max_memory, m)?)?;
    m.add_function(wrap_pyfunction!(max_memory, m)?)?;
    Ok(())
}
