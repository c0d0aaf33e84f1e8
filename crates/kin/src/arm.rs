//! One type for any arm: the two closed-form arms or a serial chain.

use nalgebra::{Isometry3, Matrix6xX, Point3};

use crate::error::{KinError, Result};
use crate::joint::Joint;
use crate::model::Kinematics;
use crate::numeric::{IkTarget, NumericIkOptions};
use crate::visual::LinkBox;
use crate::{Arm4, Rpr, SerialChain};

/// Any arm rprkin knows: the closed-form RPR and four-joint arms or a generic chain.
#[derive(Debug, Clone, PartialEq)]
pub enum Arm {
    /// The RPR arm, solved in closed form.
    Rpr(Rpr),
    /// The four-joint arm, solved in closed form (IK targets carry a tool pitch).
    Arm4(Arm4),
    /// Any serial chain, solved numerically.
    Chain(SerialChain),
}

impl Arm {
    /// A short name: `rpr`, `arm4`, or the chain's robot name.
    pub fn name(&self) -> &str {
        match self {
            Arm::Rpr(_) => "rpr",
            Arm::Arm4(_) => "arm4",
            Arm::Chain(c) => c.name(),
        }
    }

    /// Whether IK targets of this arm carry a tool pitch (the four-joint arm).
    pub fn takes_pitch(&self) -> bool {
        matches!(self, Arm::Arm4(_))
    }

    fn model(&self) -> &dyn Kinematics {
        match self {
            Arm::Rpr(a) => a,
            Arm::Arm4(a) => a,
            Arm::Chain(a) => a,
        }
    }

    /// The solution for tool point `target` (and `pitch`, radians, for the
    /// four-joint arm) nearest `current`: closed form for the built-in arms,
    /// numeric position-only IK seeded with `current` for chains.
    ///
    /// # Errors
    /// As the arm's `ik`; [`KinError::InvalidParameter`] when a pitch is
    /// missing for the four-joint arm.
    pub fn ik_point(
        &self,
        target: &Point3<f64>,
        pitch: Option<f64>,
        current: &[f64],
    ) -> Result<Vec<f64>> {
        match self {
            Arm::Rpr(a) => {
                crate::validate_joints(a.joints(), current)?;
                Ok(a.ik(target, &[current[0], current[1], current[2]])?
                    .q
                    .to_vec())
            }
            Arm::Arm4(a) => {
                let pitch = pitch.ok_or_else(|| {
                    KinError::parameter(
                        "pitch",
                        f64::NAN,
                        "the four-joint arm's IK needs the tool pitch",
                    )
                })?;
                crate::validate_joints(a.joints(), current)?;
                Ok(a.ik(
                    target,
                    pitch,
                    &[current[0], current[1], current[2], current[3]],
                )?
                .q
                .to_vec())
            }
            Arm::Chain(c) => Ok(c
                .ik(
                    &IkTarget::Position(*target),
                    Some(current),
                    &NumericIkOptions::default(),
                )?
                .q),
        }
    }

    /// URDF text of the arm: exported for the built-in arms, `None` for chains
    /// (keep the file they were loaded from).
    pub fn to_urdf(&self) -> Option<String> {
        match self {
            Arm::Rpr(a) => Some(a.to_urdf()),
            Arm::Arm4(a) => Some(a.to_urdf()),
            Arm::Chain(_) => None,
        }
    }
}

impl Kinematics for Arm {
    fn joints(&self) -> &[Joint] {
        self.model().joints()
    }

    fn link_names(&self) -> &[String] {
        self.model().link_names()
    }

    fn link_boxes(&self) -> &[LinkBox] {
        self.model().link_boxes()
    }

    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        self.model().fk_pose_unchecked(q)
    }

    fn fk_point_unchecked(&self, q: &[f64]) -> Point3<f64> {
        self.model().fk_point_unchecked(q)
    }

    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.model().fk_frames_unchecked(q)
    }

    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64> {
        self.model().jacobian_unchecked(q)
    }
}
