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
    Ok(())
}
