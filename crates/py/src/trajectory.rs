//! Trajectories: `Trajectory`, `joint_trajectory`, `cartesian_trajectory`,
//! planned by the application library (one set of timing defaults and checks).

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rprkin_app::{Motion, MotionRequest, PathKind, Plan, TimingRequest, plan};
use rprkin_kin::{Profile, ProfileKind};

use crate::arms::PyArm;
use crate::convert::{Count, Input, point3, vec1};
use crate::errors::{Error, Result};

/// Samples of a motion: `t` (N,) seconds, `q` (N, dof), `points` (N, 3) metres.
#[pyclass(frozen, module = "rprkin._rprkin", name = "Trajectory")]
pub(crate) struct PyTrajectory {
    pub(crate) plan: Plan,
    points: Vec<Vec<f64>>,
}

#[pymethods]
impl PyTrajectory {
    /// A trajectory from your own samples: `t` (N,) seconds, strictly increasing (shifted so the first
    /// is 0), `q` (N, dof) joint vectors in SI units, every one checked against `arm`'s limits; linear
    /// between samples (its profile reads "linear"). `fps` is the rate of pictures and recordings, one
    /// frame a sample (default: the samples' mean rate, within 0.01 to 100); `resample` makes the
    /// frames even.
    #[new]
    #[pyo3(signature = (arm, t, q, *, fps=None))]
    fn new(
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        t: Input<'_>,
        q: Input<'_>,
        fps: Option<f64>,
    ) -> Result<Self> {
        let a = arm.get();
        let dof = a.robot.model().dof();
        let (flat, rows) = crate::convert::mat2(&q, dof, "q")?;
        let t = vec1(&t, rows, "t")?;
        let q: Vec<Vec<f64>> = if dof == 0 {
            vec![Vec::new(); rows]
        } else {
            flat.chunks(dof).map(<[f64]>::to_vec).collect()
        };
        let robot = &a.robot;
        let plan = py.detach(|| rprkin_app::plan_samples(robot, t, q, fps))?;
        Ok(with_points(a, plan))
    }

    /// The same motion at evenly spaced times over its duration, linear between the samples:
    /// `frames` samples, or one every 1/`fps` s (rounded so the last falls on the end; the new
    /// trajectory's fps is the spacing's). With neither, at the trajectory's own fps.
    #[pyo3(signature = (arm, *, frames=None, fps=None))]
    fn resample(
        &self,
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        frames: Option<Count>,
        fps: Option<f64>,
    ) -> Result<PyTrajectory> {
        let a = arm.get();
        let robot = &a.robot;
        let plan = &self.plan;
        let frames = frames.as_ref().map(Count::get);
        let out = py.detach(|| rprkin_app::resample(robot, plan, frames, fps))?;
        Ok(with_points(a, out))
    }

    /// `parts` one after another: each must start where the one before ends (every joint within
    /// 1e-9 rad or m; that repeated sample is kept once) and is shifted in time to follow it.
    #[staticmethod]
    fn concatenate(
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        parts: Vec<Bound<'_, PyTrajectory>>,
    ) -> Result<PyTrajectory> {
        let a = arm.get();
        let robot = &a.robot;
        let plans: Vec<Plan> = parts.iter().map(|p| p.get().plan.clone()).collect();
        let out = py.detach(|| rprkin_app::concatenate(robot, &plans))?;
        Ok(with_points(a, out))
    }

    /// Sample times, seconds.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.plan.trajectory.t)
    }

    /// Joint vectors, (N, dof).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.plan.trajectory.q).map_err(|e| Error::Input(e.to_string()))
    }

    /// Tool points, (N, 3).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.points).map_err(|e| Error::Input(e.to_string()))
    }

    /// Joint velocities (N, dof), rad/s or m/s: central differences of the samples (one-sided at the ends).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.plan.trajectory.velocities())
            .map_err(|e| Error::Input(e.to_string()))
    }

    /// Joint accelerations (N, dof), rad/s² or m/s²: the same differences applied to `qd`.
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.plan.trajectory.accelerations())
            .map_err(|e| Error::Input(e.to_string()))
    }

    fn __len__(&self) -> usize {
        self.plan.trajectory.len()
    }

    /// Pickling (and `copy`): the samples and the request they were planned from.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let p = &slf.get().plan;
        let (from, to, pitch) = match &p.motion {
            Motion::Forward { from, to } => (from.clone(), to.clone(), None),
            Motion::Inverse { from, to, pitch } => (from.to_vec(), to.to_vec(), *pitch),
        };
        let (vmax, amax) = match &p.profile {
            Profile::Trapezoidal {
                max_velocity,
                max_acceleration,
            } => (Some(max_velocity.clone()), Some(max_acceleration.clone())),
            _ => (None, None),
        };
        let state = (
            p.trajectory.t.clone(),
            p.trajectory.q.clone(),
            slf.get().points.clone(),
            (p.motion.mode(), from, to, pitch),
            p.path.name(),
            (p.profile.name(), vmax, amax),
            p.fps,
            p.program_path
                .iter()
                .map(|v| [v.x, v.y, v.z])
                .collect::<Vec<_>>(),
        );
        Ok((
            slf.get_type().getattr("_from_state")?,
            (state,).into_pyobject(py)?,
        ))
    }

    /// Rebuilds a pickled trajectory (see `__reduce__`).
    #[staticmethod]
    fn _from_state(state: TrajectoryState) -> Result<PyTrajectory> {
        let (t, q, points, (mode, from, to, pitch), path, (profile, vmax, amax), fps, program) =
            state;
        let motion = match mode.as_str() {
            "forward" => Motion::Forward { from, to },
            _ => {
                let p3 = |v: &[f64]| -> Result<[f64; 3]> {
                    v.try_into()
                        .map_err(|_| Error::Input("a pickled point needs 3 values".into()))
                };
                Motion::inverse(p3(&from)?, p3(&to)?, pitch)
            }
        };
        Ok(PyTrajectory {
            plan: Plan {
                trajectory: rprkin_kin::Trajectory { t, q },
                motion,
                path: path.parse::<PathKind>()?,
                profile: self::profile(&profile, vmax, amax)?,
                fps,
                program_path: program
                    .iter()
                    .map(|v| rprkin_kin::nalgebra::Point3::from(*v))
                    .collect(),
            },
            points,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "<rprkin Trajectory: {} samples over {:.3} s>",
            self.plan.trajectory.len(),
            self.plan.duration()
        )
    }
}

/// What `Trajectory.__reduce__` hands to `_from_state`.
type TrajectoryState = (
    Vec<f64>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    (String, Vec<f64>, Vec<f64>, Option<(f64, f64)>),
    String,
    (String, Option<Vec<f64>>, Option<Vec<f64>>),
    f64,
    Vec<[f64; 3]>,
);

/// Plans `req` on `arm` without the GIL.
fn planned(py: Python<'_>, arm: &PyArm, req: &MotionRequest) -> Result<PyTrajectory> {
    let robot = &arm.robot;
    let plan = py.detach(|| plan(robot, req))?;
    Ok(with_points(arm, plan))
}

fn with_points(arm: &PyArm, plan: Plan) -> PyTrajectory {
    let robot = &arm.robot;
    let points = plan
        .trajectory
        .points(robot.model())
        .iter()
        .map(|p| vec![p.x, p.y, p.z])
        .collect();
    PyTrajectory { plan, points }
}

/// The tool point following a G-code program: `program` is a path to a file
/// or the program's text (G0/G1/G2/G3, G17–G19, G20/G21, G90/G91, G92, G4, F,
/// M2/M30; see the README). `origin` (m) places the program's zero, `plane`
/// ("xy", "xz", "yz") maps its axes, `pitch` (rad) is held by arms with a
/// tool pitch, arcs are split within `tolerance` (m), G0 runs at
/// `rapid_speed` (m/s). With `max_velocity` (rad/s or m/s a joint) and
/// `max_acceleration` (rad/s² or m/s²) the tool slows down where the joints
/// cannot follow the feed. Every point is solved before the trajectory is
/// returned, at `fps` frames a second.
#[pyfunction]
#[pyo3(signature = (arm, program, *, origin=None, plane="xy", pitch=None, tolerance=0.0001, rapid_speed=0.1, fps=30.0, max_velocity=None, max_acceleration=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gcode_trajectory(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    program: std::path::PathBuf,
    origin: Option<Input<'_>>,
    plane: &str,
    pitch: Option<f64>,
    tolerance: f64,
    rapid_speed: f64,
    fps: f64,
    max_velocity: Option<Vec<f64>>,
    max_acceleration: Option<Vec<f64>>,
) -> Result<PyTrajectory> {
    // The signature's defaults are the library's (literals there, for the stub).
    const _: () = assert!(
        rprkin_app::gcode::DEFAULT_TOLERANCE == 0.0001
            && rprkin_app::gcode::DEFAULT_RAPID_SPEED == 0.1
    );
    let a = arm.get();
    let robot = &a.robot;
    let mut opts = rprkin_app::GcodeOptions::for_robot(robot);
    if let Some(o) = origin {
        opts.origin = point3(&o, "origin")?.into();
    }
    opts.plane = plane.parse()?;
    if let Some(p) = pitch {
        if !robot.model().has_tool_pitch() {
            return Err(Error::Input(format!(
                "arm \"{}\" has no tool pitch: pitch is for the four-joint arm",
                robot.name()
            )));
        }
        opts.pitch = Some(p);
    }
    opts.tolerance = tolerance;
    opts.rapid_speed = rapid_speed;
    opts.fps = fps;
    opts.max_velocity = max_velocity;
    opts.max_acceleration = max_acceleration;
    let text = program.to_string_lossy().into_owned();
    let (src, name) = if !text.contains('\n') && program.is_file() {
        let src = std::fs::read_to_string(&program)
            .map_err(|e| Error::Input(format!("cannot read {text}: {e}")))?;
        (src, text)
    } else {
        (text, "<string>".to_owned())
    };
    let run = py.detach(|| rprkin_app::gcode::follow(robot, &src, &name, &opts))?;
    Ok(with_points(a, run.plan))
}

/// The motion through the via points `rows` ((K, dof)), timed as `joint_trajectory` times a motion.
fn via_points(
    py: Python<'_>,
    arm: &PyArm,
    rows: &Input<'_>,
    req: TimingRequest,
) -> Result<PyTrajectory> {
    let robot = &arm.robot;
    let dof = robot.model().dof();
    let (flat, _) = crate::convert::mat2(rows, dof, "waypoints")?;
    let waypoints: Vec<Vec<f64>> = flat.chunks(dof.max(1)).map(<[f64]>::to_vec).collect();
    let plan = py.detach(|| rprkin_app::plan_via(robot, &waypoints, req))?;
    Ok(with_points(arm, plan))
}

pub(crate) fn timing(frames: Option<Count>, duration: Option<f64>, fps: f64) -> TimingRequest {
    TimingRequest {
        frames: frames.as_ref().map(Count::get),
        duration,
        fps,
    }
}

pub(crate) fn profile(
    name: &str,
    vmax: Option<Vec<f64>>,
    amax: Option<Vec<f64>>,
) -> Result<Profile> {
    Ok(Profile::new(name.parse::<ProfileKind>()?, vmax, amax)?)
}

/// Joint-space motion from q0 to q1 (SI units) with a time profile; both ends and every sample validated.
/// With q1 omitted, q0 is a (K, dof) list of via points (K >= 2): the motion starts and ends at rest and
/// moves through every via point without stopping (quintic Hermite segments, velocity and acceleration
/// continuous; each via point is a sample); `profile` and the velocity limits do not apply to it.
#[pyfunction]
#[pyo3(signature = (arm, q0, q1=None, *, frames=None, duration=None, fps=30.0, profile="quintic", max_velocity=None, max_acceleration=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn joint_trajectory(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    q0: Input<'_>,
    q1: Option<Input<'_>>,
    frames: Option<Count>,
    duration: Option<f64>,
    fps: f64,
    profile: &str,
    max_velocity: Option<Vec<f64>>,
    max_acceleration: Option<Vec<f64>>,
) -> Result<PyTrajectory> {
    let a = arm.get();
    let dof = a.robot.model().dof();
    let Some(q1) = q1 else {
        if profile != "quintic" || max_velocity.is_some() || max_acceleration.is_some() {
            return Err(Error::Input(
                "a motion through via points has its own blend: leave profile, max_velocity and max_acceleration out".into(),
            ));
        }
        return via_points(py, a, &q0, timing(frames, duration, fps));
    };
    let req = MotionRequest {
        motion: Motion::Forward {
            from: vec1(&q0, dof, "q0")?,
            to: vec1(&q1, dof, "q1")?,
        },
        path: PathKind::Joint,
        profile: self::profile(profile, max_velocity, max_acceleration)?,
        timing: timing(frames, duration, fps),
        seed: None,
    };
    planned(py, a, &req)
}

/// Straight-line motion of the tool point from p0 to p1 (m), IK at every sample on one branch
/// (pitch = (start, end) radians for the four-joint arm). With (4, 4) poses p0 and p1 (a SerialChain),
/// the tool pose: the position on the line and the orientation by slerp, numeric IK at every sample,
/// each reached continuously from the one before. Raises naming the first bad sample.
#[pyfunction]
#[pyo3(signature = (arm, p0, p1, *, pitch=None, current=None, frames=None, duration=None, fps=30.0, profile="quintic"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn cartesian_trajectory(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    p0: Input<'_>,
    p1: Input<'_>,
    pitch: Option<(f64, f64)>,
    current: Option<Input<'_>>,
    frames: Option<Count>,
    duration: Option<f64>,
    fps: f64,
    profile: &str,
) -> Result<PyTrajectory> {
    let a = arm.get();
    let dof = a.robot.model().dof();
    let seed = current.map(|c| vec1(&c, dof, "current")).transpose()?;
    if p0.as_array().shape() == [4, 4] || p1.as_array().shape() == [4, 4] {
        if pitch.is_some() {
            return Err(Error::Input(
                "a pose path takes its orientation from the poses: leave pitch out".into(),
            ));
        }
        let (t0, t1) = (
            crate::arms::rigid(&p0, "p0")?,
            crate::arms::rigid(&p1, "p1")?,
        );
        let profile = self::profile(profile, None, None)?;
        let timing = timing(frames, duration, fps);
        let robot = &a.robot;
        let plan = py.detach(|| {
            rprkin_app::plan_pose(robot, (&t0, &t1), seed.as_deref(), &profile, timing)
        })?;
        return Ok(with_points(a, plan));
    }
    let (p0, p1) = (point3(&p0, "p0")?, point3(&p1, "p1")?);
    let req = MotionRequest {
        motion: Motion::inverse(p0.into(), p1.into(), pitch),
        path: PathKind::Cartesian,
        profile: self::profile(profile, None, None)?,
        timing: timing(frames, duration, fps),
        seed,
    };
    planned(py, a, &req)
}
