//! Python bindings for rprkin: the `rprkin._rprkin` extension module.
//!
//! A thin layer over `rprkin-kin` (and the rendering and MCAP recording of the
//! `rprkin` library): inputs are copied into owned Rust values, heavy work
//! runs with the GIL released, and every `KinError` becomes a Python exception
//! that subclasses `ValueError`. All parameters are in SI units.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn};
use pyo3::PyClassInitializer;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rprkin_kin::nalgebra::{Isometry3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion};
use rprkin_kin::{
    Arm, Arm4, Arm4Dimensions, DhConvention, DhParams, IkTarget, JointKind, JointLimits, KinError,
    Kinematics, NumericIkOptions, Profile, Rpr, RprDimensions, SerialChain, Timing, Trajectory,
};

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

/// The one mapping from the core error enum to Python exceptions.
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

fn app_err(py: Python<'_>, e: rprkin::AppError) -> PyErr {
    match e {
        rprkin::AppError::Kin(k) => kin_err(py, k),
        rprkin::AppError::Render(
            rprkin_render::RenderError::InvalidScene { .. }
            | rprkin_render::RenderError::InvalidSize { .. },
        ) => PyValueError::new_err(e.to_string()),
        other => RenderError::new_err(other.to_string()),
    }
}

type Input<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A 1-D input of length `n`, copied.
fn vec1(x: &Input<'_>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = x.as_array();
    if a.shape() != [n] {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape ({n},), got {}",
            shape_str(a.shape())
        )));
    }
    Ok(a.iter().copied().collect())
}

/// A 2-D input with `cols` columns, copied row-major; returns the rows.
fn mat2(x: &Input<'_>, cols: usize, what: &str) -> PyResult<(Vec<f64>, usize)> {
    let a = x.as_array();
    if a.ndim() != 2 || a.shape()[1] != cols {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (N, {cols}), got {}",
            shape_str(a.shape())
        )));
    }
    let flat = match a.as_slice() {
        Some(s) => s.to_vec(),
        None => a.iter().copied().collect(),
    };
    Ok((flat, a.shape()[0]))
}

/// Rows per parallel task of the batch calls.
const BATCH_CHUNK: usize = 4096;

/// Applies `f` to every `in_cols`-wide row of `input`, writing `out_cols`
/// values per row, on all cores. On failure returns the first failing row
/// (by index) and its error.
fn batch<F>(
    input: &[f64],
    in_cols: usize,
    out_cols: usize,
    f: F,
) -> Result<Vec<f64>, (usize, KinError)>
where
    F: Fn(&[f64], &mut [f64]) -> Result<(), KinError> + Sync,
{
    use rayon::prelude::*;
    let rows = input.len() / in_cols.max(1);
    let mut out = vec![0.0; rows * out_cols];
    let run = |(k, (src, dst)): (usize, (&[f64], &mut [f64]))| -> Result<(), (usize, KinError)> {
        for (r, (q, o)) in src
            .chunks_exact(in_cols)
            .zip(dst.chunks_exact_mut(out_cols))
            .enumerate()
        {
            f(q, o).map_err(|e| (k * BATCH_CHUNK + r, e))?;
        }
        Ok(())
    };
    let errors: Vec<(usize, KinError)> = input
        .par_chunks(BATCH_CHUNK * in_cols)
        .zip(out.par_chunks_mut(BATCH_CHUNK * out_cols))
        .enumerate()
        .filter_map(|job| run(job).err())
        .collect();
    match errors.into_iter().min_by_key(|(row, _)| *row) {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

fn pose_array(iso: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = iso.to_homogeneous();
    let mut out = [[0.0; 4]; 4];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = m[(r, c)];
        }
    }
    out
}

fn limits_arg(limits: Option<&Input<'_>>, n: usize) -> PyResult<Option<Vec<JointLimits>>> {
    let Some(l) = limits else { return Ok(None) };
    let (flat, rows) = mat2(l, 2, "limits")?;
    if rows != n {
        return Err(PyValueError::new_err(format!(
            "limits must have shape ({n}, 2), got ({rows}, 2)"
        )));
    }
    Ok(Some(
        flat.chunks(2)
            .map(|c| JointLimits {
                lower: c[0],
                upper: c[1],
            })
            .collect(),
    ))
}

/// The methods every arm has. Not created directly: use `Rpr`, `Arm4` or `SerialChain`.
#[pyclass(subclass, frozen, module = "rprkin._rprkin", name = "_Arm")]
struct PyArm {
    arm: Arm,
    /// URDF text for recordings: exported, or the text the chain was loaded from.
    urdf: Option<String>,
}

impl PyArm {
    fn q(&self, q: &Input<'_>) -> PyResult<Vec<f64>> {
        vec1(q, self.arm.dof(), "q")
    }
}

#[pymethods]
impl PyArm {
    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// Joint names in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.arm.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Joint limits, a (dof, 2) array of [lower, upper] in rad or m (±inf for continuous joints).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<f64> = self
            .arm
            .joints()
            .iter()
            .flat_map(|j| [j.limits.lower, j.limits.upper])
            .collect();
        Array2::from_shape_vec((self.arm.dof(), 2), rows)
            .unwrap_or_else(|_| Array2::zeros((0, 2)))
            .into_pyarray(py)
    }

    /// Joint kinds in chain order: "revolute", "continuous" or "prismatic".
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.arm
            .joints()
            .iter()
            .map(|j| j.kind.urdf_name())
            .collect()
    }

    /// Names of the frames of `fk_frames`, base first, tool last.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.arm.link_names().to_vec()
    }

    /// Tool point (3,) in metres.
    fn fk<'py>(&self, py: Python<'py>, q: Input<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(&q)?;
        let p = self.arm.fk(&q).map_err(|e| kin_err(py, e))?;
        Ok(PyArray1::from_slice(py, &[p.x, p.y, p.z]))
    }

    /// Tool pose, a (4, 4) homogeneous transform.
    fn fk_pose<'py>(&self, py: Python<'py>, q: Input<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q)?;
        let t = self.arm.fk_pose(&q).map_err(|e| kin_err(py, e))?;
        Ok(Array2::from_shape_vec((4, 4), pose_array(&t).concat())
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    /// Every link frame, a (k, 4, 4) array (see `link_names`).
    fn fk_frames<'py>(
        &self,
        py: Python<'py>,
        q: Input<'py>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.q(&q)?;
        let frames = self.arm.fk_frames(&q).map_err(|e| kin_err(py, e))?;
        let flat: Vec<f64> = frames.iter().flat_map(|f| pose_array(f).concat()).collect();
        Ok(Array3::from_shape_vec((frames.len(), 4, 4), flat)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    /// Tool points of a batch: Q of shape (N, dof) gives (N, 3). Every row is validated; runs without the GIL, on all cores.
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        qs: Input<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let (flat, rows) = mat2(&qs, n, "Q")?;
        let arm = &self.arm;
        let out = py.detach(|| {
            batch(&flat, n, 3, |q, out| {
                rprkin_kin::validate_joints(arm.joints(), q)?;
                let p = match arm {
                    Arm::Rpr(r) => r.tool_point(&[q[0], q[1], q[2]]),
                    Arm::Arm4(a) => a.tool_point(&[q[0], q[1], q[2], q[3]]),
                    Arm::Chain(c) => c.fk_point_unchecked(q),
                };
                out.copy_from_slice(&[p.x, p.y, p.z]);
                Ok(())
            })
        });
        let out = out.map_err(|(row, e)| {
            let err = kin_err(py, e);
            PyErr::from_type(err.get_type(py), format!("row {row}: {}", err.value(py)))
        })?;
        Ok(Array2::from_shape_vec((rows, 3), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    /// Geometric Jacobian (6, dof): rows 0-2 linear velocity, 3-5 angular velocity, base frame.
    fn jacobian<'py>(&self, py: Python<'py>, q: Input<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q)?;
        let j = self.arm.jacobian(&q).map_err(|e| kin_err(py, e))?;
        let n = self.arm.dof();
        let mut out = Array2::zeros((6, n));
        for r in 0..6 {
            for c in 0..n {
                out[(r, c)] = j[(r, c)];
            }
        }
        Ok(out.into_pyarray(py))
    }

    /// Returns None, or raises (JointLimitError, KinematicsError) naming the joint, value and bound.
    fn validate(&self, py: Python<'_>, q: Input<'_>) -> PyResult<()> {
        let q = self.q(&q)?;
        self.arm.validate(&q).map_err(|e| kin_err(py, e))
    }

    /// URDF text of the arm.
    fn to_urdf(&self) -> PyResult<String> {
        self.urdf.clone().ok_or_else(|| {
            KinematicsError::new_err("this chain was built from a DH table and has no URDF")
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "<rprkin {} arm, {} joints: {}>",
            self.arm.name(),
            self.arm.dof(),
            self.joint_names().join(", ")
        )
    }
}

fn point3(x: &Input<'_>, what: &str) -> PyResult<Point3<f64>> {
    let v = vec1(x, 3, what)?;
    Ok(Point3::new(v[0], v[1], v[2]))
}

fn solutions_list<'py, const N: usize>(
    py: Python<'py>,
    s: &[[f64; N]],
) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, s.iter().map(|q| PyArray1::from_slice(py, q)))
}

/// `ik_batch` for a closed-form arm: (Q, ok) with NaN rows where ok is False.
fn ik_batch_impl<'py>(
    py: Python<'py>,
    arm: &Arm,
    points: Input<'py>,
    pitches: Option<Input<'py>>,
    current: Option<Input<'py>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let n = arm.dof();
    let (flat, rows) = mat2(&points, 3, "points")?;
    let pitch = match pitches {
        Some(p) => Some(vec1(&p, rows, "pitches")?),
        None if arm.takes_pitch() => {
            return Err(PyValueError::new_err(
                "the four-joint arm's ik_batch needs pitches of shape (N,)",
            ));
        }
        None => None,
    };
    let current = match current {
        Some(c) => vec1(&c, n, "current")?,
        None => arm.mid_configuration(),
    };
    arm.validate(&current).map_err(|e| kin_err(py, e))?;
    // Each row: the solution nearest `current`, or NaN; a failed row is not an error here.
    let (q, ok) = py.detach(|| {
        use rayon::prelude::*;
        let indices: Vec<usize> = (0..rows).collect();
        let mut q = vec![f64::NAN; rows * n];
        let mut ok = vec![false; rows];
        q.par_chunks_mut(BATCH_CHUNK * n)
            .zip(ok.par_chunks_mut(BATCH_CHUNK))
            .zip(indices.par_chunks(BATCH_CHUNK))
            .for_each(|((qc, okc), idx)| {
                let mut s3 = rprkin_kin::IkSolutions::<3>::default();
                let mut s4 = rprkin_kin::IkSolutions::<4>::default();
                for ((out, flag), &k) in qc.chunks_exact_mut(n).zip(okc.iter_mut()).zip(idx) {
                    let p = &flat[3 * k..3 * k + 3];
                    let target = Point3::new(p[0], p[1], p[2]);
                    let found: Option<Vec<f64>> = match arm {
                        Arm::Rpr(r) => r
                            .ik_all_into(&target, current[0], &mut s3)
                            .ok()
                            .and_then(|()| s3.nearest(&[current[0], current[1], current[2]]))
                            .map(|s| s.to_vec()),
                        Arm::Arm4(a) => a
                            .ik_all_into(
                                &target,
                                pitch.as_ref().map_or(0.0, |v| v[k]),
                                current[0],
                                &mut s4,
                            )
                            .ok()
                            .and_then(|()| {
                                s4.nearest(&[current[0], current[1], current[2], current[3]])
                            })
                            .map(|s| s.to_vec()),
                        Arm::Chain(_) => arm.ik_point(&target, None, &current).ok(),
                    };
                    if let Some(s) = found {
                        out.copy_from_slice(&s);
                        *flag = true;
                    }
                }
            });
        (q, ok)
    });
    let q = Array2::from_shape_vec((rows, n), q)
        .map_err(|e| PyValueError::new_err(e.to_string()))?
        .into_pyarray(py);
    let ok = Array1::from_vec(ok).into_pyarray(py);
    PyTuple::new(py, [q.into_any(), ok.into_any()])
}

/// The RPR arm: theta_a (rad) about z, s_a (m) along the rotated x axis at height l1, theta_b (rad) about the slider's +y.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "Rpr")]
struct PyRpr;

impl PyRpr {
    fn rpr<'a>(slf: &'a Bound<'_, Self>) -> PyResult<&'a Rpr> {
        match &slf.as_super().get().arm {
            Arm::Rpr(r) => Ok(r),
            _ => Err(KinematicsError::new_err("not an RPR arm")),
        }
    }
}

#[pymethods]
impl PyRpr {
    #[new]
    #[pyo3(signature = (l1=1.5, l2=0.5, s_max=2.5, limits=None))]
    fn new(
        py: Python<'_>,
        l1: f64,
        l2: f64,
        s_max: f64,
        limits: Option<Input<'_>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let mut arm = Rpr::new(RprDimensions { l1, l2, s_max }).map_err(|e| kin_err(py, e))?;
        if let Some(l) = limits_arg(limits.as_ref(), 3)? {
            arm = arm
                .with_limits([l[0], l[1], l[2]])
                .map_err(|e| kin_err(py, e))?;
        }
        Ok(PyClassInitializer::from(PyArm {
            urdf: Some(arm.to_urdf()),
            arm: Arm::Rpr(arm),
        })
        .add_subclass(PyRpr))
    }

    /// Every in-limit joint vector that puts C at `point` (metres): a list of (3,) arrays, empty when unreachable.
    fn ik_all<'py>(slf: &Bound<'py, Self>, point: Input<'py>) -> PyResult<Bound<'py, PyList>> {
        let py = slf.py();
        let p = point3(&point, "point")?;
        let all = Self::rpr(slf)?.ik_all(&p).map_err(|e| kin_err(py, e))?;
        solutions_list(py, &all.solutions)
    }

    /// The solution nearest `current` (default: the middle of the limits), or raises UnreachableError.
    #[pyo3(signature = (point, current=None))]
    fn ik<'py>(
        slf: &Bound<'py, Self>,
        point: Input<'py>,
        current: Option<Input<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let py = slf.py();
        let arm = Self::rpr(slf)?;
        let p = point3(&point, "point")?;
        let c = match current {
            Some(c) => vec1(&c, 3, "current")?,
            None => arm.mid_configuration(),
        };
        let sol = arm
            .ik(&p, &[c[0], c[1], c[2]])
            .map_err(|e| kin_err(py, e))?;
        Ok(PyArray1::from_slice(py, &sol.q))
    }

    /// IK of a batch of points (N, 3): returns (Q (N, 3), ok (N,)), NaN rows where ok is False. Runs without the GIL.
    #[pyo3(signature = (points, current=None))]
    fn ik_batch<'py>(
        slf: &Bound<'py, Self>,
        points: Input<'py>,
        current: Option<Input<'py>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        ik_batch_impl(slf.py(), &slf.as_super().get().arm, points, None, current)
    }
}

/// The four-joint arm: t1 about z (axis at x = -l1), t2..t4 pitch joints (positive raises), radians.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "Arm4")]
struct PyArm4;

impl PyArm4 {
    fn arm4<'a>(slf: &'a Bound<'_, Self>) -> PyResult<&'a Arm4> {
        match &slf.as_super().get().arm {
            Arm::Arm4(a) => Ok(a),
            _ => Err(KinematicsError::new_err("not a four-joint arm")),
        }
    }
}

#[pymethods]
impl PyArm4 {
    #[new]
    #[pyo3(signature = (d1=0.15, l1=0.05, l2=0.20, l3=0.30, l4=0.0621, limits=None))]
    fn new(
        py: Python<'_>,
        d1: f64,
        l1: f64,
        l2: f64,
        l3: f64,
        l4: f64,
        limits: Option<Input<'_>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let mut arm =
            Arm4::new(Arm4Dimensions { d1, l1, l2, l3, l4 }).map_err(|e| kin_err(py, e))?;
        if let Some(l) = limits_arg(limits.as_ref(), 4)? {
            arm = arm
                .with_limits([l[0], l[1], l[2], l[3]])
                .map_err(|e| kin_err(py, e))?;
        }
        Ok(PyClassInitializer::from(PyArm {
            urdf: Some(arm.to_urdf()),
            arm: Arm::Arm4(arm),
        })
        .add_subclass(PyArm4))
    }

    /// Every in-limit joint vector for tool point `point` (m) and pitch t2+t3+t4 (rad).
    fn ik_all<'py>(
        slf: &Bound<'py, Self>,
        point: Input<'py>,
        pitch: f64,
    ) -> PyResult<Bound<'py, PyList>> {
        let py = slf.py();
        let p = point3(&point, "point")?;
        let all = Self::arm4(slf)?
            .ik_all(&p, pitch)
            .map_err(|e| kin_err(py, e))?;
        solutions_list(py, &all.solutions)
    }

    /// The solution nearest `current` (default: the middle of the limits), or raises UnreachableError.
    #[pyo3(signature = (point, pitch, current=None))]
    fn ik<'py>(
        slf: &Bound<'py, Self>,
        point: Input<'py>,
        pitch: f64,
        current: Option<Input<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let py = slf.py();
        let arm = Self::arm4(slf)?;
        let p = point3(&point, "point")?;
        let c = match current {
            Some(c) => vec1(&c, 4, "current")?,
            None => arm.mid_configuration(),
        };
        let sol = arm
            .ik(&p, pitch, &[c[0], c[1], c[2], c[3]])
            .map_err(|e| kin_err(py, e))?;
        Ok(PyArray1::from_slice(py, &sol.q))
    }

    /// IK of a batch: points (N, 3) and pitches (N,) give (Q (N, 4), ok (N,)). Runs without the GIL.
    #[pyo3(signature = (points, pitches, current=None))]
    fn ik_batch<'py>(
        slf: &Bound<'py, Self>,
        points: Input<'py>,
        pitches: Input<'py>,
        current: Option<Input<'py>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        ik_batch_impl(
            slf.py(),
            &slf.as_super().get().arm,
            points,
            Some(pitches),
            current,
        )
    }
}

/// Any serial arm, from URDF or a DH table, with numeric IK.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "SerialChain")]
struct PySerialChain;

fn dh_row(row: &Bound<'_, PyAny>, k: usize) -> PyResult<DhParams> {
    let bad = |m: String| KinematicsError::new_err(format!("DH row {k}: {m}"));
    if let Ok(d) = row.cast::<PyDict>() {
        let get = |key: &str, default: Option<f64>| -> PyResult<f64> {
            match d.get_item(key)? {
                Some(v) => v.extract::<f64>(),
                None => default.ok_or_else(|| bad(format!("missing \"{key}\""))),
            }
        };
        let kind = match d.get_item("kind")? {
            Some(v) => v.extract::<String>()?,
            None => "revolute".into(),
        };
        let kind = match kind.as_str() {
            "revolute" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                return Err(bad(format!(
                    "kind \"{other}\" must be \"revolute\" or \"prismatic\""
                )));
            }
        };
        let name = match d.get_item("name")? {
            Some(v) => v.extract::<String>()?,
            None => format!("joint{}", k + 1),
        };
        return Ok(DhParams {
            name,
            kind,
            a: get("a", None)?,
            alpha: get("alpha", None)?,
            d: get("d", None)?,
            theta: get("theta", Some(0.0))?,
            limits: JointLimits {
                lower: get("lower", Some(-std::f64::consts::PI))?,
                upper: get("upper", Some(std::f64::consts::PI))?,
            },
        });
    }
    let v: Vec<f64> = row.extract().map_err(|_| {
        bad("must be a dict or a sequence (a, alpha, d, theta[, lower, upper])".into())
    })?;
    let (lower, upper) = match v.len() {
        4 => (-std::f64::consts::PI, std::f64::consts::PI),
        6 => (v[4], v[5]),
        n => {
            return Err(bad(format!(
                "has {n} numbers, expected 4 (a, alpha, d, theta) or 6 (plus lower, upper)"
            )));
        }
    };
    Ok(DhParams::revolute(
        &format!("joint{}", k + 1),
        v[0],
        v[1],
        v[2],
        v[3],
        JointLimits { lower, upper },
    ))
}

#[pymethods]
impl PySerialChain {
    /// A chain from a URDF file path or URDF text, root link to `tip` (default: the only leaf).
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, tip=None))]
    fn from_urdf(
        py: Python<'_>,
        path_or_xml: String,
        tip: Option<String>,
    ) -> PyResult<Py<PySerialChain>> {
        let (chain, text) = if path_or_xml.trim_start().starts_with('<') {
            (
                SerialChain::from_urdf_str(&path_or_xml, tip.as_deref()),
                path_or_xml.clone(),
            )
        } else {
            let text = std::fs::read_to_string(&path_or_xml).unwrap_or_default();
            (
                SerialChain::from_urdf_file(&path_or_xml, tip.as_deref()),
                text,
            )
        };
        let chain = chain.map_err(|e| kin_err(py, e))?;
        Py::new(
            py,
            PyClassInitializer::from(PyArm {
                arm: Arm::Chain(chain),
                urdf: Some(text),
            })
            .add_subclass(PySerialChain),
        )
    }

    /// A chain from DH rows: dicts {a, alpha, d, theta=0, lower=-pi, upper=pi, kind="revolute", name} or
    /// sequences (a, alpha, d, theta[, lower, upper]); metres and radians. `modified` selects Craig's convention.
    #[staticmethod]
    #[pyo3(signature = (rows, modified=false))]
    fn from_dh(
        py: Python<'_>,
        rows: &Bound<'_, PyAny>,
        modified: bool,
    ) -> PyResult<Py<PySerialChain>> {
        let rows: Vec<DhParams> = rows
            .try_iter()?
            .enumerate()
            .map(|(k, r)| dh_row(&r?, k))
            .collect::<PyResult<_>>()?;
        let conv = if modified {
            DhConvention::Modified
        } else {
            DhConvention::Standard
        };
        let chain = SerialChain::from_dh(&rows, conv).map_err(|e| kin_err(py, e))?;
        Py::new(
            py,
            PyClassInitializer::from(PyArm {
                arm: Arm::Chain(chain),
                urdf: None,
            })
            .add_subclass(PySerialChain),
        )
    }

    /// Numeric IK for a (3,) point or a (4, 4) pose, from `seed` (default: mid-limits) with random restarts.
    /// Returns the (dof,) solution, inside the limits, or raises NotConvergedError (with best_q). Runs without the GIL.
    #[pyo3(signature = (target, *, seed=None, position_only=false, position_tolerance=1e-9, orientation_tolerance=1e-9, max_iterations=20, max_attempts=100, rng_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        slf: &Bound<'py, Self>,
        target: Input<'py>,
        seed: Option<Input<'py>>,
        position_only: bool,
        position_tolerance: f64,
        orientation_tolerance: f64,
        max_iterations: usize,
        max_attempts: usize,
        rng_seed: u64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let py = slf.py();
        let Arm::Chain(chain) = &slf.as_super().get().arm else {
            return Err(KinematicsError::new_err("not a serial chain"));
        };
        let a = target.as_array();
        let goal = match a.shape() {
            [3] => IkTarget::Position(Point3::new(a[[0]], a[[1]], a[[2]])),
            [4, 4] => {
                let m = Matrix4::from_fn(|r, c| a[[r, c]]);
                let rot = Rotation3::from_matrix_eps(
                    &m.fixed_view::<3, 3>(0, 0).into_owned(),
                    1e-12,
                    100,
                    Rotation3::identity(),
                );
                let t = Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
                let pose = Isometry3::from_parts(t, UnitQuaternion::from_rotation_matrix(&rot));
                if position_only {
                    IkTarget::Position(Point3::from(t.vector))
                } else {
                    IkTarget::Pose(pose)
                }
            }
            s => {
                return Err(PyValueError::new_err(format!(
                    "target must have shape (3,) or (4, 4), got {}",
                    shape_str(s)
                )));
            }
        };
        let seed = seed.map(|s| vec1(&s, chain.dof(), "seed")).transpose()?;
        let opts = NumericIkOptions {
            position_tolerance,
            orientation_tolerance,
            max_iterations,
            max_attempts,
            rng_seed,
            ..NumericIkOptions::default()
        };
        let sol = py
            .detach(|| chain.ik(&goal, seed.as_deref(), &opts))
            .map_err(|e| kin_err(py, e))?;
        Ok(PyArray1::from_slice(py, &sol.q))
    }
}

/// Samples of a motion: `t` (N,) seconds, `q` (N, dof), `points` (N, 3) metres.
#[pyclass(frozen, module = "rprkin._rprkin", name = "Trajectory")]
struct PyTrajectory {
    traj: Trajectory,
    points: Vec<[f64; 3]>,
}

#[pymethods]
impl PyTrajectory {
    /// Sample times, seconds.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.traj.t)
    }

    /// Joint vectors, (N, dof).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.traj.q).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Tool points, (N, 3).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.points.iter().map(|p| p.to_vec()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    fn __len__(&self) -> usize {
        self.traj.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<rprkin Trajectory: {} samples over {:.3} s>",
            self.traj.len(),
            self.traj.t.last().copied().unwrap_or(0.0)
        )
    }
}

fn timing(frames: Option<usize>, duration: Option<f64>, fps: f64) -> PyResult<Timing> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(KinematicsError::new_err(format!(
            "fps = {fps} must be a finite number > 0 frames/s"
        )));
    }
    Ok(match (frames, duration) {
        (Some(n), Some(d)) => Timing {
            samples: n,
            duration: d,
        },
        (Some(n), None) => Timing {
            samples: n,
            duration: (n.max(2) - 1) as f64 / fps,
        },
        (None, Some(d)) => Timing {
            samples: if d.is_finite() && d > 0.0 {
                (d * fps).round() as usize + 1
            } else {
                0
            },
            duration: d,
        },
        (None, None) => Timing {
            samples: 60,
            duration: 59.0 / fps,
        },
    })
}

fn profile(name: &str, vmax: Option<Vec<f64>>, amax: Option<Vec<f64>>) -> PyResult<Profile> {
    Ok(match name {
        "linear" => Profile::Linear,
        "cubic" => Profile::Cubic,
        "quintic" => Profile::Quintic,
        "trapezoidal" => Profile::Trapezoidal {
            max_velocity: vmax.ok_or_else(|| {
                KinematicsError::new_err(
                    "profile \"trapezoidal\" needs max_velocity (one per joint)",
                )
            })?,
            max_acceleration: amax.ok_or_else(|| {
                KinematicsError::new_err(
                    "profile \"trapezoidal\" needs max_acceleration (one per joint)",
                )
            })?,
        },
        other => {
            return Err(KinematicsError::new_err(format!(
                "profile \"{other}\" must be one of linear, cubic, quintic, trapezoidal"
            )));
        }
    })
}

fn wrap_traj(arm: &Arm, traj: Trajectory) -> PyTrajectory {
    let points = traj.q.iter().map(|q| {
        let p = arm.fk_point_unchecked(q);
        [p.x, p.y, p.z]
    });
    PyTrajectory {
        points: points.collect(),
        traj,
    }
}

/// Joint-space motion from q0 to q1 (SI units) with a time profile; both ends and every sample validated.
#[pyfunction]
#[pyo3(signature = (arm, q0, q1, *, frames=None, duration=None, fps=30.0, profile="quintic", max_velocity=None, max_acceleration=None))]
#[allow(clippy::too_many_arguments)]
fn joint_trajectory(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    q0: Input<'_>,
    q1: Input<'_>,
    frames: Option<usize>,
    duration: Option<f64>,
    fps: f64,
    profile: &str,
    max_velocity: Option<Vec<f64>>,
    max_acceleration: Option<Vec<f64>>,
) -> PyResult<PyTrajectory> {
    let a = &arm.get().arm;
    let (q0, q1) = (vec1(&q0, a.dof(), "q0")?, vec1(&q1, a.dof(), "q1")?);
    let prof = self::profile(profile, max_velocity, max_acceleration)?;
    let timing = timing(frames, duration, fps)?;
    let traj = py
        .detach(|| rprkin_kin::joint_trajectory(a, &q0, &q1, &prof, timing))
        .map_err(|e| kin_err(py, e))?;
    Ok(wrap_traj(a, traj))
}

/// Straight-line motion of the tool point from p0 to p1 (m), IK at every sample on one branch
/// (pitch = (start, end) radians for the four-joint arm). Raises naming the first bad sample.
#[pyfunction]
#[pyo3(signature = (arm, p0, p1, *, pitch=None, current=None, frames=None, duration=None, fps=30.0, profile="quintic"))]
#[allow(clippy::too_many_arguments)]
fn cartesian_trajectory(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    p0: Input<'_>,
    p1: Input<'_>,
    pitch: Option<(f64, f64)>,
    current: Option<Input<'_>>,
    frames: Option<usize>,
    duration: Option<f64>,
    fps: f64,
    profile: &str,
) -> PyResult<PyTrajectory> {
    let a = &arm.get().arm;
    let (p0, p1) = (point3(&p0, "p0")?, point3(&p1, "p1")?);
    let current = match current {
        Some(c) => vec1(&c, a.dof(), "current")?,
        None => a.mid_configuration(),
    };
    let prof = self::profile(profile, None, None)?;
    let timing = timing(frames, duration, fps)?;
    let traj = py
        .detach(|| -> Result<Trajectory, KinError> {
            let q0 = a.ik_point(&p0, pitch.map(|p| p.0), &current)?;
            rprkin_kin::cartesian_trajectory(a, &p0, &p1, pitch, &q0, &prof, timing)
        })
        .map_err(|e| kin_err(py, e))?;
    Ok(wrap_traj(a, traj))
}

/// Renders a trajectory into out_dir/frames/frame_0000.png … (and out_dir/NAME.gif) at `size` (default
/// (640, 480)) pixels; returns the paths written.
#[pyfunction]
#[pyo3(signature = (arm, trajectory, out_dir, *, size=None, gif=true, fps=30.0))]
fn render(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: &Bound<'_, PyTrajectory>,
    out_dir: std::path::PathBuf,
    size: Option<(u32, u32)>,
    gif: bool,
    fps: f64,
) -> PyResult<Vec<String>> {
    let size = size.unwrap_or((640, 480));
    let a = arm.get().arm.clone();
    let traj = trajectory.get().traj.clone();
    let out = py
        .detach(|| -> Result<Vec<String>, rprkin::AppError> {
            let (w, h) = size;
            let mut renderer = rprkin_render::Renderer::new(rprkin_render::RenderOptions {
                width: w,
                height: h,
                ..Default::default()
            })?;
            let view = rprkin::scene::View::for_arm(&a);
            let n = traj.len();
            let scenes = traj
                .q
                .iter()
                .enumerate()
                .map(|(k, q)| {
                    rprkin::scene::arm_scene(&a, q, &view, Some(rprkin::app::overlay(&a, k, n, q)))
                })
                .collect::<Result<Vec<_>, _>>()?;
            std::fs::create_dir_all(&out_dir).map_err(|e| rprkin::AppError::Io {
                path: out_dir.clone(),
                source: e,
            })?;
            let name: String = a
                .name()
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let opts = rprkin_render::SequenceOptions {
                gif: gif.then(|| out_dir.join(format!("{name}.gif"))),
                fps,
                ..rprkin_render::SequenceOptions::new(out_dir.join("frames"))
            };
            let written = renderer.render_sequence(
                &scenes,
                &view.camera(f64::from(w) / f64::from(h)),
                &opts,
                |_| {},
            )?;
            Ok(written
                .frames
                .iter()
                .chain(written.gif.iter())
                .map(|p| p.display().to_string())
                .collect())
        })
        .map_err(|e| app_err(py, e))?;
    Ok(out)
}

/// Writes a Foxglove-ready MCAP recording of the trajectory to `path`.
#[pyfunction]
fn record_mcap(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: &Bound<'_, PyTrajectory>,
    path: std::path::PathBuf,
) -> PyResult<()> {
    let a = arm.get();
    let urdf = a.urdf.clone().unwrap_or_default();
    let traj = &trajectory.get().traj;
    rprkin_kin::validate_trajectory(&a.arm, traj).map_err(|e| kin_err(py, e))?;
    let params = std::collections::BTreeMap::from([
        ("arm".to_owned(), a.arm.name().to_owned()),
        ("samples".to_owned(), traj.len().to_string()),
    ]);
    py.detach(|| rprkin::record::write_mcap(&path, &a.arm, &urdf, traj, &params))
        .map_err(|e| app_err(py, e))
}

/// The extension module.
#[pymodule]
fn _rprkin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyArm>()?;
    m.add_class::<PyRpr>()?;
    m.add_class::<PyArm4>()?;
    m.add_class::<PySerialChain>()?;
    m.add_class::<PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(joint_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(record_mcap, m)?)?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("JointLimitError", py.get_type::<JointLimitError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("NotConvergedError", py.get_type::<NotConvergedError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("RenderError", py.get_type::<RenderError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
