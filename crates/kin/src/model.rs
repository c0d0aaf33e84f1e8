//! The interface every arm offers: joints, forward kinematics, Jacobian,
//! inverse kinematics, and what the arm says about itself.

use nalgebra::{Isometry3, Matrix6xX, Point3, Vector3};

use crate::error::Result;
use crate::joint::{Joint, Unit, validate_joints};
use crate::numeric::{IkTarget, NumericIkOptions};
use crate::visual::LinkVisual;

/// Every inverse-kinematics solution an arm found for one target, and which is nearest.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolutionSet {
    /// The joint vectors, each inside the limits (never empty).
    pub solutions: Vec<Vec<f64>>,
    /// Index into `solutions` of the one nearest the current configuration
    /// (Euclidean joint-space distance, no wrapping).
    pub nearest: usize,
    /// A joint the target does not determine (it kept its current value).
    pub free_joint: Option<usize>,
    /// Whether the solutions are every closed-form branch (`true`) or one numeric answer.
    pub closed_form: bool,
}

impl IkSolutionSet {
    /// The nearest solution.
    pub fn nearest_solution(&self) -> &[f64] {
        &self.solutions[self.nearest]
    }
}

/// A named dimension of an arm (a link length), for recordings and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name, for example `"l1"`.
    pub name: &'static str,
    /// Value in `unit`.
    pub value: f64,
    /// Unit of the value.
    pub unit: Unit,
}

impl Parameter {
    /// Lengths in metres, by name.
    pub fn lengths(named: &[(&'static str, f64)]) -> Vec<Parameter> {
        named
            .iter()
            .map(|&(name, value)| Parameter {
                name,
                value,
                unit: Unit::Metre,
            })
            .collect()
    }
}

/// A closed-form bound of the tool point's workspace, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceEnvelope {
    /// Lower corner of the box that holds every reachable tool point.
    pub min: Point3<f64>,
    /// Upper corner.
    pub max: Point3<f64>,
    /// Largest horizontal distance from the base's z axis.
    pub max_radius: f64,
}

/// How a movable joint sits among an arm's link frames (see
/// [`Kinematics::joint_placements`]).
///
/// The joint turns or slides the frame `frame` of
/// [`link_names`](Kinematics::link_names) and every frame after it; that
/// frame's origin lies on the joint's axis, and `axis` is the axis in that
/// frame's own axes (unchanged by the joint's own motion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPlacement {
    /// Index of the first frame the joint moves.
    pub frame: usize,
    /// The joint axis in that frame's axes, a unit vector.
    pub axis: Vector3<f64>,
    /// Whether the joint slides along `axis` (prismatic) rather than turning about it.
    pub prismatic: bool,
    /// The joint-vector entry that drives the joint (itself, or a mimic joint's leader).
    pub source: usize,
    /// d(joint value)/d(q\[source\]): 1, or a mimic joint's multiplier.
    pub multiplier: f64,
}

impl JointPlacement {
    /// A joint driven by its own joint-vector entry `index`.
    pub fn own(frame: usize, axis: Vector3<f64>, prismatic: bool, index: usize) -> Self {
        JointPlacement {
            frame,
            axis,
            prismatic,
            source: index,
            multiplier: 1.0,
        }
    }
}

/// Forward kinematics of a serial arm, in SI units.
///
/// Implemented by the closed-form arms ([`Rpr`](crate::Rpr), [`Arm4`](crate::Arm4))
/// and by [`SerialChain`](crate::SerialChain). Joint vectors are in chain order,
/// base to tip: radians for revolute joints, metres for prismatic ones. Poses
/// are in the base frame (right-handed, z up).
///
/// The checked methods (`fk`, `fk_pose`, `fk_frames`, `jacobian`) validate the
/// joint vector first; the `_unchecked` ones skip that and only require the
/// right length.
///
/// Besides forward kinematics the trait carries what front ends ask of an
/// arm, so that a new arm is one type implementing it: its
/// [`name`](Kinematics::name), inverse kinematics
/// ([`ik_solutions`](Kinematics::ik_solutions): closed-form arms list every
/// branch, the default is numeric IK from the current configuration), a tool
/// pitch where the arm has one, its dimensions, URDF and workspace bounds.
pub trait Kinematics {
    /// A short name (`rpr`, `arm4`, a URDF robot's name), also used for output file names.
    fn name(&self) -> &str;

    /// The joints in chain order, base to tip.
    fn joints(&self) -> &[Joint];

    /// Names of the frames that [`fk_frames`](Kinematics::fk_frames) returns, base first, tool last.
    fn link_names(&self) -> &[String];

    /// Visuals of the links (empty when the arm has none, as a DH chain).
    fn link_visuals(&self) -> &[LinkVisual];

    /// Tool pose in the base frame, without validating `q`.
    ///
    /// # Panics
    /// When `q.len()` differs from [`dof`](Kinematics::dof); use [`fk_pose`](Kinematics::fk_pose) for untrusted input.
    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64>;

    /// Every link frame in the base frame (see [`link_names`](Kinematics::link_names)), without validating `q`.
    ///
    /// # Panics
    /// When `q.len()` differs from [`dof`](Kinematics::dof).
    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>>;

    /// Geometric Jacobian of the tool point, without validating `q`.
    ///
    /// 6 × dof, in the base frame: rows 0–2 map joint rates to the tool
    /// point's linear velocity (m/s), rows 3–5 to the angular velocity (rad/s).
    /// A prismatic column is `[axis; 0]`, a revolute one `[axis × (p_tool − p_joint); axis]`.
    ///
    /// # Panics
    /// When `q.len()` differs from [`dof`](Kinematics::dof).
    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64>;

    /// Where each movable joint sits among the link frames, base to tip (a
    /// mimic joint too, with the entry that drives it): what
    /// [`frame_jacobian`](crate::frame_jacobian) needs to give the Jacobian
    /// of any frame. Empty (the default) when the arm does not say; then only
    /// the tool Jacobian is available.
    fn joint_placements(&self) -> Vec<JointPlacement> {
        Vec::new()
    }

    /// Tool point in the base frame, metres, without validating `q`.
    ///
    /// # Panics
    /// When `q.len()` differs from [`dof`](Kinematics::dof).
    fn fk_point_unchecked(&self, q: &[f64]) -> Point3<f64> {
        self.fk_pose_unchecked(q).translation.vector.into()
    }

    /// The Jacobian into a preallocated 6 × dof matrix, returning the tool pose
    /// (numeric IK's inner loop; arms override it to share work between the two).
    ///
    /// # Panics
    /// When `q.len()` or `out`'s column count differs from [`dof`](Kinematics::dof).
    fn jacobian_into(&self, q: &[f64], out: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        out.copy_from(&self.jacobian_unchecked(q));
        self.fk_pose_unchecked(q)
    }

    /// Tool points (metres) of a batch: `qs` holds joint vectors row after row
    /// (`dof` values each), `out` receives 3 values a row. Every row is
    /// validated; the first bad row's index and error are returned.
    ///
    /// A default method, so each arm gets its own copy with its FK inlined:
    /// one dynamic call a batch instead of two a row. The whole batch is
    /// checked first in one branch-free pass (finite and inside the limits,
    /// as [`validate`](Kinematics::validate) checks); only when that pass
    /// fails does `validate` run row by row to name the first bad row. On
    /// an error `out` is left unspecified.
    ///
    /// # Errors
    /// The first row that fails [`validate`](Kinematics::validate), with its index.
    fn fk_points_into(
        &self,
        qs: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), (usize, crate::KinError)> {
        let n = self.dof();
        if n == 0 {
            let p = self.fk_point_unchecked(&[]);
            for o in out.chunks_exact_mut(3) {
                o.copy_from_slice(&[p.x, p.y, p.z]);
            }
            return Ok(());
        }
        self.validate_rows(qs)?;
        for (q, o) in qs.chunks_exact(n).zip(out.chunks_exact_mut(3)) {
            let p = self.fk_point_unchecked(q);
            o.copy_from_slice(&[p.x, p.y, p.z]);
        }
        Ok(())
    }

    /// Checks a batch: `qs` holds joint vectors row after row (`dof` values
    /// each). One branch-free pass over the whole batch; only when it fails
    /// does [`validate`](Kinematics::validate) run row by row to name the
    /// first bad row.
    ///
    /// # Errors
    /// The first row that fails [`validate`](Kinematics::validate), with its
    /// index; a length that is not whole rows is row 0's
    /// [`KinError::JointCount`](crate::KinError::JointCount).
    fn validate_rows(&self, qs: &[f64]) -> std::result::Result<(), (usize, crate::KinError)> {
        let n = self.dof();
        if crate::joint::all_within(self.joints(), qs) {
            return Ok(());
        }
        if n == 0 || !qs.len().is_multiple_of(n) {
            return Err((
                0,
                crate::KinError::JointCount {
                    expected: n,
                    actual: if n == 0 { qs.len() } else { qs.len() % n },
                },
            ));
        }
        for (r, q) in qs.chunks_exact(n).enumerate() {
            self.validate(q).map_err(|e| (r, e))?;
        }
        Ok(())
    }

    /// Every solution for `target` that this arm's IK finds, and the one nearest
    /// `current` (which also seeds numeric IK and gives a free joint its value).
    ///
    /// The default is numeric IK ([`solve_numeric`](crate::solve_numeric) with
    /// default options) seeded with `current`: one solution. The closed-form
    /// arms override it with every branch.
    ///
    /// # Errors
    /// The errors of [`validate`](Kinematics::validate) for `current`;
    /// [`KinError::UnsupportedTarget`](crate::KinError::UnsupportedTarget) for
    /// a target kind the arm does not take; the arm's unreachable or
    /// not-converged errors.
    fn ik_solutions(&self, target: &IkTarget, current: &[f64]) -> Result<IkSolutionSet> {
        let sol = crate::numeric::solve_numeric(
            self,
            target,
            Some(current),
            &NumericIkOptions::default(),
        )?;
        Ok(IkSolutionSet {
            solutions: vec![sol.q],
            nearest: 0,
            free_joint: None,
            closed_form: false,
        })
    }

    /// The solution for `target` nearest `current` (see [`ik_solutions`](Kinematics::ik_solutions)).
    ///
    /// # Errors
    /// As [`ik_solutions`](Kinematics::ik_solutions).
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use rprkin_kin::{IkTarget, Kinematics, Rpr};
    /// let arm = Rpr::default();
    /// let q = arm.ik_nearest(&IkTarget::Position(Point3::new(1.0, 1.0, 1.5)), &[0.0, 1.0, 0.0])?;
    /// assert!((arm.fk(&q)? - Point3::new(1.0, 1.0, 1.5)).norm() < 1e-9);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    fn ik_nearest(&self, target: &IkTarget, current: &[f64]) -> Result<Vec<f64>> {
        let mut set = self.ik_solutions(target, current)?;
        Ok(set.solutions.swap_remove(set.nearest))
    }

    /// The tool pitch at `q` (radians) for arms whose IK targets carry one (the
    /// four-joint arm's t2 + t3 + t4); `None` for the others.
    fn tool_pitch(&self, q: &[f64]) -> Option<f64> {
        let _ = q;
        None
    }

    /// Whether IK targets of this arm carry a tool pitch ([`IkTarget::PositionPitch`]).
    fn has_tool_pitch(&self) -> bool {
        self.tool_pitch(&self.mid_configuration()).is_some()
    }

    /// The arm's dimensions (link lengths), for recordings; empty when it has none to name.
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }

    /// URDF text of the arm where it can write one (the closed-form arms); `None` otherwise.
    fn urdf(&self) -> Option<String> {
        None
    }

    /// A closed-form bound of the tool point's workspace, where the arm has one.
    fn workspace_envelope(&self) -> Option<WorkspaceEnvelope> {
        None
    }

    /// Number of joints (degrees of freedom).
    fn dof(&self) -> usize {
        self.joints().len()
    }

    /// The configuration in the middle of every joint's limits (0 for continuous joints).
    fn mid_configuration(&self) -> Vec<f64> {
        self.joints().iter().map(Joint::mid_value).collect()
    }

    /// The neutral configuration: every joint at 0, or at its limit nearest
    /// 0 where 0 is outside them (Pinocchio's `neutral`, kept in the limits).
    fn neutral(&self) -> Vec<f64> {
        self.joints().iter().map(|j| j.limits.clamp(0.0)).collect()
    }

    /// Joint names in chain order.
    fn joint_names(&self) -> Vec<&str> {
        self.joints().iter().map(|j| j.name.as_str()).collect()
    }

    /// Checks `q`: its length, that every value is finite and inside its limits.
    ///
    /// # Errors
    /// [`KinError::JointCount`](crate::KinError::JointCount),
    /// [`KinError::NonFinite`](crate::KinError::NonFinite) or
    /// [`KinError::JointLimit`](crate::KinError::JointLimit), for the first bad joint.
    ///
    /// ```
    /// use rprkin_kin::{Kinematics, Rpr};
    /// let arm = Rpr::default();
    /// assert!(arm.validate(&[0.0, 1.0, 0.2]).is_ok());
    /// let err = arm.validate(&[0.0, 1.0, 1.7]).unwrap_err();
    /// assert_eq!(
    ///     err.to_string(),
    ///     "joint \"theta_b\" (index 2) = 1.700 rad outside [-1.571, 1.571] rad"
    /// );
    /// ```
    fn validate(&self, q: &[f64]) -> Result<()> {
        validate_joints(self.joints(), q)
    }

    /// Tool point in the base frame, metres.
    ///
    /// # Errors
    /// As [`validate`](Kinematics::validate).
    ///
    /// ```
    /// use rprkin_kin::{Kinematics, Rpr};
    /// let c = Rpr::default().fk(&[0.0, 1.0, 0.0])?;
    /// assert!((c.x - 1.5).abs() < 1e-12 && (c.z - 1.5).abs() < 1e-12);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    fn fk(&self, q: &[f64]) -> Result<Point3<f64>> {
        self.validate(q)?;
        Ok(self.fk_point_unchecked(q))
    }

    /// Tool pose in the base frame.
    ///
    /// # Errors
    /// As [`validate`](Kinematics::validate).
    fn fk_pose(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        self.validate(q)?;
        Ok(self.fk_pose_unchecked(q))
    }

    /// Every link frame in the base frame, base first, tool last.
    ///
    /// # Errors
    /// As [`validate`](Kinematics::validate).
    fn fk_frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.validate(q)?;
        Ok(self.fk_frames_unchecked(q))
    }

    /// Geometric Jacobian (see [`jacobian_unchecked`](Kinematics::jacobian_unchecked)).
    ///
    /// # Errors
    /// As [`validate`](Kinematics::validate).
    fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.validate(q)?;
        Ok(self.jacobian_unchecked(q))
    }
}
