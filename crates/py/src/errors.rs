//! The Python exceptions and the bindings' one error type: `?` turns a
//! `KinError` or an `AppError` into the matching exception.

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rprkin_app::AppError;
use rprkin_kin::KinError;

create_exception!(
    rprkin,
    KinematicsError,
    PyValueError,
    "Invalid kinematic input: a bad joint vector, target, model or option."
);
create_exception!(
    rprkin,
    JointLimitError,
    KinematicsError,
    "A joint value outside its limits (attributes `joint`, `index`, `value`, `lower`, `upper`, `unit`)."
);
create_exception!(
    rprkin,
    UnreachableError,
    KinematicsError,
    "A target the arm cannot reach: `target` and `distance` (metres outside the workspace; None when only the limits stand in the way, then `joint`, `index`, `value`, `lower`, `upper`, `unit` name the limit the nearest branch breaks)."
);
create_exception!(
    rprkin,
    NotConvergedError,
    KinematicsError,
    "Numeric IK did not converge (attributes `best_q`, `position_error`, `orientation_error`)."
);
create_exception!(
    rprkin,
    UrdfError,
    KinematicsError,
    "A URDF that cannot be read or is not a supported serial chain."
);
create_exception!(
    rprkin,
    RenderError,
    PyRuntimeError,
    "Rendering or writing outputs failed."
);

/// Everything a binding function can fail with; converts into a Python exception.
#[derive(Debug)]
pub(crate) enum Error {
    /// The kinematics core refused the input.
    Kin(KinError),
    /// The application library failed.
    App(AppError),
    /// An argument of the wrong shape or kind (a `KinematicsError`).
    Input(String),
    /// A Python exception already made.
    Py(PyErr),
    /// An allocation of this many bytes failed (a `MemoryError`).
    Memory(usize),
}

/// Result alias for the bindings.
pub(crate) type Result<T> = std::result::Result<T, Error>;

impl From<KinError> for Error {
    fn from(e: KinError) -> Self {
        Error::Kin(e)
    }
}

impl From<AppError> for Error {
    fn from(e: AppError) -> Self {
        match e {
            AppError::Kin(k) => Error::Kin(k),
            other => Error::App(other),
        }
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Kin(k) => Python::attach(|py| kin_err(py, k)),
            Error::App(AppError::Gcode {
                ref file,
                line,
                column,
                ref block,
                ..
            }) => {
                let err = KinematicsError::new_err(e_text(&e));
                Python::attach(|py| {
                    let v = err.value(py);
                    let _ = v.setattr("file", file.as_str());
                    let _ = v.setattr("line", line);
                    let _ = v.setattr("column", column);
                    let _ = v.setattr("block", block.as_str());
                });
                err
            }
            Error::App(a) if a.is_input_error() => KinematicsError::new_err(a.to_string()),
            Error::App(a) if a.is_out_of_memory() => {
                pyo3::exceptions::PyMemoryError::new_err(a.to_string())
            }
            Error::App(a) => RenderError::new_err(a.to_string()),
            Error::Input(m) => KinematicsError::new_err(m),
            Error::Py(p) => p,
            Error::Memory(bytes) => pyo3::exceptions::PyMemoryError::new_err(format!(
                "cannot allocate {bytes} bytes for the result"
            )),
        }
    }
}

fn e_text(e: &Error) -> String {
    match e {
        Error::App(a) => a.to_string(),
        _ => String::new(),
    }
}

/// Sets the joint-limit attributes (`joint`, `index`, `value`, `lower`, `upper`, `unit`).
fn set_limit(err: &PyErr, py: Python<'_>, v: &rprkin_kin::LimitViolation<'_>) {
    let e = err.value(py);
    let _ = e.setattr("joint", v.joint);
    let _ = e.setattr("index", v.index);
    let _ = e.setattr("value", v.value);
    let _ = e.setattr("lower", v.lower);
    let _ = e.setattr("upper", v.upper);
    let _ = e.setattr("unit", v.unit.to_string());
}

/// The one mapping from the core error enum to Python exceptions, with their
/// data as attributes (`sample`, `time` and `row` on every one, None where
/// they do not apply).
fn kin_err(py: Python<'_>, e: KinError) -> PyErr {
    let msg = e.to_string();
    let inner = match &e {
        KinError::Trajectory { source, .. } => source.as_ref(),
        other => other,
    };
    let err = match inner {
        KinError::JointLimit { .. } => JointLimitError::new_err(msg),
        KinError::Unreachable {
            distance, target, ..
        } => {
            let err = UnreachableError::new_err(msg);
            let _ = err.value(py).setattr("distance", *distance);
            let _ = err
                .value(py)
                .setattr("target", (target[0], target[1], target[2]));
            err
        }
        KinError::UnreachableInLimits {
            target, distance, ..
        } => {
            let err = UnreachableError::new_err(msg);
            let _ = err.value(py).setattr("distance", *distance);
            let _ = err
                .value(py)
                .setattr("target", (target[0], target[1], target[2]));
            err
        }
        KinError::NotConverged {
            best_q,
            position_error,
            orientation_error,
            ..
        } => {
            let err = NotConvergedError::new_err(msg);
            let v = err.value(py);
            let _ = v.setattr("best_q", PyArray1::from_slice(py, best_q));
            let _ = v.setattr("position_error", *position_error);
            let _ = v.setattr("orientation_error", *orientation_error);
            err
        }
        KinError::Urdf { .. } | KinError::UnsupportedJoint { .. } => UrdfError::new_err(msg),
        _ => KinematicsError::new_err(msg),
    };
    if let Some(limit) = inner.limit_violation() {
        set_limit(&err, py, &limit);
    }
    let v = err.value(py);
    let _ = v.setattr("row", py.None());
    match &e {
        KinError::Trajectory { index, time, .. } => {
            let _ = v.setattr("sample", *index);
            let _ = v.setattr("time", *time);
        }
        _ => {
            let _ = v.setattr("sample", py.None());
            let _ = v.setattr("time", py.None());
        }
    }
    err
}

/// The error of row `row` of a batch: the same exception and attributes,
/// its message prefixed with the row, and `row` set.
pub(crate) fn row_error(row: usize, e: KinError) -> PyErr {
    Python::attach(|py| {
        let err = kin_err(py, e);
        let v = err.value(py);
        let msg = format!("row {row}: {v}");
        let _ = v.setattr("args", (msg,));
        let _ = v.setattr("row", row);
        err
    })
}

/// Adds the exception classes to the module, with class-level defaults for
/// the attributes an instance carries (so that every attribute the stub names exists).
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let base = py.get_type::<KinematicsError>();
    for name in ["sample", "time", "row"] {
        base.setattr(name, py.None())?;
    }
    for cls in [
        py.get_type::<JointLimitError>(),
        py.get_type::<UnreachableError>(),
    ] {
        cls.setattr("joint", "")?;
        cls.setattr("index", 0)?;
        for name in ["value", "lower", "upper"] {
            cls.setattr(name, f64::NAN)?;
        }
        cls.setattr("unit", "")?;
    }
    let unreachable = py.get_type::<UnreachableError>();
    unreachable.setattr("target", (f64::NAN, f64::NAN, f64::NAN))?;
    unreachable.setattr("distance", py.None())?;
    let not_converged = py.get_type::<NotConvergedError>();
    not_converged.setattr("best_q", PyArray1::<f64>::zeros(py, 0, false))?;
    not_converged.setattr("position_error", f64::NAN)?;
    not_converged.setattr("orientation_error", f64::NAN)?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("JointLimitError", py.get_type::<JointLimitError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("NotConvergedError", py.get_type::<NotConvergedError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("RenderError", py.get_type::<RenderError>())?;
    Ok(())
}
