//! Python bindings for rprkin: the `rprkin._rprkin` extension module.
//!
//! A thin layer over `rprkin-kin`, `rprkin-render` and `rprkin-app`, split
//! by concern: `arms` (the arm classes), `trajectory`, `live` (the Foxglove server), `outputs`
//! (rendering and recording through the application library), `errors`
//! (the exceptions and the bindings' error type, which `?` converts) and
//! `convert` (array arguments). Inputs are copied into owned Rust values,
//! heavy work runs with the GIL released, and every `KinError` becomes a
//! Python exception that subclasses `ValueError`. All parameters are in SI units.

use pyo3::prelude::*;

mod arms;
mod convert;
mod errors;
mod live;
mod outputs;
mod trajectory;

/// The extension module.
#[pymodule]
fn _rprkin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arms::PyArm>()?;
    m.add_class::<arms::PyRpr>()?;
    m.add_class::<arms::PyArm4>()?;
    m.add_class::<arms::PySerialChain>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(trajectory::joint_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::cartesian_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::gcode_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(outputs::render, m)?)?;
    m.add_function(wrap_pyfunction!(outputs::record_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(outputs::plot_joints, m)?)?;
    m.add_class::<live::PyLiveServer>()?;
    m.add_function(wrap_pyfunction!(live::serve, m)?)?;
    errors::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
