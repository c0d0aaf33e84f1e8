//! The RPR arm: revolute column, prismatic slider, revolute link.
//!
//! Geometry and sign conventions follow the project specification
//! (`docs/conventions.md`, "Arm 1"), which corrects the source lab report's printed
//! forward formula (`+ l2 sin θB`) to the sign its own drawing code and
//! inverse formula use. The tool point C is
//!
//! ```text
//! C = ( cos θA (S_A + l2 cos θB),  sin θA (S_A + l2 cos θB),  l1 − l2 sin θB )
//! ```
//!
//! Inverse kinematics is derived directly from that formula: `z` fixes
//! `sin θB = (l1 − z)/l2` (two branches, θB and π − θB); the horizontal radius
//! `r = √(x² + y²)` then fixes the slider, `S_A = r − l2 cos θB` with
//! `θA = atan2(y, x)`, or `S_A = −r − l2 cos θB` with `θA + π`. No step
//! divides by `cos θA` (the report's `S_A = (x − l2 cos θB cos θA)/cos θA`
//! fails at θA = ±π/2).

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{
    Isometry3, Matrix6x3, Matrix6xX, Point3, Quaternion, Translation3, UnitQuaternion, Vector3,
};

use crate::closed::{
    BranchesX4, ClosedFormTolerances, IkSolution, IkSolutions, LANE_COORD_LIMIT, LANE_ROWS,
    check_batch_lengths, check_closed_form_limits, check_target, joint_x4, nearest_rows,
    nearest_violation, positive_length, push_branch, retain_on_target,
};
use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits, validate_joints};
use crate::model::{IkSolutionSet, JointPlacement, Kinematics, Parameter, WorkspaceEnvelope};
use crate::numeric::IkTarget;
use crate::simd::{Base, Lanes as _, Level};
use crate::trig::{reduced_in_lanes, sin_cos_n};
use crate::urdf_out::{UrdfJoint, UrdfWriter};
use crate::visual::{LinkVisual, PALETTE};

/// Dimensions of the RPR arm, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RprDimensions {
    /// Column height: the slider runs at this height. Default 1.5 m.
    pub l1: f64,
    /// Length of the last link, slider tip to tool point C. Default 0.5 m.
    pub l2: f64,
    /// Maximum slider extension (and the slider bar's drawn length). Default 2.5 m.
    pub s_max: f64,
}

impl Default for RprDimensions {
    fn default() -> Self {
        RprDimensions {
            l1: 1.5,
            l2: 0.5,
            s_max: 2.5,
        }
    }
}

/// The three-joint RPR arm in closed form.
///
/// Joints, in chain order: `theta_a` (revolute about world z, default limits
/// [−π, π] rad), `s_a` (prismatic along the rotated x axis at height l1,
/// [0, s_max] m), `theta_b` (revolute about the slider frame's +y axis at the
/// slider tip, [−π/2, π/2] rad; positive tilts the link down).
///
/// ```
/// use rprkin_kin::{Kinematics, Rpr};
/// use nalgebra::Point3;
///
/// let arm = Rpr::default();
/// let c = arm.fk(&[0.3, 1.2, -0.2])?;
/// let all = arm.ik_all(&c)?;
/// assert!(all.solutions.iter().any(|q| (q[1] - 1.2).abs() < 1e-9));
/// let near = arm.ik(&c, &[0.0, 1.0, 0.0])?;
/// assert!((arm.tool_point(&near.q) - c).norm() < 1e-9);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Rpr {
    dims: RprDimensions,
    joints: Vec<Joint>,
    links: Vec<String>,
    boxes: Vec<LinkVisual>,
    tol: ClosedFormTolerances,
}

impl Default for Rpr {
    fn default() -> Self {
        Rpr::from_valid(RprDimensions::default())
    }
}

/// The drawing of the report's `static_model`: a 0.1 × 0.1 × l1 column, a
/// slider bar s_max long whose tip is at S_A, a 0.1 × 0.1 × l2 link.
fn boxes(d: &RprDimensions) -> Vec<LinkVisual> {
    let w = 0.1;
    vec![
        LinkVisual::new_box(1, [0.0, 0.0, 0.5 * d.l1], [w, w, d.l1], PALETTE[0]),
        LinkVisual::new_box(2, [-0.5 * d.s_max, 0.0, 0.0], [d.s_max, w, w], PALETTE[1]),
        LinkVisual::new_box(3, [0.5 * d.l2, 0.0, 0.0], [d.l2, w, w], PALETTE[2]),
    ]
}

fn default_joints(d: &RprDimensions) -> Vec<Joint> {
    vec![
        Joint::new(
            "theta_a",
            JointKind::Revolute,
            JointLimits {
                lower: -PI,
                upper: PI,
            },
        )
        .with_label("θA"),
        Joint::new(
            "s_a",
            JointKind::Prismatic,
            JointLimits {
                lower: 0.0,
                upper: d.s_max,
            },
        )
        .with_label("S_A"),
        Joint::new(
            "theta_b",
            JointKind::Revolute,
            JointLimits {
                lower: -FRAC_PI_2,
                upper: FRAC_PI_2,
            },
        )
        .with_label("θB"),
    ]
}

fn link_names() -> Vec<String> {
    ["base_link", "column", "slider", "arm", "tool"]
        .map(String::from)
        .to_vec()
}

/// # Construction
impl Rpr {
    /// The arm with the given dimensions and the default limits
    /// (θA [−π, π] rad, S_A [0, s_max] m, θB [−π/2, π/2] rad).
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] when a length is not a finite number > 0.
    ///
    /// ```
    /// use rprkin_kin::{Rpr, RprDimensions};
    /// let arm = Rpr::new(RprDimensions { l2: 0.6, ..Default::default() })?;
    /// assert_eq!(arm.dimensions().l2, 0.6);
    /// assert!(Rpr::new(RprDimensions { l1: -1.0, ..Default::default() }).is_err());
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn new(dims: RprDimensions) -> Result<Self> {
        positive_length("l1", dims.l1)?;
        positive_length("l2", dims.l2)?;
        positive_length("s_max", dims.s_max)?;
        Ok(Rpr::from_valid(dims))
    }

    fn from_valid(dims: RprDimensions) -> Self {
        Rpr {
            joints: default_joints(&dims),
            links: link_names(),
            boxes: boxes(&dims),
            dims,
            tol: ClosedFormTolerances::default(),
        }
    }

    /// The same arm with other joint limits, in chain order (rad, m, rad).
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] when a bound is not finite, a lower
    /// bound is not below its upper bound, or a revolute range spans more than 2π.
    ///
    /// ```
    /// use rprkin_kin::{JointLimits, Rpr};
    /// let lim = [(-1.0, 1.0), (0.0, 2.0), (-0.5, 0.5)];
    /// let limits = lim.map(|(l, u)| JointLimits { lower: l, upper: u });
    /// let arm = Rpr::default().with_limits(limits)?;
    /// assert_eq!(arm.joints_limits()[1].upper, 2.0);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn with_limits(mut self, limits: [JointLimits; 3]) -> Result<Self> {
        for (joint, l) in self.joints.iter_mut().zip(limits) {
            joint.limits = JointLimits::new(&joint.name, l.lower, l.upper)?;
        }
        check_closed_form_limits(&self.joints)?;
        Ok(self)
    }

    /// The same arm with other IK tolerances.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for a negative or non-finite tolerance.
    pub fn with_tolerances(mut self, tol: ClosedFormTolerances) -> Result<Self> {
        self.tol = tol.validated()?;
        Ok(self)
    }

    /// The dimensions, metres.
    pub fn dimensions(&self) -> RprDimensions {
        self.dims
    }

    /// The joint limits in chain order.
    pub fn joints_limits(&self) -> [JointLimits; 3] {
        [
            self.joints[0].limits,
            self.joints[1].limits,
            self.joints[2].limits,
        ]
    }

    /// The IK tolerances.
    pub fn tolerances(&self) -> ClosedFormTolerances {
        self.tol
    }
}

/// # Forward kinematics
impl Rpr {
    /// Tool point C (metres) for `q = [θA rad, S_A m, θB rad]`, without validation.
    ///
    /// The fastest path; use [`Kinematics::fk`] for untrusted input.
    ///
    /// ```
    /// use rprkin_kin::Rpr;
    /// let c = Rpr::default().tool_point(&[std::f64::consts::FRAC_PI_2, 1.0, 0.0]);
    /// assert!(c.x.abs() < 1e-12 && (c.y - 1.5).abs() < 1e-12 && (c.z - 1.5).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn tool_point(&self, q: &[f64; 3]) -> Point3<f64> {
        self.tool_point_in(Base, q)
    }

    /// [`tool_point`](Rpr::tool_point) with its sines and cosines from `simd`.
    #[inline(always)]
    fn tool_point_in<S: Level>(&self, simd: S, q: &[f64]) -> Point3<f64> {
        let ([sa, sb], [ca, cb]) = sin_cos_n(simd, [q[0], q[2]]);
        let reach = q[1] + self.dims.l2 * cb;
        Point3::new(ca * reach, sa * reach, self.dims.l1 - self.dims.l2 * sb)
    }

    /// The work of `fk_points_into` on checked rows, compiled for `simd`.
    #[inline(always)]
    fn fk_points_in<S: Level>(&self, simd: S, qs: &[f64], out: &mut [f64]) {
        let (l1, l2) = (self.dims.l1, self.dims.l2);
        let mut rows = qs.chunks_exact(3 * ROWS);
        let mut points = out.chunks_exact_mut(3 * ROWS);
        for (q, o) in (&mut rows).zip(&mut points) {
            let mut angles = [0.0; 2 * ROWS];
            for r in 0..ROWS {
                angles[r] = q[3 * r];
                angles[ROWS + r] = q[3 * r + 2];
            }
            if !angles.iter().all(|a| reduced_in_lanes(*a)) {
                for (q, o) in q.chunks_exact(3).zip(o.chunks_exact_mut(3)) {
                    let p = self.tool_point_in(simd, q);
                    o.copy_from_slice(&[p.x, p.y, p.z]);
                }
                continue;
            }
            let (s, c) = sin_cos_n(simd, angles);
            for r in 0..ROWS {
                let (sa, sb, ca, cb) = (s[r], s[ROWS + r], c[r], c[ROWS + r]);
                let reach = q[3 * r + 1] + l2 * cb;
                o[3 * r..3 * r + 3].copy_from_slice(&[ca * reach, sa * reach, l1 - l2 * sb]);
            }
        }
        for (q, o) in rows
            .remainder()
            .chunks_exact(3)
            .zip(points.into_remainder().chunks_exact_mut(3))
        {
            let p = self.tool_point_in(simd, q);
            o.copy_from_slice(&[p.x, p.y, p.z]);
        }
    }

    /// Tool pose: position C, orientation Rz(θA)·Ry(θB) (the link's x axis points from the slider tip to C).
    pub fn tool_pose(&self, q: &[f64; 3]) -> Isometry3<f64> {
        // The tool point's two angles and the rotation's two half angles in
        // one batch of sines and cosines (the position has `tool_point`'s bits).
        let ([sa, sb, sha, shb], [ca, cb, cha, chb]) =
            sin_cos_n(Base, [q[0], q[2], 0.5 * q[0], 0.5 * q[2]]);
        let reach = q[1] + self.dims.l2 * cb;
        let c = Vector3::new(ca * reach, sa * reach, self.dims.l1 - self.dims.l2 * sb);
        // Rz(θA)·Ry(θB) as quaternions: (cha, 0, 0, sha)·(chb, 0, shb, 0).
        let rotation = Quaternion::new(cha * chb, -(sha * shb), cha * shb, sha * chb);
        Isometry3::from_parts(
            Translation3::from(c),
            UnitQuaternion::new_unchecked(rotation),
        )
    }

    /// Link frames: `base_link`, `column` (turns with θA), `slider` (at the
    /// slider tip, height l1), `arm` (tilted by θB), `tool` (at C).
    pub fn frames(&self, q: &[f64; 3]) -> [Isometry3<f64>; 5] {
        let column = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[0]),
        );
        let slider = column * Translation3::new(q[1], 0.0, self.dims.l1);
        let arm = slider * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), q[2]);
        let tool = arm * Translation3::new(self.dims.l2, 0.0, 0.0);
        [Isometry3::identity(), column, slider, arm, tool]
    }

    /// Geometric Jacobian (6 × 3, rows: linear then angular velocity) in closed form.
    pub fn jacobian_fixed(&self, q: &[f64; 3]) -> Matrix6x3<f64> {
        let ([sa, sb], [ca, cb]) = sin_cos_n(Base, [q[0], q[2]]);
        let l2 = self.dims.l2;
        let reach = q[1] + l2 * cb;
        #[rustfmt::skip]
        let j = Matrix6x3::new(
            -sa * reach, ca,  -l2 * ca * sb,
             ca * reach, sa,  -l2 * sa * sb,
             0.0,        0.0, -l2 * cb,
             0.0,        0.0, -sa,
             0.0,        0.0,  ca,
             1.0,        0.0,  0.0,
        );
        j
    }
}

/// Rows of a batch worked on together by `fk_points_into` (harness, AVX2:
/// 8.6 ns a row with eight, 9.4 with four or sixteen).
const ROWS: usize = 8;

/// # Inverse kinematics
impl Rpr {
    /// Every in-limit joint vector that puts C at `target` (metres).
    ///
    /// Up to four branches (two θB, each with θA or θA + π), each in every
    /// representation inside the limits (θA = ±π both, when it sits on the
    /// bound). On the z axis θA is free: `free_joint` is `Some(0)` and θA is 0
    /// (see [`ik_all_with_free`](Rpr::ik_all_with_free)). Empty when the target
    /// cannot be reached; [`ik`](Rpr::ik) says why.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`] for NaN or infinite coordinates.
    pub fn ik_all(&self, target: &Point3<f64>) -> Result<IkSolutions<3>> {
        self.ik_all_with_free(target, 0.0)
    }

    /// As [`ik_all`](Rpr::ik_all), with θA = `free_theta_a` (radians) when the target is on the z axis.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`] for NaN or infinite coordinates or a non-finite `free_theta_a`.
    pub fn ik_all_with_free(
        &self,
        target: &Point3<f64>,
        free_theta_a: f64,
    ) -> Result<IkSolutions<3>> {
        let mut out = IkSolutions::default();
        self.ik_all_into(target, free_theta_a, &mut out)?;
        Ok(out)
    }

    /// As [`ik_all_with_free`](Rpr::ik_all_with_free), into `out` (cleared
    /// first), reusing its allocation: the batch path.
    ///
    /// # Errors
    /// As [`ik_all_with_free`](Rpr::ik_all_with_free).
    pub fn ik_all_into(
        &self,
        target: &Point3<f64>,
        free_theta_a: f64,
        out: &mut IkSolutions<3>,
    ) -> Result<()> {
        out.solutions.clear();
        out.free_joint = None;
        check_target(target)?;
        if !free_theta_a.is_finite() {
            return Err(KinError::NonFiniteTarget {
                what: "free theta_a",
                value: free_theta_a,
            });
        }
        let Some(branches) = self.raw_branches(target, free_theta_a, &mut out.free_joint) else {
            return Ok(());
        };
        for raw in branches {
            push_branch(&self.joints, raw, self.tol.limit, &mut out.solutions);
        }
        retain_on_target(
            &self.joints,
            &mut out.solutions,
            target,
            self.tol.reach,
            |q| self.tool_point(q),
        );
        Ok(())
    }

    /// The in-limit solution nearest `current` (joint-space distance); a free
    /// θA keeps its current value.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`]; the errors of [`Kinematics::validate`]
    /// for `current`; [`KinError::Unreachable`] with the distance outside the
    /// workspace when the target's height is out of reach; and
    /// [`KinError::UnreachableInLimits`] naming the joint the nearest branch
    /// would break.
    ///
    /// ```
    /// use rprkin_kin::{KinError, Rpr};
    /// use nalgebra::Point3;
    /// let err = Rpr::default().ik(&Point3::new(1.0, 0.0, 2.5), &[0.0; 3]).unwrap_err();
    /// assert!(matches!(err, KinError::Unreachable { distance, .. } if (distance - 0.5).abs() < 1e-12));
    /// ```
    pub fn ik(&self, target: &Point3<f64>, current: &[f64; 3]) -> Result<IkSolution<3>> {
        validate_joints(&self.joints, current)?;
        let all = self.ik_all_with_free(target, current[0])?;
        match all.nearest(current) {
            Some(q) => Ok(IkSolution {
                q,
                free_joint: all.free_joint,
            }),
            None => Err(self.why_unreachable(target)),
        }
    }

    /// IK of a batch of targets, each answered with its in-limit solution
    /// nearest `current` (a free θA takes `current[0]`).
    ///
    /// Where row `k` (`points[k]`, metres) has a solution, `found[k]` is true
    /// and `out[k]` has the bits of `ik_all_with_free(points[k], current[0])`
    /// followed by [`nearest(current)`](IkSolutions::nearest); elsewhere
    /// (unreachable, outside the limits, or a NaN or infinite value in the
    /// row) `found[k]` is false and `out[k]` is NaN. Returns the number of
    /// rows found.
    ///
    /// Four rows at a time share their SIMD lanes (one lane a row): the
    /// branches' values, their in-limit representations and the choice of
    /// the nearest are worked out for the four at once, with no jump on
    /// the data (the arcsine and `atan2` are `f64`'s own, lane by lane, for
    /// the one-target path's bits). A row with a value beyond 1e100 m, one where a branch has
    /// a second representation (θA on both bounds of its full turn) or a
    /// value on a bound (its tool point is then checked) goes the path a
    /// lone target takes.
    ///
    /// ```
    /// use rprkin_kin::Rpr;
    /// let arm = Rpr::default();
    /// let q = [0.4, 1.2, -0.3];
    /// let p = arm.tool_point(&q);
    /// let points = [[p.x, p.y, p.z], [0.0, 0.0, 9.0]]; // the second out of reach
    /// let (mut out, mut found) = ([[0.0; 3]; 2], [false; 2]);
    /// let n = arm.ik_nearest_rows(&points, &q, &mut out, &mut found)?;
    /// assert_eq!((n, found), (1, [true, false]));
    /// assert!(out[0].iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
    /// assert!(out[1].iter().all(|v| v.is_nan()));
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    ///
    /// # Errors
    /// The errors of [`Kinematics::validate`] for `current`;
    /// [`KinError::InvalidParameter`] when `out` or `found` does not have
    /// one entry a point.
    pub fn ik_nearest_rows(
        &self,
        points: &[[f64; 3]],
        current: &[f64; 3],
        out: &mut [[f64; 3]],
        found: &mut [bool],
    ) -> Result<usize> {
        validate_joints(&self.joints, current)?;
        check_batch_lengths(points.len(), &[("out", out.len()), ("found", found.len())])?;
        Ok(simd_dispatch!(
            |s| self.ik_nearest_rows_in(s, points, current, out, found)
        ))
    }

    /// The work of [`ik_nearest_rows`](Rpr::ik_nearest_rows) on checked
    /// lengths, compiled for `simd`.
    #[inline(always)]
    fn ik_nearest_rows_in<S: Level>(
        &self,
        simd: S,
        points: &[[f64; 3]],
        current: &[f64; 3],
        out: &mut [[f64; 3]],
        found: &mut [bool],
    ) -> usize {
        let mut solutions = IkSolutions::default();
        let group = |k: usize| -> &[[f64; 3]; LANE_ROWS] {
            points[k..k + LANE_ROWS].try_into().expect("a whole group")
        };
        nearest_rows(
            out,
            found,
            |k| {
                group(k)
                    .as_flattened()
                    .iter()
                    .all(|v| v.abs() < LANE_COORD_LIMIT)
            },
            #[inline(always)]
            |k| self.raw_branches_x4(simd, group(k), current),
            |k| {
                self.ik_all_into(&Point3::from(points[k]), current[0], &mut solutions)
                    .ok()
                    .and_then(|()| solutions.nearest(current))
            },
        )
    }

    /// [`raw_branches`](Rpr::raw_branches) of four rows, one SIMD lane a
    /// row, with every lane doing its operations in its order (the arcsine
    /// and the `atan2` by `f64`'s own, lane by lane), so each row has the
    /// bits the one-target path gives it; then each branch's in-limit
    /// values as `push_branch` finds them (`angle_representations` for the
    /// angles, `within_tolerance` for the slider) and their distance from
    /// `current`. The coordinates must be finite and under
    /// [`LANE_COORD_LIMIT`] m.
    #[inline(always)]
    fn raw_branches_x4<S: Level>(
        &self,
        simd: S,
        p: &[[f64; 3]; LANE_ROWS],
        current: &[f64; 3],
    ) -> BranchesX4<S::F, 3> {
        let RprDimensions { l1, l2, .. } = self.dims;
        let column = |i: usize| simd.lanes([p[0][i], p[1][i], p[2][i], p[3][i]]);
        let (x, y) = (column(0), column(1));
        let sp = |v: f64| x.splat(v);
        let minus = |v: S::F| v ^ sp(-0.0);
        let dz = sp(l1) - column(2);
        let reached = sp(l2 + self.tol.reach).simd_ge(dz.abs());
        let sb = (dz / sp(l2)).fast_max(sp(-1.0)).fast_min(sp(1.0));
        let b1 = simd.lanes(sb.to_array().map(f64::asin));
        let b2 = sp(PI) - b1;
        let cb1 = (sp(1.0) - sb * sb).sqrt();
        let r = (x * x + y * y).sqrt();
        let (ya, xa) = (y.to_array(), x.to_array());
        let atan = simd.lanes([0, 1, 2, 3].map(|k| ya[k].atan2(xa[k])));
        let theta = sp(self.tol.axis).simd_ge(r).select(sp(current[0]), atan);
        let back = theta
            .simd_gt(sp(0.0))
            .select(theta - sp(PI), theta + sp(PI));
        let l2cb1 = sp(l2) * cb1;
        let rows = [
            [theta, r - l2cb1, b1],
            [back, minus(r) - l2cb1, b1],
            [theta, r + l2cb1, b2],
            [back, minus(r) + l2cb1, b2],
        ];
        let none = sp(0.0);
        let mut out = BranchesX4::new(none);
        // Each joint as `push_branch` takes it, by its kind (θA and θB
        // revolute, the slider prismatic). A function, not a closure: a
        // closure over lanes was compiled out of line, without AVX2 (every
        // lane operation a call, three times the instructions a row).
        let tol = self.tol.limit;
        let j = &self.joints;
        for (b, [a, s, t]) in rows.into_iter().enumerate() {
            let rep = [
                joint_x4(&j[0], tol, a),
                joint_x4(&j[1], tol, s),
                joint_x4(&j[2], tol, t),
            ];
            out.set(b, reached, &rep, current);
        }
        out
    }

    /// The closed-form envelope of C: z ∈ [l1 − l2, l1 + l2], radius ≤ s_max + l2.
    pub fn envelope(&self) -> WorkspaceEnvelope {
        let RprDimensions { l1, l2, s_max } = self.dims;
        let reach = s_max + l2;
        WorkspaceEnvelope {
            min: Point3::new(-reach, -reach, l1 - l2),
            max: Point3::new(reach, reach, l1 + l2),
            max_radius: reach,
        }
    }

    /// The four limit-free branches, or `None` when the height is out of reach.
    fn raw_branches(
        &self,
        p: &Point3<f64>,
        free_theta_a: f64,
        free: &mut Option<usize>,
    ) -> Option<[[f64; 3]; 4]> {
        let RprDimensions { l1, l2, .. } = self.dims;
        let dz = l1 - p.z;
        if dz.abs() > l2 + self.tol.reach {
            return None;
        }
        let sb = (dz / l2).clamp(-1.0, 1.0);
        let b1 = sb.asin();
        let b2 = PI - b1;
        let cb1 = (1.0 - sb * sb).sqrt();
        let r = (p.x * p.x + p.y * p.y).sqrt();
        let theta = if r <= self.tol.axis {
            *free = Some(0);
            free_theta_a
        } else {
            p.y.atan2(p.x)
        };
        let back = if theta > 0.0 { theta - PI } else { theta + PI };
        // cos(b2) = -cos(b1).
        Some([
            [theta, r - l2 * cb1, b1],
            [back, -r - l2 * cb1, b1],
            [theta, r + l2 * cb1, b2],
            [back, -r + l2 * cb1, b2],
        ])
    }

    fn why_unreachable(&self, p: &Point3<f64>) -> KinError {
        let mut free = None;
        match self.raw_branches(p, 0.0, &mut free) {
            Some(branches) => {
                nearest_violation(&self.joints, p, &branches, |q| self.fk_point_unchecked(q))
            }
            None => {
                let RprDimensions { l1, l2, .. } = self.dims;
                KinError::Unreachable {
                    target: [p.x, p.y, p.z],
                    distance: (l1 - p.z).abs() - l2,
                    detail: format!(
                        "C can only reach heights z in [{:.3}, {:.3}] m (l1 ± l2)",
                        l1 - l2,
                        l1 + l2
                    ),
                }
            }
        }
    }
}

/// # URDF
impl Rpr {
    /// URDF text of this arm, with box visuals as drawn (column 0.1 × 0.1 × l1,
    /// slider bar s_max long ending at the slider tip, link 0.1 × 0.1 × l2).
    ///
    /// A [`SerialChain`](crate::SerialChain) loaded from it has the same joints,
    /// limits and link frames.
    pub fn to_urdf(&self) -> String {
        let RprDimensions { l1, l2, .. } = self.dims;
        let mut u = UrdfWriter::new(
            "rpr",
            "RPR arm exported by rprkin: theta_a about z, s_a along x at height l1, theta_b about y",
        );
        u.links(&self.links, &self.boxes);
        let specs = [
            ("base_link", "column", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ("column", "slider", [0.0, 0.0, l1], [1.0, 0.0, 0.0]),
            ("slider", "arm", [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ];
        for (joint, (parent, child, xyz, axis)) in self.joints.iter().zip(specs) {
            u.joint(&UrdfJoint {
                name: &joint.name,
                kind: joint.kind,
                parent,
                child,
                xyz,
                axis,
                limits: Some(joint.limits),
            });
        }
        u.joint(&UrdfJoint {
            name: "tool_joint",
            kind: JointKind::Fixed,
            parent: "arm",
            child: "tool",
            xyz: [l2, 0.0, 0.0],
            axis: [1.0, 0.0, 0.0],
            limits: None,
        });
        u.finish()
    }
}

impl Kinematics for Rpr {
    fn name(&self) -> &str {
        "rpr"
    }

    fn joints(&self) -> &[Joint] {
        &self.joints
    }

    fn link_names(&self) -> &[String] {
        &self.links
    }

    fn link_visuals(&self) -> &[LinkVisual] {
        &self.boxes
    }

    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        self.tool_pose(&[q[0], q[1], q[2]])
    }

    fn fk_point_unchecked(&self, q: &[f64]) -> Point3<f64> {
        self.tool_point(&[q[0], q[1], q[2]])
    }

    /// Eight rows (`ROWS`) at a time, on the AVX2 path where the CPU has
    /// it: their 16 angles in four groups of SIMD lanes, each lane the same
    /// operations as [`tool_point`](Rpr::tool_point), so every row gets its
    /// bits. A block with an angle beyond the lanes' range (1e5 rad, which
    /// only absurd limits allow) goes one row at a time.
    fn fk_points_into(
        &self,
        qs: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), (usize, KinError)> {
        self.validate_rows(qs)?;
        simd_dispatch!(|s| self.fk_points_in(s, qs, out));
        Ok(())
    }

    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.frames(&[q[0], q[1], q[2]]).to_vec()
    }

    /// θA turns `column` about z, S slides `slider` along the column's x, θB turns `arm` about y.
    fn joint_placements(&self) -> Vec<JointPlacement> {
        vec![
            JointPlacement::own(1, Vector3::z(), false, 0),
            JointPlacement::own(2, Vector3::x(), true, 1),
            JointPlacement::own(3, Vector3::y(), false, 2),
        ]
    }

    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64> {
        let j = self.jacobian_fixed(&[q[0], q[1], q[2]]);
        Matrix6xX::from_column_slice(j.as_slice())
    }

    /// Into `out` without the allocation of
    /// [`jacobian_unchecked`](Kinematics::jacobian_unchecked)'s matrix.
    fn jacobian_into(&self, q: &[f64], out: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        out.copy_from(&self.jacobian_fixed(&[q[0], q[1], q[2]]));
        self.fk_pose_unchecked(q)
    }

    /// Every closed-form branch for a [`IkTarget::Position`] target.
    fn ik_solutions(&self, target: &IkTarget, current: &[f64]) -> Result<IkSolutionSet> {
        validate_joints(&self.joints, current)?;
        let IkTarget::Position(position) = target else {
            return Err(KinError::UnsupportedTarget {
                arm: "rpr".into(),
                target: target.kind(),
                supported: "a position (no pitch, no orientation)",
            });
        };
        let current = [current[0], current[1], current[2]];
        self.ik_all_with_free(position, current[0])?
            .into_set(&current)
            .ok_or_else(|| self.why_unreachable(position))
    }

    fn parameters(&self) -> Vec<Parameter> {
        let d = self.dims;
        Parameter::lengths(&[("l1", d.l1), ("l2", d.l2), ("s_max", d.s_max)])
    }

    fn urdf(&self) -> Option<String> {
        Some(self.to_urdf())
    }

    fn workspace_envelope(&self) -> Option<WorkspaceEnvelope> {
        Some(self.envelope())
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// Rows of every kind: exact targets of in-limit poses (some with θB on
    /// ±π/2, where the two θB branches are one, or the slider on or up to
    /// 2 mm beyond a bound), random points (many out of reach), targets on
    /// and beside the z axis (θA free), in the plane y = 0 (θA on a bound
    /// of its full turn), at heights just beyond l1 ± l2, and rows the
    /// lanes do not take (NaN, infinity, 1e120 m); 4,003 in all so that
    /// the last rows are no whole group.
    fn rows(arm: &Rpr, rng: &mut SmallRng) -> Vec<[f64; 3]> {
        let RprDimensions { l1, l2, .. } = arm.dims;
        (0..4003)
            .map(|k| {
                let mut q: [f64; 3] = std::array::from_fn(|i| {
                    let l = arm.joints[i].limits;
                    rng.random_range(l.lower..=l.upper)
                });
                let l = arm.joints[k % 3].limits;
                match k % 23 {
                    1 => q[2] = FRAC_PI_2,
                    2 => q[2] = -FRAC_PI_2,
                    3 => q[k % 3] = l.lower,
                    4 => q[k % 3] = l.upper,
                    5 => q[1] = l.lower - rng.random_range(0.0..2e-3),
                    6 => q[1] = l.upper + rng.random_range(0.0..2e-3),
                    _ => {}
                }
                let p = arm.tool_point(&q);
                let mut p = [p.x, p.y, p.z];
                match k % 13 {
                    1 => {
                        p = [
                            rng.random_range(-3.5..3.5),
                            rng.random_range(-3.5..3.5),
                            rng.random_range(0.5..2.5),
                        ]
                    }
                    2 => (p[0], p[1]) = (0.0, 0.0),
                    3 => (p[0], p[1]) = (4e-13, -3e-13),
                    4 => p[1] = 0.0,
                    5 => p[2] = l1 + l2 + 5e-10,
                    6 => p[2] = l1 - l2 - 5e-10,
                    7 => p[2] = l1 + l2 + 2e-9,
                    // θA = −π + 5e-10: inside the tolerance of the bound,
                    // so it has a second representation, π + 5e-10.
                    8 => {
                        let rho = p[0].hypot(p[1]);
                        (p[0], p[1]) = (-rho, -5e-10 * rho);
                    }
                    _ => {}
                }
                match k % 401 {
                    5 => p[0] = f64::NAN,
                    6 => p[1] = f64::INFINITY,
                    7 => p[2] = 1e120,
                    8 => p[0] = -1e300,
                    _ => {}
                }
                p
            })
            .collect()
    }

    #[test]
    fn batch_has_the_bits_of_one_target_at_a_time() {
        let mut rng = SmallRng::seed_from_u64(6);
        let narrow = Rpr::default()
            .with_limits([
                JointLimits {
                    lower: -2.0,
                    upper: 2.5,
                },
                JointLimits {
                    lower: 0.2,
                    upper: 2.0,
                },
                JointLimits {
                    lower: -1.0,
                    upper: 1.2,
                },
            ])
            .expect("limits");
        let loose = Rpr::default()
            .with_tolerances(ClosedFormTolerances {
                limit: 1e-3,
                ..ClosedFormTolerances::default()
            })
            .expect("tolerances");
        // θB beyond ±π/2: the second θB branch (π − θB) has solutions, on
        // the z axis too, and a height out of reach (its arcsine clamped
        // to ±π/2) lies inside the limits, not on a bound.
        let wide = Rpr::default()
            .with_limits([
                JointLimits {
                    lower: -PI,
                    upper: PI,
                },
                JointLimits {
                    lower: 0.0,
                    upper: 2.5,
                },
                JointLimits {
                    lower: -2.0,
                    upper: 2.5,
                },
            ])
            .expect("limits");
        for arm in [Rpr::default(), narrow, loose, wide] {
            let points = rows(&arm, &mut rng);
            let n = points.len();
            let mid: [f64; 3] = std::array::from_fn(|i| {
                0.5 * (arm.joints[i].limits.lower + arm.joints[i].limits.upper)
            });
            for current in [mid, [0.3, 1.0, 0.2]] {
                let expected: Vec<Option<[f64; 3]>> = points
                    .iter()
                    .map(|p| {
                        arm.ik_all_with_free(&Point3::from(*p), current[0])
                            .ok()
                            .and_then(|all| all.nearest(&current))
                    })
                    .collect();
                let solved = expected.iter().filter(|e| e.is_some()).count();
                assert!(solved > n / 4 && solved < n, "{solved} of {n} solved");
                let (mut out, mut found) = (vec![[0.0; 3]; n], vec![false; n]);
                let count = arm
                    .ik_nearest_rows(&points, &current, &mut out, &mut found)
                    .expect("valid input");
                assert_eq!(count, solved);
                let (mut base, mut base_found) = (vec![[0.0; 3]; n], vec![false; n]);
                let base_count =
                    arm.ik_nearest_rows_in(Base, &points, &current, &mut base, &mut base_found);
                assert_eq!(base_count, solved);
                for k in 0..n {
                    for (what, q, f) in [
                        ("dispatched", out[k], found[k]),
                        ("baseline", base[k], base_found[k]),
                    ] {
                        match expected[k] {
                            Some(e) => {
                                assert!(f, "{what} row {k}: not found");
                                assert_eq!(
                                    q.map(f64::to_bits),
                                    e.map(f64::to_bits),
                                    "{what} row {k} {:?}",
                                    points[k]
                                );
                            }
                            None => {
                                assert!(
                                    !f && q.iter().all(|v| v.is_nan()),
                                    "{what} row {k}: {q:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn batch_errors_name_the_input() {
        let arm = Rpr::default();
        let points = [[1.0, 0.5, 1.5]; 3];
        let (mut out, mut found) = ([[0.0; 3]; 3], [false; 3]);
        let err = arm
            .ik_nearest_rows(&points, &[0.0, 1.0, 0.0], &mut out[..2], &mut found)
            .expect_err("two output rows for three points");
        assert_eq!(
            err.to_string(),
            "parameter \"out.len()\" = 2 is invalid: one entry a point: 3 points"
        );
        let err = arm
            .ik_nearest_rows(&points, &[0.0, 1.0, 0.0], &mut out, &mut found[..1])
            .expect_err("one found flag for three points");
        assert!(err.to_string().contains("\"found.len()\" = 1"), "{err}");
        let err = arm
            .ik_nearest_rows(&points, &[0.0, -1.0, 0.0], &mut out, &mut found)
            .expect_err("current outside the limits");
        assert!(
            matches!(err, KinError::JointLimit { index: 1, .. }),
            "{err}"
        );
    }
}
