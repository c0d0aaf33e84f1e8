//! `rprkin.serve`: the application library's live Foxglove server, started
//! from Python without blocking; the handle stops it.

use std::path::PathBuf;

use pyo3::prelude::*;
use rprkin_app::live::{LiveOptions, LiveServer, MoveSettings};
use rprkin_app::{AppError, PathKind};

use crate::arms::PyArm;
use crate::convert::{Count, Input, vec1};
use crate::errors::{Error, Result};
use crate::trajectory::{PyTrajectory, profile, timing};

/// A running live server (from `serve`): `port`, `url`, `stop()`; a context manager.
#[pyclass(name = "LiveServer", module = "rprkin")]
pub(crate) struct PyLiveServer {
    server: Option<LiveServer>,
    port: u16,
    url: String,
}

#[pymethods]
impl PyLiveServer {
    /// The port it listens on (the one picked for port=0).
    #[getter]
    fn port(&self) -> u16 {
        self.port
    }

    /// ws://HOST:PORT, what Foxglove's "Open connection" takes.
    #[getter]
    fn url(&self) -> &str {
        &self.url
    }

    /// Whether it still serves (False after stop()).
    #[getter]
    fn running(&self) -> bool {
        self.server.is_some()
    }

    /// Stops the server and commits the recording; returns its path (or None). Stopping twice does nothing.
    fn stop(&mut self, py: Python<'_>) -> Result<Option<String>> {
        match self.server.take() {
            Some(s) => {
                let path = py.detach(|| s.stop())?;
                Ok(path.map(|p| p.display().to_string()))
            }
            None => Ok(None),
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&mut self, py: Python<'_>, _exc: &Bound<'_, pyo3::types::PyTuple>) -> Result<()> {
        self.stop(py).map(|_| ())
    }

    fn __repr__(&self) -> String {
        match self.server {
            Some(_) => format!("LiveServer({})", self.url),
            None => format!("LiveServer({}, stopped)", self.url),
        }
    }
}

/// Streams `arm` live to Foxglove over WebSocket (foxglove.sdk.v1) and returns at once with the
/// running server. `trajectory` plays on a loop at real time; without it the arm holds `start`
/// (default: every joint at 0, clamped into its limits). Clients steer it with the parameters
/// joint.<name> (rad or m) and JSON on /tool_target {"x","y","z"[,"pitch"]} (m, rad) and
/// /joint_target {"joints": [...]}; moves are planned on `path` ("joint" or "cartesian") with
/// `profile` over `duration` s or `frames` samples at `fps` samples/s. `record` also writes
/// everything streamed into that MCAP file, committed by stop(). port=0 picks a free port.
#[pyfunction]
#[pyo3(signature = (arm, trajectory=None, *, host="127.0.0.1", port=8765, start=None, fps=30.0, path="joint", profile="quintic", duration=None, frames=None, record=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn serve(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: Option<&Bound<'_, PyTrajectory>>,
    host: &str,
    port: u16,
    start: Option<Input<'_>>,
    fps: f64,
    path: &str,
    profile: &str,
    duration: Option<f64>,
    frames: Option<Count>,
    record: Option<PathBuf>,
) -> Result<PyLiveServer> {
    let a = arm.get();
    let dof = a.robot.model().dof();
    let motion = trajectory.map(|t| t.get().plan.clone());
    let options = LiveOptions {
        host: host.to_owned(),
        port,
        motion,
        start: start.map(|s| vec1(&s, dof, "start")).transpose()?,
        fps,
        moves: MoveSettings {
            path: path.parse::<PathKind>()?,
            profile: self::profile(profile, None, None)?,
            timing: timing(frames, duration, fps),
        },
        record,
    };
    let robot = a.robot.clone();
    let server = py
        .detach(|| LiveServer::start(robot, options))
        .map_err(|e| match e {
            AppError::Io { .. } => Error::Py(pyo3::exceptions::PyOSError::new_err(e.to_string())),
            other => Error::from(other),
        })?;
    Ok(PyLiveServer {
        port: server.port(),
        url: server.url().to_owned(),
        server: Some(server),
    })
}
