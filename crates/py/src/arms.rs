//! The arm classes: `_Arm` (what every arm has), `Rpr`, `Arm4` and `SerialChain`.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::PyClassInitializer;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rprkin_app::{PackagePaths, Robot};
use rprkin_kin::nalgebra::{Isometry3, Matrix4, Point3};
use rprkin_kin::{
    Arm4, Arm4Dimensions, DhConvention, DhParams, IkTarget, Joint, JointKind, JointLimits,
    Kinematics, NumericIkOptions, Rpr, RprDimensions, SerialChain,
};

use crate::convert::{
    BatchError, Count, Input, batch, ik_chunks, ik_rows, limits_arg, mat2, point3, pose_rows,
    shape_str, vec1,
};
use crate::errors::{Error, Result, row_error};

fn array2(rows: usize, cols: usize, data: Vec<f64>) -> Result<Array2<f64>> {
    Array2::from_shape_vec((rows, cols), data).map_err(|e| Error::Input(e.to_string()))
}

/// The methods every arm has. Not created directly: use `Rpr`, `Arm4` or `SerialChain`.
#[pyclass(subclass, frozen, module = "rprkin._rprkin", name = "_Arm")]
pub(crate) struct PyArm {
    pub(crate) robot: Robot,
}

impl PyArm {
    fn q(&self, q: &Input<'_>) -> Result<Vec<f64>> {
        vec1(q, self.robot.model().dof(), "q")
    }

    /// The index of the frame `name` in `link_names`, or an error listing them.
    fn frame_index(&self, name: &str) -> Result<usize> {
        let links = self.robot.model().link_names();
        links.iter().position(|l| l == name).ok_or_else(|| {
            Error::Input(format!(
                "frame \"{name}\" is not one of the arm's frames: {}",
                rprkin_kin::name_list(links.iter().map(String::as_str))
            ))
        })
    }
}

#[pymethods]
impl PyArm {
    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.model().dof()
    }

    /// Joint names in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot
            .model()
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Joint limits, a (dof, 2) array of [lower, upper] in rad or m (±inf for continuous joints).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let arm = self.robot.model();
        let rows: Vec<f64> = arm
            .joints()
            .iter()
            .flat_map(|j| [j.limits.lower, j.limits.upper])
            .collect();
        Ok(array2(arm.dof(), 2, rows)?.into_pyarray(py))
    }

    /// Joint kinds in chain order: "revolute", "continuous" or "prismatic".
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.robot
            .model()
            .joints()
            .iter()
            .map(|j| j.kind.urdf_name())
            .collect()
    }

    /// Names of the frames of `fk_frames`, base first, tool last.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.robot.model().link_names().to_vec()
    }

    /// What cannot be drawn or was passed over while loading, one sentence each
    /// (a mesh not found, a visual with a bad number). Reads the mesh files on first use.
    #[getter]
    fn warnings(&self, py: Python<'_>) -> Vec<String> {
        py.detach(|| self.robot.visuals().warnings.clone())
    }

    /// Tool point (3,) in metres.
    fn fk<'py>(&self, py: Python<'py>, q: Input<'py>) -> Result<Bound<'py, PyArray1<f64>>> {
        let p = self.robot.model().fk(&self.q(&q)?)?;
        Ok(PyArray1::from_slice(py, &[p.x, p.y, p.z]))
    }

    /// Tool pose, a (4, 4) homogeneous transform; with `frame`, the pose of that frame of `link_names`.
    #[pyo3(signature = (q, frame=None))]
    fn fk_pose<'py>(
        &self,
        py: Python<'py>,
        q: Input<'py>,
        frame: Option<&str>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let arm = self.robot.model();
        let q = self.q(&q)?;
        let t = match frame {
            None => arm.fk_pose(&q)?,
            Some(name) => {
                let i = self.frame_index(name)?;
                arm.fk_frames(&q)?[i]
            }
        };
        Ok(array2(4, 4, pose_rows(&t))?.into_pyarray(py))
    }

    /// The neutral configuration (dof,): every joint at 0, or at its limit nearest 0.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.robot.model().neutral())
    }

    /// Uniformly random configurations inside the limits (continuous joints over [-pi, pi)):
    /// (dof,), or (n, dof) with `n`. `rng` is a numpy Generator (default: a fresh
    /// `numpy.random.default_rng()`), or an int seed for one.
    #[pyo3(signature = (rng=None, n=None))]
    fn random_configuration<'py>(
        &self,
        py: Python<'py>,
        rng: Option<Bound<'py, PyAny>>,
        n: Option<Count>,
    ) -> Result<Bound<'py, PyAny>> {
        let arm = self.robot.model();
        let (low, high): (Vec<f64>, Vec<f64>) =
            arm.joints().iter().map(Joint::sampling_range).unzip();
        let random = py.import("numpy.random")?;
        let rng = match rng {
            Some(r) if r.hasattr("uniform")? => r,
            Some(seed) => random.call_method1("default_rng", (seed,))?,
            None => random.call_method0("default_rng")?,
        };
        let size: Bound<'py, PyAny> = match n {
            Some(n) => PyTuple::new(py, [n.get(), arm.dof()])?.into_any(),
            None => PyTuple::new(py, [arm.dof()])?.into_any(),
        };
        let kwargs = PyDict::new(py);
        kwargs.set_item("size", size)?;
        let q = rng.call_method(
            "uniform",
            (PyArray1::from_vec(py, low), PyArray1::from_vec(py, high)),
            Some(&kwargs),
        )?;
        // `uniform` draws from [low, high); a locked joint (low == high) gets its value.
        Ok(q)
    }

    /// Yoshikawa's manipulability sqrt(det(J J^T)) of the world-aligned tool Jacobian's rows
    /// `axes`: "all" (0 for arms with fewer than six joints), "trans" or "rot" (Robotics Toolbox's).
    #[pyo3(signature = (q, axes="all"))]
    fn manipulability(&self, q: Input<'_>, axes: &str) -> Result<f64> {
        let axes = axes.parse::<rprkin_kin::Axes>()?;
        Ok(rprkin_kin::manipulability(
            self.robot.model(),
            &self.q(&q)?,
            axes,
        )?)
    }

    /// Every link frame, a (k, 4, 4) array (see `link_names`).
    fn fk_frames<'py>(&self, py: Python<'py>, q: Input<'py>) -> Result<Bound<'py, PyArray3<f64>>> {
        let frames = self.robot.model().fk_frames(&self.q(&q)?)?;
        let flat: Vec<f64> = frames.iter().flat_map(pose_rows).collect();
        Ok(Array3::from_shape_vec((frames.len(), 4, 4), flat)
            .map_err(|e| Error::Input(e.to_string()))?
            .into_pyarray(py))
    }

    /// Tool points of a batch: Q of shape (N, dof) gives (N, 3). Every row is validated; runs without the GIL, on all cores.
    fn fk_batch<'py>(&self, py: Python<'py>, qs: Input<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let arm = self.robot.model();
        let n = arm.dof();
        let (flat, rows) = mat2(&qs, n, "Q")?;
        let out = py
            .detach(|| batch(&flat, rows, n, 3, |qs, out| arm.fk_points_into(qs, out)))
            .map_err(|e| match e {
                BatchError::Row(row, e) => row_error(row, e),
                BatchError::Memory(e) => e.into(),
            })?;
        Ok(array2(rows, 3, out)?.into_pyarray(py))
    }

    /// Tool poses of a batch: Q of shape (N, dof) gives (N, 4, 4). Every row is validated; runs without the GIL, on all cores.
    fn fk_pose_batch<'py>(
        &self,
        py: Python<'py>,
        qs: Input<'py>,
    ) -> Result<Bound<'py, PyArray3<f64>>> {
        let arm = self.robot.model();
        let n = arm.dof();
        let (flat, rows) = mat2(&qs, n, "Q")?;
        let out = py
            .detach(|| {
                batch(&flat, rows, n, 16, |qs, out| {
                    arm.validate_rows(qs)?;
                    // By row index, so that a chain without joints gets its fixed pose too.
                    for (r, o) in out.chunks_exact_mut(16).enumerate() {
                        let m = arm
                            .fk_pose_unchecked(&qs[r * n..(r + 1) * n])
                            .to_homogeneous();
                        // Row-major (4, 4): m is column-major.
                        for (i, row) in o.chunks_exact_mut(4).enumerate() {
                            for (c, v) in row.iter_mut().enumerate() {
                                *v = m[(i, c)];
                            }
                        }
                    }
                    Ok(())
                })
            })
            .map_err(|e| match e {
                BatchError::Row(row, e) => row_error(row, e),
                BatchError::Memory(e) => e.into(),
            })?;
        Ok(Array3::from_shape_vec((rows, 4, 4), out)
            .map_err(|e| Error::Input(e.to_string()))?
            .into_pyarray(py))
    }

    /// Jacobians of a batch: Q of shape (N, dof) gives (N, 6, dof) of the tool, or of `frame`, in
    /// `reference` (as `jacobian`). Every row is validated; runs without the GIL, on all cores.
    #[pyo3(signature = (qs, frame=None, reference="local_world_aligned"))]
    fn jacobian_batch<'py>(
        &self,
        py: Python<'py>,
        qs: Input<'py>,
        frame: Option<&str>,
        reference: &str,
    ) -> Result<Bound<'py, PyArray3<f64>>> {
        let arm = self.robot.model();
        let reference = reference.parse::<rprkin_kin::Reference>()?;
        let frame = frame.map(|name| self.frame_index(name)).transpose()?;
        let n = arm.dof();
        let (flat, rows) = mat2(&qs, n, "Q")?;
        if n == 0 {
            return Ok(Array3::<f64>::zeros((rows, 6, 0)).into_pyarray(py));
        }
        let out = py
            .detach(|| {
                batch(&flat, rows, n, 6 * n, |qs, out| {
                    arm.validate_rows(qs)?;
                    let mut j = rprkin_kin::nalgebra::Matrix6xX::zeros(n);
                    for (r, (q, o)) in qs
                        .chunks_exact(n)
                        .zip(out.chunks_exact_mut(6 * n))
                        .enumerate()
                    {
                        if let Some(f) = frame {
                            j = rprkin_kin::frame_jacobian(arm, q, f, reference)
                                .map_err(|e| (r, e))?;
                        } else {
                            let pose = arm.jacobian_into(q, &mut j);
                            rprkin_kin::reframe(&mut j, &pose, reference);
                        }
                        // Row-major (6, n): j is column-major. (By row and
                        // column: an index divided by n, a division an
                        // element, was most of the copy's time.)
                        for (i, row) in o.chunks_exact_mut(n).enumerate() {
                            for (c, v) in row.iter_mut().enumerate() {
                                *v = j[(i, c)];
                            }
                        }
                    }
                    Ok(())
                })
            })
            .map_err(|e| match e {
                BatchError::Row(row, e) => row_error(row, e),
                BatchError::Memory(e) => e.into(),
            })?;
        Ok(Array3::from_shape_vec((rows, 6, n), out)
            .map_err(|e| Error::Input(e.to_string()))?
            .into_pyarray(py))
    }

    /// Geometric Jacobian (6, dof): rows 0-2 linear velocity, 3-5 angular velocity, of the tool
    /// frame, or with `frame` of that frame of `link_names` (the velocity of its origin; columns of
    /// joints after it are 0), in `reference` with Pinocchio's meanings: "local_world_aligned"
    /// (default: the origin's velocity in the base axes), "world" (the spatial velocity at the base
    /// origin) or "local" (the frame's own axes).
    #[pyo3(signature = (q, frame=None, reference="local_world_aligned"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: Input<'py>,
        frame: Option<&str>,
        reference: &str,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let arm = self.robot.model();
        let reference = reference.parse::<rprkin_kin::Reference>()?;
        let q = self.q(&q)?;
        let j = match frame {
            Some(name) => rprkin_kin::frame_jacobian(arm, &q, self.frame_index(name)?, reference)?,
            None => rprkin_kin::jacobian_in(arm, &q, reference)?,
        };
        let n = arm.dof();
        Ok(Array2::from_shape_fn((6, n), |(r, c)| j[(r, c)]).into_pyarray(py))
    }

    /// Returns None, or raises (JointLimitError, KinematicsError) naming the joint, value and bound.
    fn validate(&self, q: Input<'_>) -> Result<()> {
        Ok(self.robot.model().validate(&self.q(&q)?)?)
    }

    /// URDF text of the arm.
    fn to_urdf(&self) -> Result<String> {
        self.robot.urdf().map(str::to_owned).ok_or_else(|| {
            Error::Input("this chain was built from a DH table and has no URDF".into())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "<rprkin {} arm, {} joints: {}>",
            self.robot.name(),
            self.dof(),
            rprkin_kin::name_list(self.joint_names().iter().map(String::as_str))
        )
    }
}

/// The base-class initializer of an arm.
fn base(robot: Robot) -> PyClassInitializer<PyArm> {
    PyClassInitializer::from(PyArm { robot })
}

/// The current configuration argument, or the middle of the limits.
fn current_or_mid(arm: &impl Kinematics, current: Option<Input<'_>>) -> Result<Vec<f64>> {
    match current {
        Some(c) => vec1(&c, arm.dof(), "current"),
        None => Ok(arm.mid_configuration()),
    }
}

fn solutions_list<'py>(py: Python<'py>, s: &[Vec<f64>]) -> Result<Bound<'py, PyList>> {
    Ok(PyList::new(
        py,
        s.iter().map(|q| PyArray1::from_slice(py, q)),
    )?)
}

/// `(Q, ok)` as a Python tuple.
fn ik_batch_result<'py>(
    py: Python<'py>,
    (q, ok): (Vec<f64>, Vec<bool>),
    n: usize,
) -> Result<Bound<'py, PyTuple>> {
    let rows = ok.len();
    let q = array2(rows, n, q)?.into_pyarray(py);
    let ok = Array1::from_vec(ok).into_pyarray(py);
    Ok(PyTuple::new(py, [q.into_any(), ok.into_any()])?)
}

/// The RPR arm: theta_a (rad) about z, s_a (m) along the rotated x axis at height l1, theta_b (rad) about the slider's +y.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "Rpr")]
pub(crate) struct PyRpr {
    arm: Rpr,
}

#[pymethods]
impl PyRpr {
    #[new]
    #[pyo3(signature = (l1=1.5, l2=0.5, s_max=2.5, limits=None))]
    fn new(
        l1: f64,
        l2: f64,
        s_max: f64,
        limits: Option<Input<'_>>,
    ) -> Result<PyClassInitializer<Self>> {
        let mut arm = Rpr::new(RprDimensions { l1, l2, s_max })?;
        if let Some(l) = limits_arg(limits.as_ref(), 3)? {
            arm = arm.with_limits([l[0], l[1], l[2]])?;
        }
        Ok(base(Robot::rpr(arm.clone())).add_subclass(PyRpr { arm }))
    }

    /// Every in-limit joint vector that puts C at `point` (metres): a list of (3,) arrays, empty when unreachable.
    fn ik_all<'py>(&self, py: Python<'py>, point: Input<'py>) -> Result<Bound<'py, PyList>> {
        let all = self.arm.ik_all(&point3(&point, "point")?)?;
        let rows: Vec<Vec<f64>> = all.solutions.iter().map(|s| s.to_vec()).collect();
        solutions_list(py, &rows)
    }

    /// The solution nearest `current` (default: the middle of the limits), or raises UnreachableError.
    #[pyo3(signature = (point, current=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        point: Input<'py>,
        current: Option<Input<'py>>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let target = IkTarget::Position(point3(&point, "point")?);
        let c = current_or_mid(&self.arm, current)?;
        let q = self.arm.ik_nearest(&target, &c)?;
        Ok(PyArray1::from_slice(py, &q))
    }

    /// Pickling (and `copy`): the dimensions and limits that rebuild this arm.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let arm = &slf.get().arm;
        let d = arm.dimensions();
        let limits: Vec<[f64; 2]> = arm
            .joints_limits()
            .iter()
            .map(|l| [l.lower, l.upper])
            .collect();
        let args = (d.l1, d.l2, d.s_max, limits).into_pyobject(slf.py())?;
        Ok((slf.get_type().into_any(), args))
    }

    /// IK of a batch of points (N, 3): returns (Q (N, 3), ok (N,)), NaN rows where ok is False. Runs without the GIL.
    #[pyo3(signature = (points, current=None))]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        points: Input<'py>,
        current: Option<Input<'py>>,
    ) -> Result<Bound<'py, PyTuple>> {
        let (flat, rows) = mat2(&points, 3, "points")?;
        let c = current_or_mid(&self.arm, current)?;
        self.arm.validate(&c)?;
        let c = [c[0], c[1], c[2]];
        let arm = &self.arm;
        // `Rpr::ik_nearest_rows` a chunk at a time: four rows to a group of
        // SIMD lanes.
        let result = py
            .detach(|| {
                ik_chunks(rows, 3, |first, qc, okc| {
                    let end = first + okc.len();
                    let (points, _) = flat[3 * first..3 * end].as_chunks::<3>();
                    let (out, _) = qc.as_chunks_mut::<3>();
                    arm.ik_nearest_rows(points, &c, out, okc).map(drop)
                })
            })
            .map_err(Error::from)?;
        ik_batch_result(py, result, 3)
    }
}

/// The four-joint arm: t1 about z (axis at x = -l1), t2..t4 pitch joints (positive raises), radians.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "Arm4")]
pub(crate) struct PyArm4 {
    arm: Arm4,
}

#[pymethods]
impl PyArm4 {
    #[new]
    #[pyo3(signature = (d1=0.15, l1=0.05, l2=0.20, l3=0.30, l4=0.0621, limits=None))]
    fn new(
        d1: f64,
        l1: f64,
        l2: f64,
        l3: f64,
        l4: f64,
        limits: Option<Input<'_>>,
    ) -> Result<PyClassInitializer<Self>> {
        let mut arm = Arm4::new(Arm4Dimensions { d1, l1, l2, l3, l4 })?;
        if let Some(l) = limits_arg(limits.as_ref(), 4)? {
            arm = arm.with_limits([l[0], l[1], l[2], l[3]])?;
        }
        Ok(base(Robot::arm4(arm.clone())).add_subclass(PyArm4 { arm }))
    }

    /// Every in-limit joint vector for tool point `point` (m) and pitch t2+t3+t4 (rad).
    fn ik_all<'py>(
        &self,
        py: Python<'py>,
        point: Input<'py>,
        pitch: f64,
    ) -> Result<Bound<'py, PyList>> {
        let all = self.arm.ik_all(&point3(&point, "point")?, pitch)?;
        let rows: Vec<Vec<f64>> = all.solutions.iter().map(|s| s.to_vec()).collect();
        solutions_list(py, &rows)
    }

    /// The solution nearest `current` (default: the middle of the limits), or raises UnreachableError.
    #[pyo3(signature = (point, pitch, current=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        point: Input<'py>,
        pitch: f64,
        current: Option<Input<'py>>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let target = IkTarget::PositionPitch {
            position: point3(&point, "point")?,
            pitch,
        };
        let c = current_or_mid(&self.arm, current)?;
        let q = self.arm.ik_nearest(&target, &c)?;
        Ok(PyArray1::from_slice(py, &q))
    }

    /// Pickling (and `copy`): the dimensions and limits that rebuild this arm.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let arm = &slf.get().arm;
        let d = arm.dimensions();
        let limits: Vec<[f64; 2]> = arm
            .joints()
            .iter()
            .map(|j| [j.limits.lower, j.limits.upper])
            .collect();
        let args = (d.d1, d.l1, d.l2, d.l3, d.l4, limits).into_pyobject(slf.py())?;
        Ok((slf.get_type().into_any(), args))
    }

    /// IK of a batch: points (N, 3) and pitches (N,) give (Q (N, 4), ok (N,)). Runs without the GIL.
    #[pyo3(signature = (points, pitches, current=None))]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        points: Input<'py>,
        pitches: Input<'py>,
        current: Option<Input<'py>>,
    ) -> Result<Bound<'py, PyTuple>> {
        let (flat, rows) = mat2(&points, 3, "points")?;
        let pitch = vec1(&pitches, rows, "pitches")?;
        let c = current_or_mid(&self.arm, current)?;
        self.arm.validate(&c)?;
        let c = [c[0], c[1], c[2], c[3]];
        let arm = &self.arm;
        // `Arm4::ik_nearest_rows` a chunk at a time: four rows to a group
        // of SIMD lanes.
        let result = py
            .detach(|| {
                ik_chunks(rows, 4, |first, qc, okc| {
                    let end = first + okc.len();
                    let (points, _) = flat[3 * first..3 * end].as_chunks::<3>();
                    let (out, _) = qc.as_chunks_mut::<4>();
                    arm.ik_nearest_rows(points, &pitch[first..end], &c, out, okc)
                        .map(drop)
                })
            })
            .map_err(Error::from)?;
        ik_batch_result(py, result, 4)
    }
}

/// Any serial arm, from URDF or a DH table, with numeric IK.
#[pyclass(extends = PyArm, frozen, module = "rprkin._rprkin", name = "SerialChain")]
pub(crate) struct PySerialChain {
    chain: SerialChain,
    recipe: Recipe,
}

impl PySerialChain {
    fn offsets(&self) -> Offsets {
        Offsets {
            base: *self.chain.base(),
            tool: *self.chain.tool(),
        }
    }
}

/// How a chain was made, to make it again (pickling, `with_offsets`).
#[derive(Clone)]
enum Recipe {
    /// URDF text, the tip asked for, the file it came from and the explicit mesh packages.
    Urdf {
        xml: String,
        tip: Option<String>,
        source: Option<std::path::PathBuf>,
        packages: Vec<(String, std::path::PathBuf)>,
    },
    /// DH rows and whether they are modified DH.
    Dh(Vec<DhParams>, bool),
}

fn dh_number(d: &Bound<'_, PyDict>, key: &str, default: Option<f64>, k: usize) -> Result<f64> {
    match d.get_item(key)? {
        Some(v) => Ok(v.extract::<f64>()?),
        None => default.ok_or_else(|| Error::Input(format!("DH row {k}: missing \"{key}\""))),
    }
}

fn dh_row(row: &Bound<'_, PyAny>, k: usize) -> Result<DhParams> {
    use std::f64::consts::PI;
    let bad = |m: String| Error::Input(format!("DH row {k}: {m}"));
    if let Ok(d) = row.cast::<PyDict>() {
        const KEYS: [&str; 8] = ["a", "alpha", "d", "theta", "lower", "upper", "kind", "name"];
        for key in d.keys() {
            let key: String = key.extract()?;
            if !KEYS.contains(&key.as_str()) {
                return Err(bad(format!(
                    "unknown key \"{key}\" (keys: {})",
                    KEYS.join(", ")
                )));
            }
        }
        let kind = match d.get_item("kind")? {
            Some(v) => v.extract::<String>()?,
            None => "revolute".into(),
        };
        let kind = match kind.parse::<JointKind>() {
            Ok(k @ (JointKind::Revolute | JointKind::Prismatic)) => k,
            _ => {
                return Err(bad(format!(
                    "kind \"{kind}\" must be \"revolute\" or \"prismatic\""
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
            a: dh_number(d, "a", None, k)?,
            alpha: dh_number(d, "alpha", None, k)?,
            d: dh_number(d, "d", None, k)?,
            theta: dh_number(d, "theta", Some(0.0), k)?,
            limits: JointLimits {
                lower: dh_number(d, "lower", Some(-PI), k)?,
                upper: dh_number(d, "upper", Some(PI), k)?,
            },
        });
    }
    let v: Vec<f64> = row.extract().map_err(|_| {
        bad("must be a dict or a sequence (a, alpha, d, theta[, lower, upper])".into())
    })?;
    let (lower, upper) = match v.len() {
        4 => (-PI, PI),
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

/// A chain's base and tool offsets (identity when not given).
#[derive(Clone, Copy)]
struct Offsets {
    base: Isometry3<f64>,
    tool: Isometry3<f64>,
}

impl Default for Offsets {
    fn default() -> Self {
        Offsets {
            base: Isometry3::identity(),
            tool: Isometry3::identity(),
        }
    }
}

/// A rigid (4, 4) transform argument; `what` names it in errors.
pub(crate) fn rigid(m: &Input<'_>, what: &str) -> Result<Isometry3<f64>> {
    let a = m.as_array();
    if a.shape() != [4, 4] {
        return Err(Error::Input(format!(
            "{what} must be a (4, 4) homogeneous transform, got shape {}",
            shape_str(a.shape())
        )));
    }
    let m = Matrix4::from_fn(|r, c| a[[r, c]]);
    match IkTarget::pose_from_matrix(&m) {
        Ok(IkTarget::Pose(iso)) => Ok(iso),
        Ok(_) => Err(Error::Input(format!("{what} is not a pose"))),
        Err(e) => Err(Error::Input(format!("{what}: {e}"))),
    }
}

impl Offsets {
    /// `base` and `tool` arguments over `self` (None keeps the current one).
    fn with(self, base: Option<&Input<'_>>, tool: Option<&Input<'_>>) -> Result<Self> {
        Ok(Offsets {
            base: base
                .map(|b| rigid(b, "base"))
                .transpose()?
                .unwrap_or(self.base),
            tool: tool
                .map(|t| rigid(t, "tool"))
                .transpose()?
                .unwrap_or(self.tool),
        })
    }

    fn is_identity(&self) -> bool {
        self.base == Isometry3::identity() && self.tool == Isometry3::identity()
    }
}

fn chain_object(
    py: Python<'_>,
    robot: Robot,
    chain: SerialChain,
    recipe: Recipe,
) -> Result<Py<PySerialChain>> {
    Ok(Py::new(
        py,
        base(robot).add_subclass(PySerialChain { chain, recipe }),
    )?)
}

/// The chain `recipe` makes, with `offsets`.
fn build_chain(py: Python<'_>, recipe: Recipe, offsets: Offsets) -> Result<Py<PySerialChain>> {
    match recipe {
        Recipe::Urdf {
            xml,
            tip,
            source,
            packages,
        } => urdf_chain(py, xml, tip, source, packages, offsets),
        Recipe::Dh(rows, modified) => dh_chain(py, rows, modified, offsets),
    }
}

fn dh_chain(
    py: Python<'_>,
    rows: Vec<DhParams>,
    modified: bool,
    offsets: Offsets,
) -> Result<Py<PySerialChain>> {
    let conv = if modified {
        DhConvention::Modified
    } else {
        DhConvention::Standard
    };
    let chain = SerialChain::from_dh(&rows, conv)?.with_offsets(offsets.base, offsets.tool);
    chain_object(
        py,
        Robot::new(chain.clone()),
        chain,
        Recipe::Dh(rows, modified),
    )
}

/// The explicit mesh packages of a `package_paths={"NAME": folder}` argument.
fn packages(d: Option<&Bound<'_, PyDict>>) -> Result<Vec<(String, std::path::PathBuf)>> {
    let Some(d) = d else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| {
            let name: String = k.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "package_paths keys must be package names (str)",
                )
            })?;
            let dir: std::path::PathBuf = v.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "package_paths[\"{name}\"] must be a folder (str or os.PathLike)"
                ))
            })?;
            Ok((name, dir))
        })
        .collect()
}

/// A URDF chain and its robot, meshes looked for in `packages`, the
/// environment and the folders above `source`.
fn urdf_chain(
    py: Python<'_>,
    xml: String,
    tip: Option<String>,
    source: Option<std::path::PathBuf>,
    packages: Vec<(String, std::path::PathBuf)>,
    offsets: Offsets,
) -> Result<Py<PySerialChain>> {
    let name = source
        .as_ref()
        .map_or_else(|| "<string>".to_owned(), |p| p.display().to_string());
    let chain = SerialChain::from_urdf_text(&xml, &name, tip.as_deref())?
        .with_offsets(offsets.base, offsets.tool);
    let mut paths = PackagePaths::from_env();
    if let Some(p) = &source {
        paths = paths.with_urdf_file(p);
    }
    for (n, d) in &packages {
        paths = paths.with_package(n.clone(), d.clone());
    }
    let robot = Robot::from_shared(std::sync::Arc::new(chain.clone()))
        .with_urdf(xml.clone())
        .with_package_paths(paths)
        .with_load_warnings(chain.warnings().to_vec());
    chain_object(
        py,
        robot,
        chain,
        Recipe::Urdf {
            xml,
            tip,
            source,
            packages,
        },
    )
}

/// Numeric IK options from the keyword arguments `ik` and `ik_batch` share:
/// the tolerances, the iteration and attempt budgets, the restart seed and
/// the six error-row weights (x, y, z, rx, ry, rz; all 1 when not given).
fn ik_options(a: IkArgs<'_, '_>) -> Result<NumericIkOptions> {
    let mut weights = match a.weights {
        None => [1.0; 6],
        Some(w) => {
            let v = vec1(w, 6, "weights")?;
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        }
    };
    match a.only {
        (true, true) => {
            return Err(Error::Input(
                "position_only and orientation_only cannot both be True".into(),
            ));
        }
        (_, true) if a.weights.is_some() => {
            return Err(Error::Input(
                "orientation_only is weights=[0, 0, 0, 1, 1, 1]: give one or the other".into(),
            ));
        }
        (_, true) => weights = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        _ => {}
    }
    Ok(NumericIkOptions {
        position_tolerance: a.tolerances.0,
        orientation_tolerance: a.tolerances.1,
        max_iterations: a.budget.0.get(),
        max_attempts: a.budget.1.get(),
        rng_seed: a.rng_seed.0,
        weights,
        angular_margin: a.margins.0,
        linear_margin: a.margins.1,
        ..NumericIkOptions::default()
    })
}

/// The keyword arguments `ik` and `ik_batch` share.
struct IkArgs<'a, 'py> {
    /// `position_only`, `orientation_only`.
    only: (bool, bool),
    /// Position (m) and orientation (rad) tolerances.
    tolerances: (f64, f64),
    /// `max_iterations`, `max_attempts`.
    budget: (Count, Count),
    rng_seed: Count,
    weights: Option<&'a Input<'py>>,
    /// `angular_margin` (rad), `linear_margin` (m).
    margins: (f64, f64),
}

/// A numeric IK target from a (3,) point or a (4, 4) pose.
fn chain_target(target: &Input<'_>, position_only: bool) -> Result<IkTarget> {
    let a = target.as_array();
    match a.shape() {
        [3] => Ok(IkTarget::Position(Point3::new(a[[0]], a[[1]], a[[2]]))),
        [4, 4] => {
            let m = Matrix4::from_fn(|r, c| a[[r, c]]);
            let pose = IkTarget::pose_from_matrix(&m)?;
            Ok(if position_only {
                IkTarget::Position(pose.position())
            } else {
                pose
            })
        }
        s => Err(Error::Input(format!(
            "target must have shape (3,) or (4, 4), got {}",
            shape_str(s)
        ))),
    }
}

#[pymethods]
impl PySerialChain {
    /// A chain from the URDF file at `path` (str or os.PathLike), root link to `tip` (default: the only leaf);
    /// meshes are looked for in `package_paths` ({"NAME": folder}), ROS_PACKAGE_PATH, AMENT_PREFIX_PATH
    /// and the folders above the file.
    /// `base` places the root link in the world and `tool` the tool frame in the tip link's frame
    /// ((4, 4) rigid transforms; FK, Jacobians and IK include them; see `with_offsets`).
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, *, package_paths=None, base=None, tool=None))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        tip: Option<String>,
        package_paths: Option<&Bound<'_, PyDict>>,
        base: Option<Input<'_>>,
        tool: Option<Input<'_>>,
    ) -> Result<Py<PySerialChain>> {
        let offsets = Offsets::default().with(base.as_ref(), tool.as_ref())?;
        let text = rprkin_kin::read_urdf_file(&path)?;
        let packages = packages(package_paths)?;
        urdf_chain(py, text, tip, Some(path), packages, offsets)
    }

    /// A chain from URDF text, root link to `tip` (default: the only leaf);
    /// meshes are looked for in `package_paths` ({"NAME": folder}) and the environment.
    #[staticmethod]
    #[pyo3(signature = (xml, tip=None, *, package_paths=None, base=None, tool=None))]
    fn from_urdf_string(
        py: Python<'_>,
        xml: String,
        tip: Option<String>,
        package_paths: Option<&Bound<'_, PyDict>>,
        base: Option<Input<'_>>,
        tool: Option<Input<'_>>,
    ) -> Result<Py<PySerialChain>> {
        let offsets = Offsets::default().with(base.as_ref(), tool.as_ref())?;
        let packages = packages(package_paths)?;
        urdf_chain(py, xml, tip, None, packages, offsets)
    }

    /// Rebuilds a pickled URDF chain (its text, tip, file and packages).
    #[staticmethod]
    fn _from_urdf_state(
        py: Python<'_>,
        xml: String,
        tip: Option<String>,
        source: Option<std::path::PathBuf>,
        packages: Vec<(String, std::path::PathBuf)>,
    ) -> Result<Py<PySerialChain>> {
        urdf_chain(py, xml, tip, source, packages, Offsets::default())
    }

    /// Rebuilds a pickled chain with offsets: `chain` (without them) and the base and tool transforms.
    #[staticmethod]
    fn _with_offsets_state(
        chain: &Bound<'_, PySerialChain>,
        base: Input<'_>,
        tool: Input<'_>,
    ) -> Result<Py<PySerialChain>> {
        let offsets = Offsets::default().with(Some(&base), Some(&tool))?;
        build_chain(chain.py(), chain.get().recipe.clone(), offsets)
    }

    /// The same chain with its root link at `base` in the world and its tool frame at `tool` in the tip
    /// link's frame ((4, 4) rigid transforms; None keeps the current one). Chains are immutable: this
    /// returns a new one. The URDF text (to_urdf, recordings) stays the file's, without the offsets.
    #[pyo3(signature = (*, base=None, tool=None))]
    fn with_offsets(
        &self,
        py: Python<'_>,
        base: Option<Input<'_>>,
        tool: Option<Input<'_>>,
    ) -> Result<Py<PySerialChain>> {
        let offsets = self.offsets().with(base.as_ref(), tool.as_ref())?;
        build_chain(py, self.recipe.clone(), offsets)
    }

    /// Where the root link sits in the world, (4, 4).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        Ok(array2(4, 4, pose_rows(self.chain.base()))?.into_pyarray(py))
    }

    /// The tool frame in the tip link's frame, (4, 4).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        Ok(array2(4, 4, pose_rows(self.chain.tool()))?.into_pyarray(py))
    }

    /// The mimic joints (URDF `<mimic>`): (name, index of the joint followed, multiplier, offset);
    /// a mimic joint's value is multiplier * q[index] + offset and is not part of q.
    #[getter]
    fn mimic_joints(&self) -> Vec<(String, usize, f64, f64)> {
        self.chain
            .mimic_joints()
            .iter()
            .map(|m| (m.name.clone(), m.index, m.multiplier, m.offset))
            .collect()
    }

    /// A chain from DH rows: dicts {a, alpha, d, theta=0, lower=-pi, upper=pi, kind="revolute", name} or
    /// sequences (a, alpha, d, theta[, lower, upper]); metres and radians. `modified` selects Craig's convention.
    #[staticmethod]
    #[pyo3(signature = (rows, modified=false, *, base=None, tool=None))]
    fn from_dh(
        py: Python<'_>,
        rows: &Bound<'_, PyAny>,
        modified: bool,
        base: Option<Input<'_>>,
        tool: Option<Input<'_>>,
    ) -> Result<Py<PySerialChain>> {
        let offsets = Offsets::default().with(base.as_ref(), tool.as_ref())?;
        let rows: Vec<DhParams> = rows
            .try_iter()?
            .enumerate()
            .map(|(k, r)| dh_row(&r?, k))
            .collect::<Result<_>>()?;
        dh_chain(py, rows, modified, offsets)
    }

    /// Pickling (and `copy`): the URDF text and tip, or the DH rows, that rebuild this chain.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let cls = slf.get_type();
        let this = slf.get();
        if !this.offsets().is_identity() {
            let bare = build_chain(py, this.recipe.clone(), Offsets::default())?;
            let pose = |iso: &Isometry3<f64>| -> Result<Bound<'py, PyArray2<f64>>> {
                Ok(array2(4, 4, pose_rows(iso))?.into_pyarray(py))
            };
            return Ok((
                cls.getattr("_with_offsets_state")?,
                (bare, pose(this.chain.base())?, pose(this.chain.tool())?).into_pyobject(py)?,
            ));
        }
        match &this.recipe {
            Recipe::Urdf {
                xml,
                tip,
                source,
                packages,
            } => Ok((
                cls.getattr("_from_urdf_state")?,
                (xml.clone(), tip.clone(), source.clone(), packages.clone()).into_pyobject(py)?,
            )),
            Recipe::Dh(rows, modified) => {
                let dicts = rows
                    .iter()
                    .map(|r| {
                        let d = PyDict::new(py);
                        d.set_item("name", &r.name)?;
                        d.set_item("kind", r.kind.urdf_name())?;
                        d.set_item("a", r.a)?;
                        d.set_item("alpha", r.alpha)?;
                        d.set_item("d", r.d)?;
                        d.set_item("theta", r.theta)?;
                        d.set_item("lower", r.limits.lower)?;
                        d.set_item("upper", r.limits.upper)?;
                        Ok(d)
                    })
                    .collect::<PyResult<Vec<_>>>()?;
                Ok((
                    cls.getattr("from_dh")?,
                    (dicts, *modified).into_pyobject(py)?,
                ))
            }
        }
    }

    /// Numeric IK for a batch, on all cores without the GIL: `targets` (N, 3) points or (N, 4, 4) poses,
    /// `seeds` None (mid-limits), one (dof,) seed, or (N, dof). Returns (Q, ok): Q (N, dof) with NaN rows
    /// where `ok` is False (no solution within the attempts); each row equals `ik` of that row, whose
    /// random restarts use `rng_seed + row`. The options are `ik`'s.
    #[pyo3(
        signature = (targets, seeds=None, *, position_only=false, orientation_only=false, position_tolerance=1e-9, orientation_tolerance=1e-9, max_iterations=Count(12), max_attempts=Count(100), rng_seed=Count(0), weights=None, angular_margin=0.0, linear_margin=0.0),
        text_signature = "(self, targets, seeds=None, *, position_only=False, orientation_only=False, position_tolerance=1e-09, orientation_tolerance=1e-09, max_iterations=12, max_attempts=100, rng_seed=0, weights=None, angular_margin=0.0, linear_margin=0.0)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        targets: Input<'py>,
        seeds: Option<Input<'py>>,
        position_only: bool,
        orientation_only: bool,
        position_tolerance: f64,
        orientation_tolerance: f64,
        max_iterations: Count,
        max_attempts: Count,
        rng_seed: Count,
        weights: Option<Input<'py>>,
        angular_margin: f64,
        linear_margin: f64,
    ) -> Result<Bound<'py, PyTuple>> {
        let n = self.chain.dof();
        let a = targets.as_array();
        let goals: Vec<IkTarget> = match a.shape() {
            [rows, 3] => (0..*rows)
                .map(|r| IkTarget::Position(Point3::new(a[[r, 0]], a[[r, 1]], a[[r, 2]])))
                .collect(),
            [rows, 4, 4] => (0..*rows)
                .map(|r| {
                    let m = Matrix4::from_fn(|i, j| a[[r, i, j]]);
                    let pose = IkTarget::pose_from_matrix(&m).map_err(|e| row_error(r, e))?;
                    Ok(if position_only {
                        IkTarget::Position(pose.position())
                    } else {
                        pose
                    })
                })
                .collect::<Result<_>>()?,
            s => {
                return Err(Error::Input(format!(
                    "targets must have shape (N, 3) or (N, 4, 4), got {}",
                    shape_str(s)
                )));
            }
        };
        let rows = goals.len();
        let seeds: Option<Vec<f64>> = match &seeds {
            None => None,
            Some(sd) if sd.as_array().ndim() == 1 => {
                Some(vec1(sd, n, "seeds").map(|v| v.repeat(rows))?)
            }
            Some(sd) => {
                let (flat, r) = mat2(sd, n, "seeds")?;
                if r != rows {
                    return Err(Error::Input(format!(
                        "seeds has {r} rows, targets {rows}: give one seed per target, one for all, or None"
                    )));
                }
                Some(flat.into_owned())
            }
        };
        let opts = ik_options(IkArgs {
            only: (position_only, orientation_only),
            tolerances: (position_tolerance, orientation_tolerance),
            budget: (max_iterations, max_attempts),
            rng_seed,
            weights: weights.as_ref(),
            margins: (angular_margin, linear_margin),
        })?;
        if let Some(goal) = goals.first() {
            // Bad options are a mistake, not failed rows.
            rprkin_kin::check_numeric_request(&self.chain, goal, &opts)?;
        }
        if let Some(sd) = &seeds {
            // A seed outside the limits is a mistake, not a failed row.
            self.chain
                .validate_rows(sd)
                .map_err(|(r, e)| row_error(r, e))?;
        }
        let chain = &self.chain;
        let result = py.detach(|| {
            ik_rows::<(), _>(rows, n, |_, r, out| {
                let seed = seeds.as_ref().map(|s| &s[r * n..(r + 1) * n]);
                let o = NumericIkOptions {
                    rng_seed: opts.rng_seed.wrapping_add(r as u64),
                    ..opts
                };
                match chain.ik(&goals[r], seed, &o) {
                    Ok(sol) => {
                        out.copy_from_slice(&sol.q);
                        true
                    }
                    Err(_) => false,
                }
            })
        });
        ik_batch_result(py, result, n)
    }

    /// Numeric IK for a (3,) point or a (4, 4) pose, from `seed` (default: mid-limits) with random restarts.
    /// Returns the (dof,) solution, inside the limits, or raises NotConvergedError (with best_q). Runs without the GIL.
    /// `weights` (x, y, z, rx, ry, rz; default all 1) weigh the error rows, Robotics Toolbox's `mask`:
    /// [0, 0, 0, 1, 1, 1] asks a pose target for its orientation alone (also `orientation_only=True`;
    /// `position_only=True` takes a pose's position alone); tolerances apply to the weighted errors.
    /// `angular_margin` (rad) and `linear_margin` (m) keep revolute and prismatic joints that far inside
    /// their limits (iterates, restarts and the answer). `max_attempts` counts the seed's attempt and
    /// every random restart; the seed's attempt runs its `max_iterations`, and a restart that stalls
    /// far from the target stops sooner.
    #[pyo3(
        signature = (target, *, seed=None, position_only=false, orientation_only=false, position_tolerance=1e-9, orientation_tolerance=1e-9, max_iterations=Count(12), max_attempts=Count(100), rng_seed=Count(0), weights=None, angular_margin=0.0, linear_margin=0.0),
        text_signature = "(self, target, *, seed=None, position_only=False, orientation_only=False, position_tolerance=1e-09, orientation_tolerance=1e-09, max_iterations=12, max_attempts=100, rng_seed=0, weights=None, angular_margin=0.0, linear_margin=0.0)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: Input<'py>,
        seed: Option<Input<'py>>,
        position_only: bool,
        orientation_only: bool,
        position_tolerance: f64,
        orientation_tolerance: f64,
        max_iterations: Count,
        max_attempts: Count,
        rng_seed: Count,
        weights: Option<Input<'py>>,
        angular_margin: f64,
        linear_margin: f64,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let goal = chain_target(&target, position_only)?;
        let seed = seed
            .map(|s| vec1(&s, self.chain.dof(), "seed"))
            .transpose()?;
        let opts = ik_options(IkArgs {
            only: (position_only, orientation_only),
            tolerances: (position_tolerance, orientation_tolerance),
            budget: (max_iterations, max_attempts),
            rng_seed,
            weights: weights.as_ref(),
            margins: (angular_margin, linear_margin),
        })?;
        let chain = &self.chain;
        let sol = py.detach(|| chain.ik(&goal, seed.as_deref(), &opts))?;
        Ok(PyArray1::from_slice(py, &sol.q))
    }
}
