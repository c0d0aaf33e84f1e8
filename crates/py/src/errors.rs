//! The Python exceptions and the bindings' one error type: `?` turns a
//! `KinError` or an `AppError` into the matching exception.

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rprkin_app::AppError;
use rprkin_kin::KinError;

create_exception!(
    _rprkin,
    KinematicsError,
    PyValueError,
    "Invalid kinematic input: a bad joint vector, target, model or option."
);
create_exception!(
    _rprkin,
    JointLimitError,
    KinematicsError,
    "A joint value outside its limits."
);
create_exception!(
    _rprkin,
    UnreachableError,
    KinematicsError,
    "A target the arm cannot reach (attribute `distance`, metres, when outside the workspace)."
);
create_exception!(
    _rprkin,
    NotConvergedError,
    KinematicsError,
    "Numeric IK did not converge (attributes `best_q`, `position_error`, `orientation_error`)."
);
create_exception!(
    _rprkin,
    UrdfError,
    KinematicsError,
    "A URDF that cannot be read or is not a supported serial chain."
);
create_exception!(
    _rprkin,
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
            Error::App(a) if a.is_input_error() => KinematicsError::new_err(a.to_string()),
            Error::App(a) => RenderError::new_err(a.to_string()),
            Error::Input(m) => KinematicsError::new_err(m),
            Error::Py(p) => p,
        }
    }
}

/// The one mapping from the core error enum to Python exceptions, with their data as attributes.
fn kin_err(py: Python<'_>, e: KinError) -> PyErr {
    let msg = e.to_string();
    let inner = match &e {
        KinError::Trajectory { source, .. } => source.as_ref(),
        other => other,
    };
    let err = match inner {
        KinError::JointLimit { .. } => JointLimitError::new_err(msg),
        KinError::Unreachable { distance, .. } => {
            let err = UnreachableError::new_err(msg);
            let _ = err.value(py).setattr("distance", *distance);
            err
        }
        KinError::UnreachableInLimits { .. } => {
            let err = UnreachableError::new_err(msg);
            let _ = err.value(py).setattr("distance", py.None());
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
    if let KinError::Trajectory { index, time, .. } = &e {
        let _ = err.value(py).setattr("sample", *index);
        let _ = err.value(py).setattr("time", *time);
    }
    err
}

/// The error of row `row` of a batch: the same exception, its message prefixed with the row.
pub(crate) fn row_error(row: usize, e: KinError) -> PyErr {
    Python::attach(|py| {
        let err = kin_err(py, e);
        PyErr::from_type(err.get_type(py), format!("row {row}: {}", err.value(py)))
    })
}

/// Adds the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("JointLimitError", py.get_type::<JointLimitError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("NotConvergedError", py.get_type::<NotConvergedError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("RenderError", py.get_type::<RenderError>())?;
    Ok(())
}
