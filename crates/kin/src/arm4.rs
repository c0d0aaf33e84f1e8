//! The four-joint arm: a base yaw joint and three parallel pitch joints.
//!
//! Geometry follows the project specification (`docs/conventions.md`, "Arm 2"). Joint 1's
//! axis stands at x = −l1 in the base frame; t2, t3, t4 pitch about
//! horizontal axes, positive raising the link. With
//! `R = l2 cos t2 + l3 cos(t2+t3) + l4 cos(t2+t3+t4)`:
//!
//! ```text
//! P = ( cos t1 · R − l1,  sin t1 · R,  d1 + l2 sin t2 + l3 sin(t2+t3) + l4 sin(t2+t3+t4) )
//! ```
//!
//! and the tool pitch is `φ = t2 + t3 + t4`, measured in the arm's vertical
//! plane from the direction t1 points. The inverse is the source report's
//! algebraic method: t1 from the horizontal position (and t1 + π, reaching
//! backwards over the top with t2 > 90°); subtracting the last link along φ
//! leaves a planar two-link problem for t2, t3 (law of cosines, elbow up and
//! down); t4 = φ − t2 − t3. The report's single `atan2` for t2 is split into
//! `atan2(ny, nx) ∓ atan2(l3 s3, l2 + l3 c3)`, the same angle up to 2π, so
//! that both elbows share their two `atan2` calls.

use std::f64::consts::PI;

use nalgebra::{
    Isometry3, Matrix6xX, Point3, Quaternion, SMatrix, Translation3, Unit, UnitQuaternion, Vector3,
};

use crate::closed::{
    BranchesX4, ClosedFormTolerances, IkSolution, IkSolutions, LANE_COORD_LIMIT, LANE_ROWS,
    Representation, check_batch_lengths, check_closed_form_limits, check_target, mask_set,
    nearest_rows, nearest_violation, on_target, positive_length, push_branch, representation,
    retain_on_target, same_solution,
};
use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits, validate_joints};
use crate::model::{IkSolutionSet, JointPlacement, Kinematics, Parameter};
use crate::numeric::IkTarget;
use crate::simd::Lanes;
use crate::simd::{Base, Level};
use crate::trig::{atan2_n, atan2_x4, reduced_in_lanes, sin_cos, sin_cos_n, sin_cos_x4};
use crate::urdf_out::{UrdfJoint, UrdfWriter};
use crate::visual::{LinkVisual, PALETTE};

/// Dimensions of the four-joint arm, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm4Dimensions {
    /// Height of joint 2 above the base. Default 0.15 m.
    pub d1: f64,
    /// Offset of joint 1's axis: it stands at x = −l1. Default 0.05 m.
    pub l1: f64,
    /// Link 2 (joint 2 to joint 3). Default 0.20 m.
    pub l2: f64,
    /// Link 3 (joint 3 to joint 4). Default 0.30 m.
    pub l3: f64,
    /// Link 4 (joint 4 to the tool point). Default 0.0621 m.
    pub l4: f64,
}

impl Default for Arm4Dimensions {
    fn default() -> Self {
        Arm4Dimensions {
            d1: 0.15,
            l1: 0.05,
            l2: 0.20,
            l3: 0.30,
            l4: 0.0621,
        }
    }
}

/// The four-joint arm in closed form.
///
/// Joints `t1` (yaw about z, default [−180°, 180°]), `t2` ([0°, 180°]),
/// `t3` ([−150°, 150°]), `t4` ([−120°, 120°]), all revolute, in radians.
///
/// ```
/// use rprkin_kin::{Arm4, Kinematics};
/// let arm = Arm4::default();
/// let q = [0.4, 1.0, -0.6, 0.3];
/// let p = arm.fk(&q)?;
/// let all = arm.ik_all(&p, q[1] + q[2] + q[3])?;
/// assert!(all.solutions.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)));
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Arm4 {
    dims: Arm4Dimensions,
    joints: Vec<Joint>,
    links: Vec<String>,
    boxes: Vec<LinkVisual>,
    tol: ClosedFormTolerances,
}

/// A 0.03 m square column from the base to joint 2, then one box per link.
fn boxes(d: &Arm4Dimensions) -> Vec<LinkVisual> {
    let w = 0.03;
    vec![
        LinkVisual::new_box(1, [0.0, 0.0, 0.5 * d.d1], [w, w, d.d1], PALETTE[0]),
        LinkVisual::new_box(2, [0.5 * d.l2, 0.0, 0.0], [d.l2, w, w], PALETTE[1]),
        LinkVisual::new_box(3, [0.5 * d.l3, 0.0, 0.0], [d.l3, w, w], PALETTE[2]),
        LinkVisual::new_box(4, [0.5 * d.l4, 0.0, 0.0], [d.l4, w, w], PALETTE[3]),
    ]
}

fn deg(lo: f64, hi: f64) -> JointLimits {
    JointLimits {
        lower: lo.to_radians(),
        upper: hi.to_radians(),
    }
}

fn default_joints() -> Vec<Joint> {
    vec![
        Joint::new("t1", JointKind::Revolute, deg(-180.0, 180.0)),
        Joint::new("t2", JointKind::Revolute, deg(0.0, 180.0)),
        Joint::new("t3", JointKind::Revolute, deg(-150.0, 150.0)),
        Joint::new("t4", JointKind::Revolute, deg(-120.0, 120.0)),
    ]
}

impl Default for Arm4 {
    fn default() -> Self {
        let dims = Arm4Dimensions::default();
        Arm4 {
            boxes: boxes(&dims),
            dims,
            joints: default_joints(),
            links: ["base_link", "link1", "link2", "link3", "link4", "tool"]
                .map(String::from)
                .to_vec(),
            tol: ClosedFormTolerances::default(),
        }
    }
}

/// The pitch axis in a link frame: −y, so that a positive angle raises the link.
fn pitch_axis() -> Unit<Vector3<f64>> {
    -Vector3::y_axis()
}

/// # Construction
impl Arm4 {
    /// The arm with the given dimensions and the default limits.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] when a length is not a finite number > 0.
    pub fn new(dims: Arm4Dimensions) -> Result<Self> {
        for (name, v) in [
            ("d1", dims.d1),
            ("l1", dims.l1),
            ("l2", dims.l2),
            ("l3", dims.l3),
            ("l4", dims.l4),
        ] {
            positive_length(name, v)?;
        }
        Ok(Arm4 {
            boxes: boxes(&dims),
            dims,
            ..Arm4::default()
        })
    }

    /// The same arm with other joint limits (radians, chain order).
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] when a bound is not finite, lower ≥ upper,
    /// or a range spans more than 2π.
    pub fn with_limits(mut self, limits: [JointLimits; 4]) -> Result<Self> {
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
    pub fn dimensions(&self) -> Arm4Dimensions {
        self.dims
    }

    /// The IK tolerances.
    pub fn tolerances(&self) -> ClosedFormTolerances {
        self.tol
    }
}

/// # Forward kinematics
impl Arm4 {
    /// Tool point P (metres) for `q` (radians), without validation.
    pub fn tool_point(&self, q: &[f64; 4]) -> Point3<f64> {
        simd_dispatch!(|s| self.tool_point_in(s, q))
    }

    /// [`tool_point`](Arm4::tool_point) compiled for `simd`.
    #[inline(always)]
    pub(crate) fn tool_point_in<S: Level>(&self, simd: S, q: &[f64; 4]) -> Point3<f64> {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let ([s1, s2, s23, s234], [c1, c2, c23, c234]) =
            sin_cos_n(simd, [q[0], q[1], q[1] + q[2], q[1] + q[2] + q[3]]);
        let r = l2 * c2 + l3 * c23 + l4 * c234;
        Point3::new(c1 * r - l1, s1 * r, d1 + l2 * s2 + l3 * s23 + l4 * s234)
    }

    /// Tool pitch φ = t2 + t3 + t4 (radians).
    pub fn pitch(q: &[f64; 4]) -> f64 {
        q[1] + q[2] + q[3]
    }

    /// Tool pose: position P, orientation Rz(t1)·Ry(−φ) (the tool's x axis points along the last link).
    pub fn tool_pose(&self, q: &[f64; 4]) -> Isometry3<f64> {
        // As in `fk_point_unchecked`: the array made inside.
        simd_dispatch!(|s| self.tool_pose_in(s, &[q[0], q[1], q[2], q[3]]))
    }

    /// [`tool_pose`](Arm4::tool_pose) compiled for `simd`: the tool point's
    /// four angles and the rotation's two half angles in one batch of sines
    /// and cosines (the position has `tool_point`'s bits).
    #[inline(always)]
    pub(crate) fn tool_pose_in<S: Level>(&self, simd: S, q: &[f64; 4]) -> Isometry3<f64> {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let phi = q[1] + q[2] + q[3];
        let ([s1, s2, s23, s234, sh1, shp], [c1, c2, c23, c234, ch1, chp]) =
            sin_cos_n(simd, [q[0], q[1], q[1] + q[2], phi, 0.5 * q[0], 0.5 * phi]);
        let r = l2 * c2 + l3 * c23 + l4 * c234;
        let p = Vector3::new(c1 * r - l1, s1 * r, d1 + l2 * s2 + l3 * s23 + l4 * s234);
        // Rz(t1)·R−y(φ) as quaternions: (ch1, 0, 0, sh1)·(chp, 0, −shp, 0).
        let rotation = Quaternion::new(ch1 * chp, sh1 * shp, -(ch1 * shp), sh1 * chp);
        Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::new_unchecked(rotation),
        )
    }

    /// Link frames: `base_link`, `link1` (on joint 1's axis, turned by t1),
    /// `link2`, `link3`, `link4` (each at its joint, pitched), `tool` (at P).
    pub fn frames(&self, q: &[f64; 4]) -> [Isometry3<f64>; 6] {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let axis = pitch_axis();
        let link1 = Isometry3::from_parts(
            Translation3::new(-l1, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[0]),
        );
        let link2 =
            link1 * Translation3::new(0.0, 0.0, d1) * UnitQuaternion::from_axis_angle(&axis, q[1]);
        let link3 =
            link2 * Translation3::new(l2, 0.0, 0.0) * UnitQuaternion::from_axis_angle(&axis, q[2]);
        let link4 =
            link3 * Translation3::new(l3, 0.0, 0.0) * UnitQuaternion::from_axis_angle(&axis, q[3]);
        let tool = link4 * Translation3::new(l4, 0.0, 0.0);
        [Isometry3::identity(), link1, link2, link3, link4, tool]
    }

    /// Geometric Jacobian (6 × 4, rows: linear then angular velocity) in closed form.
    pub fn jacobian_fixed(&self, q: &[f64; 4]) -> SMatrix<f64, 6, 4> {
        simd_dispatch!(|s| self.jacobian_in(s, q))
    }

    /// [`jacobian_fixed`](Arm4::jacobian_fixed) compiled for `simd`.
    #[inline(always)]
    pub(crate) fn jacobian_in<S: Level>(&self, simd: S, q: &[f64; 4]) -> SMatrix<f64, 6, 4> {
        let Arm4Dimensions { l2, l3, l4, .. } = self.dims;
        let ([s1, s2, s23, s234], [c1, c2, c23, c234]) =
            sin_cos_n(simd, [q[0], q[1], q[1] + q[2], q[1] + q[2] + q[3]]);
        let r = l2 * c2 + l3 * c23 + l4 * c234;
        // dR/dtj and dZ/dtj for the pitch joints.
        let dr4 = -l4 * s234;
        let dr3 = dr4 - l3 * s23;
        let dr2 = dr3 - l2 * s2;
        let dz4 = l4 * c234;
        let dz3 = dz4 + l3 * c23;
        let dz2 = dz3 + l2 * c2;
        // Pitch axis in the world: −y turned by t1.
        let (ax, ay) = (s1, -c1);
        #[rustfmt::skip]
        let j = SMatrix::<f64, 6, 4>::new(
            -s1 * r, c1 * dr2, c1 * dr3, c1 * dr4,
             c1 * r, s1 * dr2, s1 * dr3, s1 * dr4,
             0.0,    dz2,      dz3,      dz4,
             0.0,    ax,       ax,       ax,
             0.0,    ay,       ay,       ay,
             1.0,    0.0,      0.0,      0.0,
        );
        j
    }
}

/// # Inverse kinematics
impl Arm4 {
    /// Every in-limit joint vector that puts the tool point at `target`
    /// (metres) with pitch `pitch` = t2 + t3 + t4 (radians, any 2π shift).
    ///
    /// Up to four branches (t1 or t1 + π, elbow up or down), each in every
    /// in-limit representation. With the wrist on joint 1's axis, t1 is free:
    /// `free_joint` is `Some(0)` and t1 = 0. Empty when unreachable.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`] for NaN or infinite input.
    pub fn ik_all(&self, target: &Point3<f64>, pitch: f64) -> Result<IkSolutions<4>> {
        self.ik_all_with_free(target, pitch, 0.0)
    }

    /// As [`ik_all`](Arm4::ik_all), with t1 = `free_t1` when it is free.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`] for NaN or infinite input.
    pub fn ik_all_with_free(
        &self,
        target: &Point3<f64>,
        pitch: f64,
        free_t1: f64,
    ) -> Result<IkSolutions<4>> {
        let mut out = IkSolutions::default();
        self.ik_all_into(target, pitch, free_t1, &mut out)?;
        Ok(out)
    }

    /// As [`ik_all_with_free`](Arm4::ik_all_with_free), into `out` (cleared
    /// first), reusing its allocation: the batch path.
    ///
    /// # Errors
    /// As [`ik_all_with_free`](Arm4::ik_all_with_free).
    pub fn ik_all_into(
        &self,
        target: &Point3<f64>,
        pitch: f64,
        free_t1: f64,
        out: &mut IkSolutions<4>,
    ) -> Result<()> {
        out.solutions.clear();
        out.free_joint = None;
        // x · 0 is ±0 for a finite x and NaN otherwise: one test for the
        // five, and each named only when one fails.
        let all = [target.x, target.y, target.z, pitch, free_t1];
        if all.iter().map(|v| v * 0.0).sum::<f64>() != 0.0 {
            check_target(target)?;
            for (what, value) in [("pitch", pitch), ("free t1", free_t1)] {
                if !value.is_finite() {
                    return Err(KinError::NonFiniteTarget { what, value });
                }
            }
        }
        simd_dispatch!(|s| self.ik_all_in(s, target, pitch, free_t1, out));
        Ok(())
    }

    /// The work of [`ik_all_into`](Arm4::ik_all_into) on checked input,
    /// compiled for `simd`.
    #[inline(always)]
    pub(crate) fn ik_all_in<S: Level>(
        &self,
        simd: S,
        target: &Point3<f64>,
        pitch: f64,
        free_t1: f64,
        out: &mut IkSolutions<4>,
    ) {
        let (branches, n, _) = self.raw_branches(simd, target, pitch, free_t1, &mut out.free_joint);
        // The representations of the (up to) four branches in one lane
        // group a joint, lane j branch j; `solutions_of` (`push_branch`
        // joint by joint) only when a branch has a second one.
        let set_bits = f64::from_bits(u64::MAX);
        let mut keep = simd.lanes([0, 1, 2, 3].map(|j| if j < n { set_bits } else { 0.0 }));
        let (mut second, mut bound) = (keep.splat(0.0), keep.splat(0.0));
        let mut value = [[0.0; 4]; 4];
        for (i, v) in value.iter_mut().enumerate() {
            let rep = representation(
                &self.joints[i].limits,
                self.tol.limit,
                simd.lanes(branches.map(|b| b[i])),
            );
            keep = keep & rep.inside;
            second = second | rep.second;
            bound = bound | rep.on_bound;
            *v = rep.value.to_array();
        }
        if mask_set(keep & second).contains(&true) {
            self.solutions_of(&branches[..n], target, &mut out.solutions);
            return;
        }
        let (keep, bound) = (mask_set(keep), mask_set(bound));
        // `push_branch`'s list without duplicates (`pushed`), and of it the
        // solutions `retain_on_target` keeps (`kept`: those on a bound only
        // when their tool point is on the target), written out once.
        let (mut pushed, mut kept) = ([[0.0; 4]; 4], [[0.0; 4]; 4]);
        let (mut n_pushed, mut n_kept) = (0, 0);
        for j in 0..4 {
            if !keep[j] {
                continue;
            }
            let q = [value[0][j], value[1][j], value[2][j], value[3][j]];
            if pushed[..n_pushed].iter().any(|s| same_solution(s, &q)) {
                continue;
            }
            pushed[n_pushed] = q;
            n_pushed += 1;
            if !bound[j] || on_target(&self.tool_point_in(Base, &q), target, self.tol.reach) {
                kept[n_kept] = q;
                n_kept += 1;
            }
        }
        out.solutions.extend_from_slice(&kept[..n_kept]);
    }

    /// Every in-limit representation of the limit-free `branches`, checked
    /// against `target`, into `solutions` (empty on entry): the step after
    /// `raw_branches`, shared by the one-target and the batch paths.
    #[inline(always)]
    fn solutions_of(
        &self,
        branches: &[[f64; 4]],
        target: &Point3<f64>,
        solutions: &mut Vec<[f64; 4]>,
    ) {
        for raw in branches {
            push_branch(&self.joints, *raw, self.tol.limit, solutions);
        }
        retain_on_target(
            &self.joints,
            solutions,
            target,
            self.tol.reach,
            // `Vec::retain` compiles this closure out of line, where AVX2
            // lanes would cost a call an operation: the baseline lanes,
            // which give the same bits.
            |q| self.tool_point_in(Base, q),
        );
    }

    /// IK of a batch of targets, each answered with its in-limit solution
    /// nearest `current` (a free t1 takes `current[0]`).
    ///
    /// Row `k` is `points[k]` (metres) with pitch `pitches[k]` (radians).
    /// Where it has a solution, `found[k]` is true and `out[k]` has the bits
    /// of `ik_all_with_free(points[k], pitches[k], current[0])` followed by
    /// [`nearest(current)`](IkSolutions::nearest); elsewhere (unreachable,
    /// outside the limits, or a NaN or infinite value in the row) `found[k]`
    /// is false and `out[k]` is NaN. Returns the number of rows found.
    ///
    /// Four rows at a time share their SIMD lanes (one lane a row): one
    /// batch of sines and cosines for four pitches and seven of `atan2` for
    /// four rows' eight angles each, where one row alone fills a lane group
    /// of sines and cosines with a single pitch. A group with a value beyond
    /// 1e100 m or a pitch beyond the lanes' 1e5 rad goes row by row, the
    /// path a lone target takes.
    ///
    /// ```
    /// use rprkin_kin::{Arm4, Kinematics};
    /// let arm = Arm4::default();
    /// let q = [0.4, 1.0, -0.6, 0.3];
    /// let p = arm.tool_point(&q);
    /// let points = [[p.x, p.y, p.z], [5.0, 0.0, 0.0]]; // the second out of reach
    /// let pitches = [Arm4::pitch(&q), 0.0];
    /// let (mut out, mut found) = ([[0.0; 4]; 2], [false; 2]);
    /// let n = arm.ik_nearest_rows(&points, &pitches, &q, &mut out, &mut found)?;
    /// assert_eq!((n, found), (1, [true, false]));
    /// assert!(out[0].iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
    /// assert!(out[1].iter().all(|v| v.is_nan()));
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    ///
    /// # Errors
    /// The errors of [`Kinematics::validate`] for `current`;
    /// [`KinError::InvalidParameter`] when `pitches`, `out` or `found` does
    /// not have one entry a point.
    pub fn ik_nearest_rows(
        &self,
        points: &[[f64; 3]],
        pitches: &[f64],
        current: &[f64; 4],
        out: &mut [[f64; 4]],
        found: &mut [bool],
    ) -> Result<usize> {
        validate_joints(&self.joints, current)?;
        check_batch_lengths(
            points.len(),
            &[
                ("pitches", pitches.len()),
                ("out", out.len()),
                ("found", found.len()),
            ],
        )?;
        Ok(simd_dispatch!(|s| self.ik_nearest_rows_in(
            s, points, pitches, current, out, found
        )))
    }

    /// The work of [`ik_nearest_rows`](Arm4::ik_nearest_rows) on checked
    /// lengths, compiled for `simd`.
    #[inline(always)]
    fn ik_nearest_rows_in<S: Level>(
        &self,
        simd: S,
        points: &[[f64; 3]],
        pitches: &[f64],
        current: &[f64; 4],
        out: &mut [[f64; 4]],
        found: &mut [bool],
    ) -> usize {
        let mut solutions = IkSolutions::default();
        let group = |k: usize| -> (&[[f64; 3]; LANE_ROWS], &[f64; LANE_ROWS]) {
            let p = points[k..k + LANE_ROWS].try_into().expect("a whole group");
            let pitch = pitches[k..k + LANE_ROWS].try_into().expect("a whole group");
            (p, pitch)
        };
        nearest_rows(
            out,
            found,
            |k| {
                let (p, pitch) = group(k);
                p.as_flattened().iter().all(|v| v.abs() < LANE_COORD_LIMIT)
                    && pitch.iter().all(|v| reduced_in_lanes(*v))
            },
            #[inline(always)]
            |k| {
                let (p, pitch) = group(k);
                self.raw_branches_x4(simd, p, pitch, current)
            },
            |k| {
                self.ik_all_into(
                    &Point3::from(points[k]),
                    pitches[k],
                    current[0],
                    &mut solutions,
                )
                .ok()
                .and_then(|()| solutions.nearest(current))
            },
        )
    }

    /// [`raw_branches`](Arm4::raw_branches) of four rows, one SIMD lane a
    /// row: every lane does the operations of `raw_branches` in its order,
    /// so each row has the bits the one-target path gives it. Then, also in
    /// the lanes, what `push_branch` and `nearest` work out from them: each
    /// joint's first in-limit representation (the operations of
    /// `angle_representations`), whether a branch has one for every joint,
    /// whether it sits on a bound, and its squared distance from `current`.
    /// The inputs must be finite, under [`LANE_COORD_LIMIT`] m and the
    /// lanes' reduction limit in pitch (then no intermediate overflows and
    /// no lane leaves the kernels' range).
    #[inline(always)]
    fn raw_branches_x4<S: Level>(
        &self,
        simd: S,
        p: &[[f64; 3]; LANE_ROWS],
        phi: &[f64; LANE_ROWS],
        current: &[f64; 4],
    ) -> BranchesX4<S::F, 4> {
        let free_t1 = current[0];
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let column = |i: usize| simd.lanes([p[0][i], p[1][i], p[2][i], p[3][i]]);
        let phi = simd.lanes(*phi);
        let sp = |v: f64| phi.splat(v);
        let minus = |v: S::F| v ^ sp(-0.0);
        let px = column(0) + sp(l1);
        let py = column(1);
        let r = (px * px + py * py).sqrt();
        let (sphi, cphi) = sin_cos_x4(phi);
        let ny = column(2) - sp(d1) - sp(l4) * sphi;
        let nx = [r - sp(l4) * cphi, minus(r) - sp(l4) * cphi];
        let k = 2.0 * l2 * l3;
        let mut reached = [sp(0.0); 2];
        let mut t3 = [sp(0.0); 2];
        let mut beta = [sp(0.0); 2];
        let mut gamma = [sp(0.0); 2];
        for b in 0..2 {
            let d2 = nx[b] * nx[b] + ny * ny;
            let dist = d2.sqrt();
            let outside = (dist - sp(l2 + l3)).fast_max(sp((l2 - l3).abs()) - dist);
            reached[b] = sp(self.tol.reach).simd_ge(outside);
            let c = (d2 - sp(l2 * l2) - sp(l3 * l3))
                .fast_max(sp(-k))
                .fast_min(sp(k));
            let s = ((sp(k) - c) * (sp(k) + c)).sqrt();
            let s = sp(STRAIGHT_ELBOW * k).simd_ge(s).select(sp(0.0), s);
            t3[b] = atan2_x4(s, c);
            beta[b] = atan2_x4(s, sp(2.0 * l2 * l2) + c);
            gamma[b] = atan2_x4(ny, nx[b]);
        }
        let free = sp(self.tol.axis).simd_ge(r);
        let t1 = free.select(sp(free_t1), atan2_x4(py, px));
        let t1_back = t1.simd_gt(sp(0.0)).select(t1 - sp(PI), t1 + sp(PI));
        let none = sp(0.0);
        let mut out = BranchesX4::new(none);
        for (b, t1b) in [t1, t1_back].into_iter().enumerate() {
            let (down, up) = (gamma[b] - beta[b], gamma[b] + beta[b]);
            let rows = [
                [t1b, down, t3[b], phi - down - t3[b]],
                [t1b, up, minus(t3[b]), phi - up + t3[b]],
            ];
            for (e, row) in rows.into_iter().enumerate() {
                let mut reps = [0, 1, 2, 3].map(|_| Representation {
                    value: none,
                    inside: none,
                    second: none,
                    on_bound: none,
                });
                for (i, (rep, angle)) in reps.iter_mut().zip(row).enumerate() {
                    *rep = representation(&self.joints[i].limits, self.tol.limit, angle);
                }
                out.set(2 * b + e, reached[b], &reps, current);
            }
        }
        out
    }

    /// The in-limit solution nearest `current`; a free t1 keeps its current value.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`]; the errors of [`Kinematics::validate`]
    /// for `current`; [`KinError::Unreachable`] with the distance outside the
    /// workspace (for this pitch); [`KinError::UnreachableInLimits`] naming the
    /// joint the nearest branch would break.
    pub fn ik(
        &self,
        target: &Point3<f64>,
        pitch: f64,
        current: &[f64; 4],
    ) -> Result<IkSolution<4>> {
        validate_joints(&self.joints, current)?;
        let all = self.ik_all_with_free(target, pitch, current[0])?;
        if let Some(q) = all.nearest(current) {
            return Ok(IkSolution {
                q,
                free_joint: all.free_joint,
            });
        }
        Err(self.why_unreachable(target, pitch, current[0]))
    }

    /// Why no in-limit solution exists: the distance outside the workspace, or the limit the nearest branch breaks.
    fn why_unreachable(&self, target: &Point3<f64>, pitch: f64, free_t1: f64) -> KinError {
        let mut free = None;
        let (branches, n, distance) = self.raw_branches(Base, target, pitch, free_t1, &mut free);
        if n > 0 {
            return nearest_violation(&self.joints, target, &branches[..n], |q| {
                self.fk_point_unchecked(q)
            });
        }
        let Arm4Dimensions { l2, l3, l4, .. } = self.dims;
        KinError::Unreachable {
            target: [target.x, target.y, target.z],
            distance,
            detail: format!(
                "with pitch {:.3} rad the wrist, {l4} m back along the tool, must lie {:.3} to {:.3} m from joint 2",
                pitch,
                (l2 - l3).abs(),
                l2 + l3
            ),
        }
    }

    /// Limit-free branches (count in the second field) and, when there are
    /// none, the distance of the target outside the workspace.
    #[inline(always)]
    fn raw_branches<S: Level>(
        &self,
        simd: S,
        p: &Point3<f64>,
        phi: f64,
        free_t1: f64,
        free: &mut Option<usize>,
    ) -> ([[f64; 4]; 4], usize, f64) {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let px = p.x + l1;
        let py = p.y;
        let r = (px * px + py * py).sqrt();
        let (sphi, cphi) = sin_cos(simd, phi);
        let ny = p.z - d1 - l4 * sphi;
        // The wrist's planar position for t1 and for t1 + π (ρ = ±r).
        let nx = [r - l4 * cphi, -r - l4 * cphi];
        // Every angle in one batch of eight atan2 (two SIMD groups), lanes:
        // 0: t1, 1–2: each branch's γ = atan2(ny, nx), 3: unused,
        // 4–7: each branch's t3 and β. One call rather than two (the first
        // four need no square root and could start earlier) measured
        // ik_all_into 89.3 -> 84.0 ns: one finiteness check, and the two
        // groups interleaved. (A non-finite lane, only for a target beyond
        // about 1e154 m, which no branch reaches, sends all eight to std.)
        let mut ys = [py, ny, ny, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut xs = [px, nx[0], nx[1], 1.0, 1.0, 1.0, 1.0, 1.0];
        // The law of cosines scaled by k = 2·l2·l3, so that no division sits
        // on the chain: c = k·cos t3, s = k·sin t3 = √((k − c)(k + c)), and
        // t3 = atan2(s, c), β = atan2(l3 sin t3, l2 + l3 cos t3) =
        // atan2(s, 2·l2² + c) (both scaled by k/l3 > 0).
        let k = 2.0 * l2 * l3;
        let mut reached = [false; 2];
        let mut distance = f64::INFINITY;
        for b in 0..2 {
            let d2 = nx[b] * nx[b] + ny * ny;
            let dist = d2.sqrt();
            let outside = (dist - (l2 + l3)).max((l2 - l3).abs() - dist);
            // Which branches reach is random across a batch: rather than
            // branch on it, an unreached one is worked out too (its clamped
            // values are finite) and left out at the end.
            reached[b] = outside <= self.tol.reach;
            distance = if reached[b] {
                distance
            } else {
                distance.min(outside)
            };
            let c = (d2 - l2 * l2 - l3 * l3).clamp(-k, k);
            // Within STRAIGHT_ELBOW of a straight (or folded) elbow the two
            // elbow branches are one posture: the tool moves by about
            // l2·l3·s3²/(2(l2 + l3)) when s3 is snapped to 0 (< 1e-13 m).
            let s = ((k - c) * (k + c)).sqrt();
            let s = if s <= STRAIGHT_ELBOW * k { 0.0 } else { s };
            (ys[4 + 2 * b], xs[4 + 2 * b]) = (s, c);
            (ys[5 + 2 * b], xs[5 + 2 * b]) = (s, 2.0 * l2 * l2 + c);
        }
        let angles = atan2_n(simd, ys, xs);
        let t1 = if r <= self.tol.axis {
            *free = Some(0);
            free_t1
        } else {
            angles[0]
        };
        let t1_back = if t1 > 0.0 { t1 - PI } else { t1 + PI };
        let mut out = [[0.0; 4]; 4];
        let mut n = 0;
        for (b, t1b) in [t1, t1_back].into_iter().enumerate() {
            let (gamma, t3, beta) = (angles[1 + b], angles[4 + 2 * b], angles[5 + 2 * b]);
            // t2 = γ ∓ β for the elbow with t3 = ±|t3|; written either way,
            // kept (n moved on) only when the branch reaches.
            out[n] = [t1b, gamma - beta, t3, phi - (gamma - beta) - t3];
            out[n + 1] = [t1b, gamma + beta, -t3, phi - (gamma + beta) + t3];
            n += 2 * usize::from(reached[b]);
        }
        (out, n, distance)
    }
}

impl Arm4 {
    /// The work of `fk_points_into` on checked rows, compiled for `simd`.
    #[inline(always)]
    pub(crate) fn fk_points_in<S: Level>(&self, simd: S, qs: &[f64], out: &mut [f64]) {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let mut rows = qs.chunks_exact(4 * ROWS);
        let mut points = out.chunks_exact_mut(3 * ROWS);
        for (q, o) in (&mut rows).zip(&mut points) {
            let mut angles = [0.0; 4 * ROWS];
            for r in 0..ROWS {
                let q = &q[4 * r..4 * r + 4];
                angles[r] = q[0];
                angles[ROWS + r] = q[1];
                angles[2 * ROWS + r] = q[1] + q[2];
                angles[3 * ROWS + r] = q[1] + q[2] + q[3];
            }
            if !angles.iter().all(|a| reduced_in_lanes(*a)) {
                for (q, o) in q.chunks_exact(4).zip(o.chunks_exact_mut(3)) {
                    let p = self.tool_point_in(simd, &[q[0], q[1], q[2], q[3]]);
                    o.copy_from_slice(&[p.x, p.y, p.z]);
                }
                continue;
            }
            let (s, c) = sin_cos_n(simd, angles);
            for r in 0..ROWS {
                let (s1, s2, s23, s234) = (s[r], s[ROWS + r], s[2 * ROWS + r], s[3 * ROWS + r]);
                let (c1, c2, c23, c234) = (c[r], c[ROWS + r], c[2 * ROWS + r], c[3 * ROWS + r]);
                let reach = l2 * c2 + l3 * c23 + l4 * c234;
                o[3 * r..3 * r + 3].copy_from_slice(&[
                    c1 * reach - l1,
                    s1 * reach,
                    d1 + l2 * s2 + l3 * s23 + l4 * s234,
                ]);
            }
        }
        for (q, o) in rows
            .remainder()
            .chunks_exact(4)
            .zip(points.into_remainder().chunks_exact_mut(3))
        {
            let p = self.tool_point_in(simd, &[q[0], q[1], q[2], q[3]]);
            o.copy_from_slice(&[p.x, p.y, p.z]);
        }
    }
}

/// Rows of a batch worked on together by `fk_points_into`. Criterion, 10,000
/// rows: 202–214 µs with eight, 204–210 with sixteen, 225–227 with four,
/// 259–266 with two.
const ROWS: usize = 8;

/// |sin t3| below which the elbow counts as straight (or folded) and the two
/// elbow branches as one solution.
const STRAIGHT_ELBOW: f64 = 1e-6;

/// # URDF
impl Arm4 {
    /// URDF text of this arm, with box visuals (a column to joint 2 and one box per link).
    pub fn to_urdf(&self) -> String {
        let Arm4Dimensions { d1, l1, l2, l3, l4 } = self.dims;
        let mut u = UrdfWriter::new(
            "arm4",
            "Four-joint arm exported by rprkin: t1 about z at x = -l1, t2..t4 pitch about -y (positive raises)",
        );
        u.links(&self.links, &self.boxes);
        let origins = [
            [-l1, 0.0, 0.0],
            [0.0, 0.0, d1],
            [l2, 0.0, 0.0],
            [l3, 0.0, 0.0],
        ];
        let axes = [
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, -1.0, 0.0],
        ];
        for i in 0..4 {
            let joint = &self.joints[i];
            u.joint(&UrdfJoint {
                name: &joint.name,
                kind: joint.kind,
                parent: &self.links[i],
                child: &self.links[i + 1],
                xyz: origins[i],
                axis: axes[i],
                limits: Some(joint.limits),
            });
        }
        u.joint(&UrdfJoint {
            name: "tool_joint",
            kind: JointKind::Fixed,
            parent: "link4",
            child: "tool",
            xyz: [l4, 0.0, 0.0],
            axis: [1.0, 0.0, 0.0],
            limits: None,
        });
        u.finish()
    }
}

impl Kinematics for Arm4 {
    fn name(&self) -> &str {
        "arm4"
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
        // As in `fk_point_unchecked` (30 -> 21 ns).
        simd_dispatch!(|s| self.tool_pose_in(s, &[q[0], q[1], q[2], q[3]]))
    }

    fn fk_point_unchecked(&self, q: &[f64]) -> Point3<f64> {
        // The array is made inside the dispatched code: made before it, its
        // two 8-byte stores meet the AVX code's 16-byte load, which cannot
        // be forwarded from them (38 ns a checked FK instead of 16).
        simd_dispatch!(|s| self.tool_point_in(s, &[q[0], q[1], q[2], q[3]]))
    }

    /// Eight rows (`ROWS`) at a time: their angles in groups of four SIMD lanes,
    /// each lane the same operations as [`tool_point`](Arm4::tool_point), with
    /// that many rows' work in flight instead of one. The bits are
    /// `tool_point`'s row by row: a block with an angle beyond the lanes'
    /// range (1e5 rad, which only absurd limits allow) goes one row at a time.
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
        self.frames(&[q[0], q[1], q[2], q[3]]).to_vec()
    }

    /// t1 turns `link1` about z; t2, t3, t4 pitch `link2`, `link3`, `link4` about −y.
    fn joint_placements(&self) -> Vec<JointPlacement> {
        let pitch = pitch_axis().into_inner();
        vec![
            JointPlacement::own(1, Vector3::z(), false, 0),
            JointPlacement::own(2, pitch, false, 1),
            JointPlacement::own(3, pitch, false, 2),
            JointPlacement::own(4, pitch, false, 3),
        ]
    }

    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64> {
        // As in `fk_point_unchecked`.
        let j = simd_dispatch!(|s| self.jacobian_in(s, &[q[0], q[1], q[2], q[3]]));
        Matrix6xX::from_column_slice(j.as_slice())
    }

    /// Into `out` without the allocation of
    /// [`jacobian_unchecked`](Kinematics::jacobian_unchecked)'s matrix, in
    /// one dispatch (the batch path).
    fn jacobian_into(&self, q: &[f64], out: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        simd_dispatch!(|s| {
            let q = [q[0], q[1], q[2], q[3]];
            out.copy_from(&self.jacobian_in(s, &q));
            self.tool_pose_in(s, &q)
        })
    }

    /// Every closed-form branch for a [`IkTarget::PositionPitch`] target.
    fn ik_solutions(&self, target: &IkTarget, current: &[f64]) -> Result<IkSolutionSet> {
        validate_joints(&self.joints, current)?;
        let IkTarget::PositionPitch { position, pitch } = target else {
            return Err(KinError::UnsupportedTarget {
                arm: "arm4".into(),
                target: target.kind(),
                supported: "a position and a tool pitch",
            });
        };
        let current = [current[0], current[1], current[2], current[3]];
        self.ik_all_with_free(position, *pitch, current[0])?
            .into_set(&current)
            .ok_or_else(|| self.why_unreachable(position, *pitch, current[0]))
    }

    fn tool_pitch(&self, q: &[f64]) -> Option<f64> {
        Some(q[1] + q[2] + q[3])
    }

    fn parameters(&self) -> Vec<Parameter> {
        let d = self.dims;
        Parameter::lengths(&[
            ("d1", d.d1),
            ("l1", d.l1),
            ("l2", d.l2),
            ("l3", d.l3),
            ("l4", d.l4),
        ])
    }

    fn urdf(&self) -> Option<String> {
        Some(self.to_urdf())
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// Rows of every kind: exact targets of in-limit poses (some with a
    /// straight elbow, some with the pitch shifted by 2π), random points
    /// (most out of reach), targets on and beside joint 1's axis (t1 free),
    /// in the plane y = 0 (t1 on a bound of a full turn), poses on and just
    /// beyond a bound, and rows
    /// the lanes do not take (NaN, infinity, 1e120 m, a pitch of 2e5 rad),
    /// 4,003 in all so that the last rows are no whole group.
    fn rows(arm: &Arm4, rng: &mut SmallRng) -> (Vec<[f64; 3]>, Vec<f64>) {
        let (mut points, mut pitches) = (Vec::new(), Vec::new());
        for k in 0..4003 {
            let q: [f64; 4] = std::array::from_fn(|i| {
                let l = arm.joints[i].limits;
                rng.random_range(l.lower..=l.upper)
            });
            // A straight elbow, one just beyond STRAIGHT_ELBOW, and a
            // folded one (in the limits of `folded` below).
            let mut q = match k % 17 {
                0 => [q[0], q[1], 0.0, q[3]],
                1 => [q[0], q[1], 1e-5, q[3]],
                2 => [q[0], q[1], -PI, q[3]],
                _ => q,
            };
            // A pitch joint on a bound, or up to 2 mrad beyond it (inside
            // a tolerance of 1e-3 rad, a solution clamped onto the bound
            // that misses the target, or one that does not).
            let i = 1 + k % 3;
            let l = arm.joints[i].limits;
            match k % 19 {
                2 => q[i] = l.lower,
                3 => q[i] = l.upper,
                4 => q[i] = l.lower - rng.random_range(0.0..2e-3),
                5 => q[i] = l.upper + rng.random_range(0.0..2e-3),
                _ => {}
            }
            let p = arm.tool_point(&q);
            let (mut point, mut pitch) = ([p.x, p.y, p.z], Arm4::pitch(&q));
            match k % 13 {
                1 => point = std::array::from_fn(|_| rng.random_range(-0.7..0.7)),
                2 => pitch += TAU_SHIFTS[k % 3],
                3 => (point[0], point[1]) = (-arm.dims.l1, 0.0),
                // Within the axis tolerance (1e-12 m) of joint 1's axis, not on it.
                4 => (point[0], point[1]) = (-arm.dims.l1 + 4e-13, 3e-13),
                // t1 = 0 or π, on the bounds of a full turn: two representations.
                5 => point[1] = 0.0,
                _ => {}
            }
            match k % 401 {
                5 => point[0] = f64::NAN,
                6 => pitch = f64::INFINITY,
                7 => point[2] = 1e120,
                8 => pitch = 2e5,
                9 => point[1] = -1e300,
                _ => {}
            }
            points.push(point);
            pitches.push(pitch);
        }
        (points, pitches)
    }

    const TAU_SHIFTS: [f64; 3] = [std::f64::consts::TAU, -std::f64::consts::TAU, 4.0 * PI];

    /// One target at a time: `ik_all_with_free`, then `nearest`.
    fn one_at_a_time(
        arm: &Arm4,
        points: &[[f64; 3]],
        pitches: &[f64],
        current: &[f64; 4],
    ) -> Vec<Option<[f64; 4]>> {
        points
            .iter()
            .zip(pitches)
            .map(|(p, &pitch)| {
                arm.ik_all_with_free(&Point3::from(*p), pitch, current[0])
                    .ok()
                    .and_then(|all| all.nearest(current))
            })
            .collect()
    }

    #[test]
    fn batch_has_the_bits_of_one_target_at_a_time() {
        let mut rng = SmallRng::seed_from_u64(4);
        let narrow = Arm4::default()
            .with_limits([
                deg(-90.0, 170.0),
                deg(10.0, 120.0),
                deg(-150.0, 0.0),
                deg(-60.0, 60.0),
            ])
            .expect("limits");
        let loose = Arm4::default()
            .with_tolerances(ClosedFormTolerances {
                limit: 1e-3,
                ..ClosedFormTolerances::default()
            })
            .expect("tolerances");
        // Wide pitch joints, no full turn: with the elbow folded (t3 = −π,
        // β = π as l2 < l3) the two elbow branches are the same posture,
        // their values for joints 2 and 4 worked out 2π apart and shifted
        // onto one another, so they can differ in their last bits.
        let wide = JointLimits {
            lower: -3.2,
            upper: 3.0,
        };
        let folded = Arm4::default()
            .with_limits([deg(-180.0, 180.0), wide, wide, wide])
            .expect("limits");
        for arm in [Arm4::default(), narrow, loose, folded] {
            let (points, pitches) = rows(&arm, &mut rng);
            let n = points.len();
            for current in [arm.mid(), [0.3, 0.4, -0.5, 0.2]] {
                let expected = one_at_a_time(&arm, &points, &pitches, &current);
                let solved = expected.iter().filter(|e| e.is_some()).count();
                assert!(solved > n / 2 && solved < n, "{solved} of {n} solved");
                let (mut out, mut found) = (vec![[0.0; 4]; n], vec![false; n]);
                let count = arm
                    .ik_nearest_rows(&points, &pitches, &current, &mut out, &mut found)
                    .expect("valid input");
                assert_eq!(count, solved);
                let (mut base, mut base_found) = (vec![[0.0; 4]; n], vec![false; n]);
                let base_count = arm.ik_nearest_rows_in(
                    Base,
                    &points,
                    &pitches,
                    &current,
                    &mut base,
                    &mut base_found,
                );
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
                                    "{what} row {k}"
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

    /// `ik_all_with_free` (its representations in lanes) against
    /// `push_branch` and `retain_on_target` joint by joint, on the same
    /// limit-free branches.
    #[test]
    fn one_target_has_the_solutions_of_push_branch() {
        let mut rng = SmallRng::seed_from_u64(5);
        let loose = Arm4::default()
            .with_tolerances(ClosedFormTolerances {
                limit: 1e-3,
                ..ClosedFormTolerances::default()
            })
            .expect("tolerances");
        let (mut two, mut several) = (0, 0);
        for arm in [Arm4::default(), loose] {
            let (points, pitches) = rows(&arm, &mut rng);
            for (p, &pitch) in points.iter().zip(&pitches) {
                let target = Point3::from(*p);
                let free = rng.random_range(-3.0..3.0);
                let Ok(got) = arm.ik_all_with_free(&target, pitch, free) else {
                    continue;
                };
                let mut want = IkSolutions::default();
                let (branches, n, _) =
                    arm.raw_branches(Base, &target, pitch, free, &mut want.free_joint);
                arm.solutions_of(&branches[..n], &target, &mut want.solutions);
                assert_eq!(got.free_joint, want.free_joint, "{p:?} {pitch}");
                assert_eq!(
                    got.solutions
                        .as_flattened()
                        .iter()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>(),
                    want.solutions
                        .as_flattened()
                        .iter()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>(),
                    "{p:?} {pitch}"
                );
                several += usize::from(got.len() > 1);
                two += usize::from(got.len() > n);
            }
        }
        // Rows with several branches, and with a second representation.
        assert!(several > 1000 && two > 10, "{several} {two}");
    }

    impl Arm4 {
        fn mid(&self) -> [f64; 4] {
            std::array::from_fn(|i| {
                0.5 * (self.joints[i].limits.lower + self.joints[i].limits.upper)
            })
        }
    }

    #[test]
    fn batch_errors_name_the_input() {
        let arm = Arm4::default();
        let points = [[0.3, 0.0, 0.2]; 3];
        let (mut out, mut found) = ([[0.0; 4]; 3], [false; 3]);
        let err = arm
            .ik_nearest_rows(
                &points,
                &[0.0; 2],
                &[0.0, 1.0, 0.0, 0.0],
                &mut out,
                &mut found,
            )
            .expect_err("two pitches for three points");
        assert_eq!(
            err.to_string(),
            "parameter \"pitches.len()\" = 2 is invalid: one entry a point: 3 points"
        );
        let err = arm
            .ik_nearest_rows(
                &points,
                &[0.0; 3],
                &[0.0, 1.0, 0.0, 0.0],
                &mut out[..1],
                &mut found,
            )
            .expect_err("one output row for three points");
        assert!(err.to_string().contains("\"out.len()\" = 1"), "{err}");
        let err = arm
            .ik_nearest_rows(
                &points,
                &[0.0; 3],
                &[0.0, -1.0, 0.0, 0.0],
                &mut out,
                &mut found,
            )
            .expect_err("current outside the limits");
        assert!(
            matches!(err, KinError::JointLimit { index: 1, .. }),
            "{err}"
        );
    }
}
