//! The tool Jacobian in the three reference frames Pinocchio names, and
//! Yoshikawa's manipulability.
//!
//! [`Kinematics::jacobian`] is the Jacobian Pinocchio calls
//! `LOCAL_WORLD_ALIGNED`: the velocity of the tool point and the angular
//! velocity, both in the base (world) axes. With the tool pose (R, p):
//!
//! * `WORLD`: the spatial velocity at the world origin, in world axes:
//!   linear rows `v_p − ω × p` (= `v_p + p × ω`), angular rows `ω`;
//! * `LOCAL`: the velocity of the tool point and the angular velocity, in
//!   the tool's own axes: `Rᵀ v_p`, `Rᵀ ω`.

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, Isometry3, Matrix6xX, Vector3, Vector6};

use crate::error::{KinError, Result};
use crate::model::{JointPlacement, Kinematics};

/// The frame a Jacobian's rows are expressed in (Pinocchio's `ReferenceFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// Spatial velocity at the world origin, world axes.
    World,
    /// Tool-point velocity and angular velocity in the tool's axes.
    Local,
    /// Tool-point velocity and angular velocity in world axes (rprkin's default).
    #[default]
    LocalWorldAligned,
}

impl Reference {
    /// The names [`FromStr`] takes: `world`, `local`, `local_world_aligned`.
    pub const NAMES: [&'static str; 3] = ["world", "local", "local_world_aligned"];

    /// The reference's name.
    pub fn name(self) -> &'static str {
        match self {
            Reference::World => "world",
            Reference::Local => "local",
            Reference::LocalWorldAligned => "local_world_aligned",
        }
    }
}

impl fmt::Display for Reference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Reference {
    type Err = KinError;

    fn from_str(s: &str) -> Result<Self> {
        crate::parse_choice(
            "reference",
            s,
            &[
                Reference::World,
                Reference::Local,
                Reference::LocalWorldAligned,
            ],
            Reference::name,
        )
    }
}

/// The tool Jacobian (6 × dof; rows vx, vy, vz, ωx, ωy, ωz) at `q` in `reference`.
///
/// ```
/// use rprkin_kin::{Kinematics, Reference, Rpr, jacobian_in};
/// let arm = Rpr::default();
/// let q = [0.3, 1.2, -0.4];
/// let lwa = jacobian_in(&arm, &q, Reference::LocalWorldAligned)?;
/// assert_eq!(lwa, arm.jacobian(&q)?);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
///
/// # Errors
/// As [`Kinematics::validate`].
pub fn jacobian_in(
    arm: &(impl Kinematics + ?Sized),
    q: &[f64],
    reference: Reference,
) -> Result<Matrix6xX<f64>> {
    arm.validate(q)?;
    let mut j = Matrix6xX::zeros(arm.dof());
    let pose = arm.jacobian_into(q, &mut j);
    reframe(&mut j, &pose, reference);
    Ok(j)
}

/// The Jacobian of link frame `frame` (an index of
/// [`Kinematics::link_names`]; the tool frame is the last one, unless a
/// chain has a tool offset) at `q` in `reference`: the velocity of that
/// frame's origin and its angular velocity, 6 × dof, columns of the joints
/// after it zero (Pinocchio's `getFrameJacobian`).
///
/// Built from [`Kinematics::joint_placements`] and the link frames: a
/// revolute column is `[a × (p − o); a]`, a prismatic one `[a; 0]`, with the
/// joint's world axis `a` and origin `o` and the frame's origin `p`; a
/// mimic joint adds its column times its multiplier to its leader's.
///
/// ```
/// use rprkin_kin::{Kinematics, Reference, Rpr, frame_jacobian};
/// let arm = Rpr::default();
/// let q = [0.3, 1.2, -0.4];
/// let tool = frame_jacobian(&arm, &q, 4, Reference::LocalWorldAligned)?;
/// assert!((tool - arm.jacobian(&q)?).amax() < 1e-12);
/// // The column frame turns with θA only.
/// let column = frame_jacobian(&arm, &q, 1, Reference::LocalWorldAligned)?;
/// assert_eq!(column[(5, 0)], 1.0);
/// assert_eq!(column.column(1).amax(), 0.0);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
///
/// # Errors
/// As [`Kinematics::validate`]; [`KinError::InvalidParameter`] for a frame
/// index past the last frame, or an arm that does not give its joint
/// placements.
pub fn frame_jacobian(
    arm: &(impl Kinematics + ?Sized),
    q: &[f64],
    frame: usize,
    reference: Reference,
) -> Result<Matrix6xX<f64>> {
    arm.validate(q)?;
    let frames = arm.fk_frames_unchecked(q);
    if frame >= frames.len() {
        return Err(KinError::parameter(
            "frame",
            frame as f64,
            format!(
                "the arm has {} frames, indices 0 to {}",
                frames.len(),
                frames.len().saturating_sub(1)
            ),
        ));
    }
    let placements = arm.joint_placements();
    if placements.is_empty() && arm.dof() > 0 {
        return Err(KinError::parameter(
            "frame",
            frame as f64,
            format!(
                "arm \"{}\" does not give its joint placements (Kinematics::joint_placements), so only its tool Jacobian is known",
                arm.name()
            ),
        ));
    }
    let mut j = placement_jacobian(&frames, &placements, arm.dof(), frame, &frames[frame]);
    reframe(&mut j, &frames[frame], reference);
    Ok(j)
}

/// The world-aligned Jacobian of the point `at` carried by frame `frame`:
/// the columns of every joint placed at or before it.
fn placement_jacobian(
    frames: &[Isometry3<f64>],
    placements: &[JointPlacement],
    dof: usize,
    frame: usize,
    at: &Isometry3<f64>,
) -> Matrix6xX<f64> {
    let mut j = Matrix6xX::zeros(dof);
    let p = at.translation.vector;
    for pl in placements.iter().filter(|pl| pl.frame <= frame) {
        let f = &frames[pl.frame];
        let a = f.rotation * pl.axis;
        let col = if pl.prismatic {
            Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0)
        } else {
            let v = a.cross(&(p - f.translation.vector));
            Vector6::new(v.x, v.y, v.z, a.x, a.y, a.z)
        };
        j.column_mut(pl.source).axpy(pl.multiplier, &col, 1.0);
    }
    j
}

/// Re-expresses `j`, a tool Jacobian in [`Reference::LocalWorldAligned`]
/// at the tool pose `pose`, in `reference` (in place: the batch path).
pub fn reframe(j: &mut Matrix6xX<f64>, pose: &Isometry3<f64>, reference: Reference) {
    match reference {
        Reference::LocalWorldAligned => {}
        Reference::World => {
            let p = pose.translation.vector;
            for mut c in j.column_iter_mut() {
                let w = Vector3::new(c[3], c[4], c[5]);
                let v = Vector3::new(c[0], c[1], c[2]) + p.cross(&w);
                c.fixed_rows_mut::<3>(0).copy_from(&v);
            }
        }
        Reference::Local => {
            let rt = pose.rotation.inverse();
            for mut c in j.column_iter_mut() {
                let v = rt * Vector3::new(c[0], c[1], c[2]);
                let w = rt * Vector3::new(c[3], c[4], c[5]);
                c.fixed_rows_mut::<3>(0).copy_from(&v);
                c.fixed_rows_mut::<3>(3).copy_from(&w);
            }
        }
    }
}

/// Which rows of the Jacobian a manipulability measure takes (Robotics
/// Toolbox's `axes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axes {
    /// All six rows.
    #[default]
    All,
    /// The linear-velocity rows (vx, vy, vz).
    Translation,
    /// The angular-velocity rows (ωx, ωy, ωz).
    Rotation,
}

impl Axes {
    /// The names [`FromStr`] takes: `all`, `trans`, `rot` (Robotics Toolbox's).
    pub const NAMES: [&'static str; 3] = ["all", "trans", "rot"];

    /// The choice's name.
    pub fn name(self) -> &'static str {
        match self {
            Axes::All => "all",
            Axes::Translation => "trans",
            Axes::Rotation => "rot",
        }
    }
}

impl FromStr for Axes {
    type Err = KinError;

    fn from_str(s: &str) -> Result<Self> {
        crate::parse_choice(
            "axes",
            s,
            &[Axes::All, Axes::Translation, Axes::Rotation],
            Axes::name,
        )
    }
}

/// Yoshikawa's manipulability √det(J Jᵀ) of the tool Jacobian's `axes` rows
/// (world-aligned, as Robotics Toolbox's `jacob0`). 0 where those rows have
/// rank below their count: always for `All` on an arm with fewer than six joints.
///
/// ```
/// use rprkin_kin::{Axes, Rpr, manipulability};
/// let arm = Rpr::default();
/// // The RPR arm's linear rows are square: √det(J Jᵀ) = |det J| = l2 |cos θB| (S_A + l2 cos θB).
/// let m = manipulability(&arm, &[0.0, 1.0, 0.0], Axes::Translation)?;
/// assert!((m - 0.5 * (1.0 + 0.5)).abs() < 1e-12);
/// assert_eq!(manipulability(&arm, &[0.0, 1.0, 0.0], Axes::All)?, 0.0);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
///
/// # Errors
/// As [`Kinematics::validate`].
pub fn manipulability(arm: &(impl Kinematics + ?Sized), q: &[f64], axes: Axes) -> Result<f64> {
    let j = jacobian_in(arm, q, Reference::LocalWorldAligned)?;
    let rows: &[usize] = match axes {
        Axes::All => &[0, 1, 2, 3, 4, 5],
        Axes::Translation => &[0, 1, 2],
        Axes::Rotation => &[3, 4, 5],
    };
    let n = j.ncols();
    if n < rows.len() {
        return Ok(0.0);
    }
    let sel = DMatrix::from_fn(rows.len(), n, |r, c| j[(rows[r], c)]);
    let det = (&sel * sel.transpose()).determinant();
    Ok(det.max(0.0).sqrt())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{Arm4, Rpr};

    proptest::proptest! {
        /// √det(J_v J_vᵀ) of the RPR arm is |det J_v| = l2 |cos θB| |S_A + l2 cos θB|
        /// (the determinant of the closed-form linear rows, expanded by hand).
        #[test]
        fn rpr_manipulability_is_the_closed_form(
            ta in -3.0..3.0f64, s in 0.0..2.5f64, tb in -1.5..1.5f64
        ) {
            let arm = Rpr::default();
            let m = manipulability(&arm, &[ta, s, tb], Axes::Translation).unwrap();
            let want = 0.5 * tb.cos().abs() * (s + 0.5 * tb.cos()).abs();
            proptest::prop_assert!((m - want).abs() < 1e-12, "{m} vs {want}");
            proptest::prop_assert_eq!(manipulability(&arm, &[ta, s, tb], Axes::All).unwrap(), 0.0);
        }

        /// The three references are one velocity seen three ways: moving the
        /// reference point from the tool to the origin, or rotating the axes.
        #[test]
        fn references_agree_on_the_motion(
            q in proptest::collection::vec(0.05..1.5f64, 4)
        ) {
            let arm = Arm4::default();
            let lwa = jacobian_in(&arm, &q, Reference::LocalWorldAligned).unwrap();
            let world = jacobian_in(&arm, &q, Reference::World).unwrap();
            let local = jacobian_in(&arm, &q, Reference::Local).unwrap();
            let pose = arm.fk_pose(&q).unwrap();
            let p = pose.translation.vector;
            for k in 0..4 {
                let w = lwa.fixed_view::<3, 1>(3, k).into_owned();
                let v = lwa.fixed_view::<3, 1>(0, k).into_owned();
                // v_O = v_p + p × ω, so v_p = v_O − p × ω.
                let back = world.fixed_view::<3, 1>(0, k).into_owned() - p.cross(&w);
                proptest::prop_assert!((back - v).norm() < 1e-12);
                let rotated = pose.rotation * local.fixed_view::<3, 1>(0, k).into_owned();
                proptest::prop_assert!((rotated - v).norm() < 1e-12);
                let spun = pose.rotation * local.fixed_view::<3, 1>(3, k).into_owned();
                proptest::prop_assert!((spun - w).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn names_parse_and_bad_ones_list_the_choices() {
        assert_eq!("world".parse::<Reference>().unwrap(), Reference::World);
        assert_eq!("trans".parse::<Axes>().unwrap(), Axes::Translation);
        let e = "body".parse::<Reference>().unwrap_err().to_string();
        assert!(e.contains("local_world_aligned"), "{e}");
    }
}
