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
    ClosedFormTolerances, IkSolution, IkSolutions, check_closed_form_limits, check_target,
    nearest_violation, positive_length, push_branch, retain_on_target,
};
use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits, validate_joints};
use crate::model::{IkSolutionSet, JointPlacement, Kinematics, Parameter, WorkspaceEnvelope};
use crate::numeric::IkTarget;
use crate::simd::{Base, Level};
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
