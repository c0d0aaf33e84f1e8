//! Joints: their kinds, limits, and validation of joint vectors.

use std::f64::consts::{PI, TAU};
use std::fmt;

use crate::error::{KinError, Result};

/// The kind of a joint, with URDF's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about an axis, within limits (radians).
    Revolute,
    /// Rotation about an axis without limits (radians).
    Continuous,
    /// Translation along an axis, within limits (metres).
    Prismatic,
    /// No motion; only appears in link frames, never in a joint vector.
    Fixed,
}

impl JointKind {
    /// The unit of this joint's value: radians for revolute and continuous joints, metres for prismatic.
    pub fn unit(self) -> Unit {
        match self {
            JointKind::Prismatic => Unit::Metre,
            _ => Unit::Radian,
        }
    }

    /// Whether the joint rotates (revolute or continuous).
    pub fn is_rotational(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }

    /// Every kind, in the order of [`JointKind::NAMES`].
    pub const ALL: [JointKind; 4] = [
        JointKind::Revolute,
        JointKind::Continuous,
        JointKind::Prismatic,
        JointKind::Fixed,
    ];

    /// The URDF spellings of [`JointKind::ALL`], what [`FromStr`](std::str::FromStr) accepts.
    pub const NAMES: [&'static str; 4] = ["revolute", "continuous", "prismatic", "fixed"];

    /// The URDF spelling (`"revolute"`, `"continuous"`, `"prismatic"`, `"fixed"`).
    pub fn urdf_name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.urdf_name())
    }
}

impl std::str::FromStr for JointKind {
    type Err = KinError;

    /// Parses a URDF spelling (`"revolute"`, `"continuous"`, `"prismatic"`, `"fixed"`).
    ///
    /// ```
    /// use rprkin_kin::JointKind;
    /// assert_eq!("prismatic".parse::<JointKind>()?, JointKind::Prismatic);
    /// assert!("hinge".parse::<JointKind>().is_err());
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        crate::error::parse_choice("joint kind", s, &JointKind::ALL, JointKind::urdf_name)
    }
}

/// The unit of a joint value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// Radians (revolute and continuous joints).
    Radian,
    /// Metres (prismatic joints).
    Metre,
    /// Degrees: only in errors turned into the command line's units
    /// ([`KinError::in_degrees`](crate::KinError::in_degrees)); APIs are SI.
    Degree,
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Unit::Radian => "rad",
            Unit::Metre => "m",
            Unit::Degree => "°",
        })
    }
}

/// Closed interval `[lower, upper]` of allowed joint values, in the joint's unit.
///
/// Continuous joints have `[-inf, inf]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower bound (radians or metres).
    pub lower: f64,
    /// Upper bound (radians or metres).
    pub upper: f64,
}

impl JointLimits {
    /// No limits: `[-inf, inf]`.
    pub const UNBOUNDED: JointLimits = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
    };

    /// Checked limits for the joint `name`: both finite and `lower <= upper`.
    /// Equal bounds lock the joint at that value (as URDF's `lower = upper`
    /// does in ROS tools and Pinocchio).
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] when a bound is not finite or `lower > upper`.
    ///
    /// ```
    /// use rprkin_kin::JointLimits;
    /// assert!(JointLimits::new("j", -1.0, 1.0).is_ok());
    /// assert!(JointLimits::new("j", 0.0, 0.0)?.is_locked());
    /// assert!(JointLimits::new("j", 1.0, 0.0).is_err());
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn new(name: &str, lower: f64, upper: f64) -> Result<Self> {
        if !lower.is_finite() {
            return Err(KinError::parameter(
                format!("{name}.lower"),
                lower,
                "limits must be finite numbers",
            ));
        }
        if !upper.is_finite() {
            return Err(KinError::parameter(
                format!("{name}.upper"),
                upper,
                "limits must be finite numbers",
            ));
        }
        if lower > upper {
            return Err(KinError::parameter(
                format!("{name}.lower"),
                lower,
                format!("the lower limit must not exceed the upper limit {upper}"),
            ));
        }
        Ok(JointLimits { lower, upper })
    }

    /// Whether the range is one value (`lower == upper`): the joint is locked there.
    pub fn is_locked(&self) -> bool {
        self.lower == self.upper
    }

    /// Whether `value` lies in `[lower, upper]`.
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }

    /// How far `value` lies outside the interval (0 inside).
    pub fn violation(&self, value: f64) -> f64 {
        if value < self.lower {
            self.lower - value
        } else if value > self.upper {
            value - self.upper
        } else {
            0.0
        }
    }

    /// `value` clamped into the interval.
    pub fn clamp(&self, value: f64) -> f64 {
        value.clamp(self.lower, self.upper)
    }
}

/// One joint of an arm: its name, kind and limits, and the label people see.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (URDF name for loaded chains).
    pub name: String,
    /// Joint kind; never [`JointKind::Fixed`] in a joint vector's description.
    pub kind: JointKind,
    /// Allowed values (radians or metres).
    pub limits: JointLimits,
    /// A label for pictures and windows (the lab reports' `θA`); `None` shows the name.
    pub label: Option<String>,
}

impl Joint {
    /// The range random or swept configurations should cover, always inside
    /// the limits: the limits, whatever they are ([0.82, 5.46] rad is
    /// sampled whole); [−π, π] (one full turn) for a joint without finite
    /// limits; one full turn from the finite bound for a joint with one.
    pub fn sampling_range(&self) -> (f64, f64) {
        let JointLimits { lower, upper } = self.limits;
        match (lower.is_finite(), upper.is_finite()) {
            (true, true) => (lower, upper),
            (true, false) => (lower, lower + 2.0 * PI),
            (false, true) => (upper - 2.0 * PI, upper),
            (false, false) => (-PI, PI),
        }
    }

    /// The middle of the limits (0 for a joint without finite limits).
    pub fn mid_value(&self) -> f64 {
        if self.limits.lower.is_finite() && self.limits.upper.is_finite() {
            0.5 * (self.limits.lower + self.limits.upper)
        } else {
            0.0
        }
    }

    /// A joint description (no label: pictures show the name).
    pub fn new(name: impl Into<String>, kind: JointKind, limits: JointLimits) -> Self {
        Joint {
            name: name.into(),
            kind,
            limits,
            label: None,
        }
    }

    /// The same joint with a display label (for example `"θA"`).
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// The label people see: [`label`](Joint::label) or else the name.
    pub fn display_name(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.name)
    }

    /// The unit people type and read for this joint: degrees for rotational
    /// joints, metres for prismatic ones (SI values stay radians and metres).
    pub fn display_unit(&self) -> DisplayUnit {
        if self.kind.is_rotational() {
            DisplayUnit::Degree
        } else {
            DisplayUnit::Metre
        }
    }
}

/// The unit of a joint value as people type and read it (command line, pictures, window).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DisplayUnit {
    /// Degrees (rotational joints).
    Degree,
    /// Metres (prismatic joints).
    Metre,
}

impl DisplayUnit {
    /// An SI value (radians or metres) in this unit.
    pub fn from_si(self, value: f64) -> f64 {
        match self {
            DisplayUnit::Degree => value.to_degrees(),
            DisplayUnit::Metre => value,
        }
    }

    /// A value in this unit as SI (radians or metres).
    pub fn to_si(self, value: f64) -> f64 {
        match self {
            DisplayUnit::Degree => value.to_radians(),
            DisplayUnit::Metre => value,
        }
    }

    /// The symbol written after a number: `°` or ` m`.
    pub fn suffix(self) -> &'static str {
        match self {
            DisplayUnit::Degree => "°",
            DisplayUnit::Metre => " m",
        }
    }
}

/// Checks a joint vector against `joints`: length, finiteness, limits.
///
/// # Errors
/// [`KinError::JointCount`], [`KinError::NonFinite`] or [`KinError::JointLimit`]
/// for the first problem found, in chain order.
pub fn validate_joints(joints: &[Joint], q: &[f64]) -> Result<()> {
    if q.len() != joints.len() {
        return Err(KinError::JointCount {
            expected: joints.len(),
            actual: q.len(),
        });
    }
    for (index, (joint, &value)) in joints.iter().zip(q).enumerate() {
        if !value.is_finite() {
            return Err(KinError::NonFinite {
                joint: joint.name.clone(),
                index,
                value,
            });
        }
        if !joint.limits.contains(value) {
            return Err(KinError::joint_limit(
                &joint.name,
                index,
                joint.kind,
                value,
                joint.limits.lower,
                joint.limits.upper,
            ));
        }
    }
    Ok(())
}

/// Whether every row of `qs` (joint vectors of `joints.len()` values, row
/// after row) is finite and inside its limits: the test of
/// [`validate_joints`] for a whole batch, without a branch per value (the
/// loops vectorise). `false` for a length that is not whole rows.
pub(crate) fn all_within(joints: &[Joint], qs: &[f64]) -> bool {
    let n = joints.len();
    if n == 0 || !qs.len().is_multiple_of(n) {
        return n == 0 && qs.is_empty();
    }
    let mut lower = [f64::NEG_INFINITY; 8];
    let mut upper = [f64::INFINITY; 8];
    if n > lower.len() {
        return qs
            .chunks_exact(n)
            .all(|q| validate_joints(joints, q).is_ok());
    }
    for (i, j) in joints.iter().enumerate() {
        lower[i] = j.limits.lower;
        upper[i] = j.limits.upper;
    }
    let (lower, upper) = (&lower[..n], &upper[..n]);
    qs.chunks_exact(n).fold(true, |ok, q| {
        q.iter()
            .zip(lower)
            .zip(upper)
            .fold(ok, |ok, ((v, lo), hi)| {
                // `<` against infinity is false for NaN and ±inf alike.
                ok & (v.abs() < f64::INFINITY) & (*v >= *lo) & (*v <= *hi)
            })
    })
}

/// A uniformly random in-limit configuration (rotational joints over
/// [`Joint::sampling_range`]) from `rng`, into `q` (one entry a joint).
pub(crate) fn random_configuration_into(joints: &[Joint], rng: &mut impl rand::Rng, q: &mut [f64]) {
    use rand::RngExt as _;
    for (v, j) in q.iter_mut().zip(joints) {
        let (lo, hi) = j.sampling_range();
        *v = rng.random_range(lo..=hi);
    }
}

/// Wraps `angle` into `(-π, π]`.
pub fn wrap_to_pi(angle: f64) -> f64 {
    let mut a = angle.rem_euclid(TAU);
    if a > PI {
        a -= TAU;
    }
    a
}

/// Every representation `angle + 2πk` that lies in `limits` widened by `tol`,
/// snapped onto the bound when it lies within `tol` outside.
///
/// Calls `push` with each, in increasing order. For limits up to 2π wide
/// there are at most two (both exist only when the angle sits on a bound of a
/// full-turn interval such as `[-π, π]`).
#[inline]
pub(crate) fn angle_representations(
    angle: f64,
    limits: &JointLimits,
    tol: f64,
    mut push: impl FnMut(f64),
) {
    let lo = limits.lower - tol;
    let hi = limits.upper + tol;
    let mut a = angle;
    if !(a >= lo && a < lo + TAU) {
        // Smallest k with angle + 2πk >= lo.
        a = angle + TAU * ((lo - angle) / TAU).ceil();
        // Guard against rounding in the division putting `a` a hair below `lo`.
        if a < lo {
            a += TAU;
        }
    }
    while a <= hi {
        push(a.clamp(limits.lower, limits.upper));
        a += TAU;
    }
}

/// `value` snapped onto `limits` when it lies within `tol` outside them;
/// `None` when it lies further out.
#[inline]
pub(crate) fn within_tolerance(value: f64, limits: &JointLimits, tol: f64) -> Option<f64> {
    if value >= limits.lower - tol && value <= limits.upper + tol {
        Some(value.clamp(limits.lower, limits.upper))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The batch check agrees with `validate_joints` row by row, NaN,
        /// infinities and values on and beyond the bounds included.
        #[test]
        fn the_batch_check_agrees_with_validate_on_every_row(
            rows in proptest::collection::vec(
                proptest::collection::vec(
                    proptest::prop_oneof![
                        -4.0..4.0f64,
                        proptest::strategy::Just(f64::NAN),
                        proptest::strategy::Just(f64::INFINITY),
                        proptest::strategy::Just(-PI),
                        proptest::strategy::Just(2.5),
                    ],
                    3,
                ),
                0..20,
            )
        ) {
            let arm = crate::Rpr::default();
            let joints = crate::Kinematics::joints(&arm);
            let flat: Vec<f64> = rows.concat();
            let each = rows.iter().all(|q| validate_joints(joints, q).is_ok());
            proptest::prop_assert_eq!(all_within(joints, &flat), each);
            let mut out = vec![0.0; flat.len()];
            let batch = crate::Kinematics::fk_points_into(&arm, &flat, &mut out);
            let first = rows.iter().position(|q| validate_joints(joints, q).is_err());
            proptest::prop_assert_eq!(batch.err().map(|(r, _)| r), first);
        }
    }

    #[test]
    fn the_batch_check_takes_whole_rows_only() {
        let arm = crate::Rpr::default();
        let joints = crate::Kinematics::joints(&arm);
        assert!(!all_within(joints, &[0.0, 1.0]));
        assert!(all_within(joints, &[]));
        assert!(all_within(&[], &[]) && !all_within(&[], &[1.0]));
    }

    #[test]
    fn representations_on_a_full_turn_bound_are_both_returned() {
        let lim = JointLimits {
            lower: -PI,
            upper: PI,
        };
        let mut v = Vec::new();
        angle_representations(PI, &lim, 1e-12, |a| v.push(a));
        assert_eq!(v, vec![-PI, PI]);
        v.clear();
        angle_representations(0.5 + 4.0 * TAU, &lim, 1e-12, |a| v.push(a));
        assert_eq!(v.len(), 1);
        assert!((v[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn representations_outside_limits_are_none() {
        let lim = JointLimits {
            lower: 0.0,
            upper: 1.0,
        };
        let mut v = Vec::new();
        angle_representations(2.0, &lim, 1e-12, |a| v.push(a));
        assert!(v.is_empty());
    }

    #[test]
    fn wrap_to_pi_is_in_half_open_interval() {
        for k in -5..=5 {
            let a = wrap_to_pi(0.3 + k as f64 * TAU);
            assert!((a - 0.3).abs() < 1e-12);
        }
        assert_eq!(wrap_to_pi(-PI), PI);
    }
}
