//! The one error type of `rprkin-kin`.

use std::fmt;

use crate::joint::{JointKind, Unit};

/// Everything that can go wrong in `rprkin-kin`.
///
/// Each variant carries the data a caller needs to act on it (joint name and
/// index, the value with its unit, the bound it broke), and its message says
/// what failed, which item, the value and what was allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinError {
    /// A joint vector had the wrong number of entries.
    #[error("joint vector has {actual} values, expected {expected} (one per joint)")]
    JointCount {
        /// Joints of the arm.
        expected: usize,
        /// Values given.
        actual: usize,
    },

    /// A joint value was NaN or infinite.
    #[error("joint \"{joint}\" (index {index}) = {value} is not a finite number")]
    NonFinite {
        /// Joint name.
        joint: String,
        /// Joint index in chain order.
        index: usize,
        /// The offending value.
        value: f64,
    },

    /// A joint value lay outside its limits.
    #[error(
        "joint \"{joint}\" (index {index}) = {}",
        OutsideLimits { value: *value, lower: *lower, upper: *upper, unit: *unit, sep: " " }
    )]
    JointLimit {
        /// Joint name.
        joint: String,
        /// Joint index in chain order.
        index: usize,
        /// The offending value (radians or metres).
        value: f64,
        /// Lower limit (same unit).
        lower: f64,
        /// Upper limit (same unit).
        upper: f64,
        /// Unit of the three numbers.
        unit: Unit,
    },

    /// A target (point, pose or pitch) contained NaN or infinity.
    #[error("target {what} = {value} is not a finite number")]
    NonFiniteTarget {
        /// Which component (for example `"x"` or `"pitch"`).
        what: &'static str,
        /// The offending value.
        value: f64,
    },

    /// A pose target that is not a rigid transform (a rotation part that is
    /// not orthonormal with determinant +1, a bottom row other than
    /// `[0, 0, 0, 1]`, a quaternion that is not of unit length).
    #[error("target pose is not a rigid transform: {what} = {value:e} ({allowed})")]
    InvalidTarget {
        /// What was checked (for example `"rotation orthonormality error"`).
        what: &'static str,
        /// The value found.
        value: f64,
        /// What a rigid transform has.
        allowed: &'static str,
    },

    /// The target lies outside the arm's workspace, even with joint limits ignored.
    #[error(
        "target {} m is unreachable: {distance:.6} m outside the workspace ({detail})",
        Pt(target)
    )]
    Unreachable {
        /// The target point in metres.
        target: [f64; 3],
        /// Euclidean distance in metres from the target to the nearest point
        /// the arm reaches (with the given tool pitch, for the four-joint arm)
        /// when its joint limits are ignored.
        distance: f64,
        /// Which geometric condition failed, in words.
        detail: String,
    },

    /// The target is reachable geometrically, but every IK branch breaks a joint limit.
    #[error(
        "target {} m has no solution inside the joint limits: the nearest branch needs joint \"{joint}\" (index {index}) = {}",
        Pt(target),
        OutsideLimits { value: *value, lower: *lower, upper: *upper, unit: *unit, sep: ", " }
    )]
    UnreachableInLimits {
        /// The target point in metres.
        target: [f64; 3],
        /// How far from the target the tool lands, metres, with the joints
        /// of the nearest branch clamped into their limits: an upper bound on
        /// the distance from the target to what the arm reaches inside its limits.
        distance: f64,
        /// The joint that the nearest branch violates.
        joint: String,
        /// Its index in chain order.
        index: usize,
        /// The value that branch needs (radians or metres).
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
        /// Unit of the numbers.
        unit: Unit,
    },

    /// Numeric IK did not reach the tolerances; the best iterate is attached.
    #[error(
        "numeric IK did not converge after {iterations} iterations in {attempts} attempts: best position error {position_error:.3e} m (tolerance {position_tolerance:.1e} m), orientation error {orientation_error:.3e} rad (tolerance {orientation_tolerance:.1e} rad)"
    )]
    NotConverged {
        /// Best joint vector found (inside the limits).
        best_q: Vec<f64>,
        /// Its position error in metres.
        position_error: f64,
        /// Its orientation error in radians (0 for position-only targets).
        orientation_error: f64,
        /// Position tolerance that was asked for, in metres.
        position_tolerance: f64,
        /// Orientation tolerance that was asked for, in radians.
        orientation_tolerance: f64,
        /// Iterations spent over all attempts.
        iterations: usize,
        /// Attempts (first seed plus random restarts).
        attempts: usize,
    },

    /// A model parameter (length, limit, tolerance, option) was invalid.
    #[error("parameter \"{name}\" = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: String,
        /// The offending value.
        value: f64,
        /// What was allowed.
        reason: String,
    },

    /// A URDF could not be read or does not describe a supported serial chain.
    #[error("URDF {source_name}{}: {message}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Urdf {
        /// The file path, or `"<string>"` for URDF text.
        source_name: String,
        /// 1-based line of the problem, when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },

    /// A joint type that a serial chain cannot hold.
    #[error("joint \"{joint}\" has type {kind}, which a serial chain does not support ({reason})")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// The type as written.
        kind: String,
        /// What is supported instead.
        reason: &'static str,
    },

    /// Along a Cartesian path a joint would jump: no continuous solution
    /// stays inside its limits (or the path passes a singularity).
    #[error(
        "joint \"{joint}\" (index {index}) would jump from {from:.3} to {to:.3} {unit}: no continuous solution along the path stays inside the limits (or the path passes a singularity)"
    )]
    JointJump {
        /// Joint name.
        joint: String,
        /// Its index in chain order.
        index: usize,
        /// Its value before the jump (radians or metres).
        from: f64,
        /// Its value after the jump.
        to: f64,
        /// Unit of the two values.
        unit: Unit,
    },

    /// A sample of a trajectory failed.
    #[error("sample {index} at t = {time:.3} s: {source}")]
    Trajectory {
        /// 0-based sample index.
        index: usize,
        /// Its time, seconds.
        time: f64,
        /// What was wrong with it.
        source: Box<KinError>,
    },

    /// A name that is not one of the allowed choices (a profile, a joint kind, a DH convention).
    #[error("{what} \"{name}\" is not one of: {allowed}")]
    UnknownName {
        /// What was named.
        what: &'static str,
        /// The name given.
        name: String,
        /// The names allowed, comma-separated.
        allowed: String,
    },

    /// An IK target of a kind this arm does not take (a pitch for the RPR arm, a pose for a closed-form arm).
    #[error("arm \"{arm}\" takes {supported} as an IK target, not a {target}")]
    UnsupportedTarget {
        /// The arm's name.
        arm: String,
        /// The kind of target given.
        target: &'static str,
        /// What the arm takes.
        supported: &'static str,
    },

    /// A DH table row was invalid.
    #[error("DH row {row}: {message}")]
    Dh {
        /// 0-based row index.
        row: usize,
        /// What is wrong.
        message: String,
    },
}

/// Result alias for `rprkin-kin`.
pub type Result<T, E = KinError> = std::result::Result<T, E>;

/// `VALUE UNIT outside [LOWER, UPPER] UNIT` with as many decimals (3 to 12)
/// as it takes for the value to print unlike its bounds, so that an excess of
/// 1e-6 shows (`2.500001 m outside [0.000000, 2.500000] m`).
struct OutsideLimits {
    value: f64,
    lower: f64,
    upper: f64,
    unit: Unit,
    /// What stands between the value and `outside` (`" "` or `", "`).
    sep: &'static str,
}

impl fmt::Display for OutsideLimits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let OutsideLimits {
            value,
            lower,
            upper,
            unit,
            sep,
        } = *self;
        let p = (3..=12)
            .find(|&p| {
                let v = format!("{value:.p$}");
                v != format!("{lower:.p$}") && v != format!("{upper:.p$}")
            })
            .unwrap_or(12);
        if unit == Unit::Degree {
            write!(f, "{value:.p$}°{sep}outside [{lower:.p$}°, {upper:.p$}°]")?;
        } else {
            write!(
                f,
                "{value:.p$} {unit}{sep}outside [{lower:.p$}, {upper:.p$}] {unit}"
            )?;
        }
        if lower == upper {
            f.write_str(" (the joint is locked: its range is one value)")?;
        }
        Ok(())
    }
}

/// Formats a point as `(x, y, z)` with three decimals.
struct Pt<'a>(&'a [f64; 3]);

impl fmt::Display for Pt<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({:.3}, {:.3}, {:.3})", self.0[0], self.0[1], self.0[2])
    }
}

/// The joint, value and bound of a [`KinError::JointLimit`] or
/// [`KinError::UnreachableInLimits`] (see [`KinError::limit_violation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation<'a> {
    /// Joint name.
    pub joint: &'a str,
    /// Its index in chain order.
    pub index: usize,
    /// The value (in `unit`).
    pub value: f64,
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
    /// Unit of the three numbers.
    pub unit: Unit,
}

impl KinError {
    /// The joint limit this error is about, for a [`KinError::JointLimit`] or
    /// [`KinError::UnreachableInLimits`] (inside a [`KinError::Trajectory`] too).
    pub fn limit_violation(&self) -> Option<LimitViolation<'_>> {
        match self {
            KinError::JointLimit {
                joint,
                index,
                value,
                lower,
                upper,
                unit,
            }
            | KinError::UnreachableInLimits {
                joint,
                index,
                value,
                lower,
                upper,
                unit,
                ..
            } => Some(LimitViolation {
                joint,
                index: *index,
                value: *value,
                lower: *lower,
                upper: *upper,
                unit: *unit,
            }),
            KinError::Trajectory { source, .. } => source.limit_violation(),
            _ => None,
        }
    }

    /// The same error with joint values in radians shown in degrees (for
    /// front ends whose users type degrees); other values are unchanged.
    ///
    /// ```
    /// use rprkin_kin::{Kinematics, Rpr};
    /// let e = Rpr::default().validate(&[0.0, 1.0, 1.7]).unwrap_err().in_degrees();
    /// assert_eq!(e.to_string(), "joint \"theta_b\" (index 2) = 97.403° outside [-90.000°, 90.000°]");
    /// ```
    pub fn in_degrees(mut self) -> KinError {
        self.convert_radians_to_degrees();
        self
    }

    fn convert_radians_to_degrees(&mut self) {
        match self {
            KinError::JointLimit {
                value,
                lower,
                upper,
                unit,
                ..
            }
            | KinError::UnreachableInLimits {
                value,
                lower,
                upper,
                unit,
                ..
            } if *unit == Unit::Radian => {
                for v in [value, lower, upper] {
                    *v = v.to_degrees();
                }
                *unit = Unit::Degree;
            }
            KinError::Trajectory { source, .. } => source.convert_radians_to_degrees(),
            _ => {}
        }
    }

    /// A limit violation for joint `index` of kind `kind`.
    pub(crate) fn joint_limit(
        joint: &str,
        index: usize,
        kind: JointKind,
        value: f64,
        lower: f64,
        upper: f64,
    ) -> Self {
        KinError::JointLimit {
            joint: joint.to_owned(),
            index,
            value,
            lower,
            upper,
            unit: kind.unit(),
        }
    }

    /// An invalid parameter.
    pub(crate) fn parameter(
        name: impl Into<String>,
        value: f64,
        reason: impl Into<String>,
    ) -> Self {
        KinError::InvalidParameter {
            name: name.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// Longest name quoted in an error message, characters.
pub const MAX_NAME_CHARS: usize = 80;

/// Most names listed in one error message.
pub const MAX_LISTED: usize = 12;

/// A name shortened to [`MAX_NAME_CHARS`] for a message (a 10 kB link name
/// does not make a 10 kB error).
pub fn brief(name: &str) -> String {
    if name.chars().count() <= MAX_NAME_CHARS {
        name.to_owned()
    } else {
        let head: String = name.chars().take(MAX_NAME_CHARS).collect();
        format!("{head}…")
    }
}

/// At most [`MAX_LISTED`] names (each [`brief`]), comma-separated, with how
/// many more there are: every list in a message is bounded.
///
/// ```
/// let names: Vec<String> = (0..20).map(|k| format!("j{k}")).collect();
/// let s = rprkin_kin::name_list(names.iter().map(String::as_str));
/// assert!(s.starts_with("j0, j1,") && s.ends_with("j11 and 8 more"));
/// ```
pub fn name_list<'a>(names: impl ExactSizeIterator<Item = &'a str>) -> String {
    let total = names.len();
    let shown: Vec<String> = names.take(MAX_LISTED).map(brief).collect();
    let mut s = shown.join(", ");
    if total > MAX_LISTED {
        s.push_str(&format!(" and {} more", total - MAX_LISTED));
    }
    s
}

/// The choice among `choices` whose `name_of` is `name`, or
/// [`KinError::UnknownName`] listing them: the one parser behind every
/// named choice's `FromStr` (profiles, joint kinds, DH conventions, and the
/// application's arms and paths).
///
/// ```
/// use rprkin_kin::{ProfileKind, parse_choice};
/// let k = parse_choice("profile", "cubic", &ProfileKind::ALL, ProfileKind::name)?;
/// assert_eq!(k, ProfileKind::Cubic);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
///
/// # Errors
/// [`KinError::UnknownName`] naming `what`, the name and every allowed name.
pub fn parse_choice<T: Copy>(
    what: &'static str,
    name: &str,
    choices: &[T],
    name_of: impl Fn(T) -> &'static str,
) -> Result<T> {
    choices
        .iter()
        .copied()
        .find(|c| name_of(*c) == name)
        .ok_or_else(|| KinError::UnknownName {
            what,
            name: name.to_owned(),
            allowed: choices
                .iter()
                .map(|c| name_of(*c))
                .collect::<Vec<_>>()
                .join(", "),
        })
}
