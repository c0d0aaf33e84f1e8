//! The interface every arm offers: joints, forward kinematics, Jacobian.

use nalgebra::{Isometry3, Matrix6xX, Point3};

use crate::error::Result;
use crate::joint::{Joint, validate_joints};
use crate::visual::LinkBox;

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
pub trait Kinematics {
    /// The joints in chain order, base to tip.
    fn joints(&self) -> &[Joint];

    /// Names of the frames that [`fk_frames`](Kinematics::fk_frames) returns, base first, tool last.
    fn link_names(&self) -> &[String];

    /// Box visuals of the links (empty when the arm has none, as a DH chain).
    fn link_boxes(&self) -> &[LinkBox];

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

    /// Tool point in the base frame, metres, without validating `q`.
    ///
    /// # Panics
    /// When `q.len()` differs from [`dof`](Kinematics::dof).
    fn fk_point_unchecked(&self, q: &[f64]) -> Point3<f64> {
        self.fk_pose_unchecked(q).translation.vector.into()
    }

    /// Number of joints (degrees of freedom).
    fn dof(&self) -> usize {
        self.joints().len()
    }

    /// The configuration in the middle of every joint's limits (0 for continuous joints).
    fn mid_configuration(&self) -> Vec<f64> {
        self.joints().iter().map(Joint::mid_value).collect()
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
