//! Serial chains from Denavit–Hartenberg tables (standard or modified).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::chain::{Segment, SerialChain};
use crate::error::{KinError, Result};
use crate::joint::{JointKind, JointLimits};

/// Which DH convention a table follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Standard (distal) DH: `T_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`.
    Standard,
    /// Modified (proximal, Craig) DH: `T_i = Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(θ_i) · Tz(d_i)`;
    /// each row holds `a` and `alpha` of the link before its joint.
    Modified,
}

impl DhConvention {
    /// The names [`FromStr`](std::str::FromStr) accepts: `standard`, `modified`.
    pub const NAMES: [&'static str; 2] = ["standard", "modified"];

    /// The convention's name (`standard` or `modified`).
    pub fn name(self) -> &'static str {
        match self {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        }
    }
}

impl std::fmt::Display for DhConvention {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for DhConvention {
    type Err = KinError;

    fn from_str(s: &str) -> Result<Self> {
        crate::error::parse_choice(
            "DH convention",
            s,
            &[DhConvention::Standard, DhConvention::Modified],
            DhConvention::name,
        )
    }
}

/// One row of a DH table, metres and radians.
///
/// For a revolute joint the joint value adds to `theta`; for a prismatic one it adds to `d`.
#[derive(Debug, Clone, PartialEq)]
pub struct DhParams {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length a, metres.
    pub a: f64,
    /// Link twist α, radians.
    pub alpha: f64,
    /// Link offset d, metres (offset added to a prismatic joint's value).
    pub d: f64,
    /// Joint angle θ, radians (offset added to a revolute joint's value).
    pub theta: f64,
    /// Joint limits (radians or metres).
    pub limits: JointLimits,
}

impl DhParams {
    /// A revolute row with the given limits (radians).
    pub fn revolute(
        name: &str,
        a: f64,
        alpha: f64,
        d: f64,
        theta_offset: f64,
        limits: JointLimits,
    ) -> Self {
        DhParams {
            name: name.to_owned(),
            kind: JointKind::Revolute,
            a,
            alpha,
            d,
            theta: theta_offset,
            limits,
        }
    }
}

fn rz_tz(theta: f64, d: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, d),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    )
}

fn tx_rx(a: f64, alpha: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

/// # DH tables
impl SerialChain {
    /// A chain from a DH table, base to tip. Links are named `link0` (base) to
    /// `link{n}`, then `tool` (the last row's frame).
    ///
    /// # Errors
    /// [`KinError::Dh`] for an empty table, a non-finite number, a joint kind
    /// other than revolute or prismatic, or bad limits.
    ///
    /// ```
    /// use rprkin_kin::{DhConvention, DhParams, JointLimits, Kinematics, SerialChain};
    /// let lim = JointLimits { lower: -3.0, upper: 3.0 };
    /// let rows = [
    ///     DhParams::revolute("j1", 1.0, 0.0, 0.0, 0.0, lim),
    ///     DhParams::revolute("j2", 1.0, 0.0, 0.0, 0.0, lim),
    /// ];
    /// let planar = SerialChain::from_dh(&rows, DhConvention::Standard)?;
    /// let p = planar.fk(&[0.0, std::f64::consts::FRAC_PI_2])?;
    /// assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn from_dh(rows: &[DhParams], convention: DhConvention) -> Result<Self> {
        if rows.is_empty() {
            return Err(KinError::Dh {
                row: 0,
                message: "the table has no rows".into(),
            });
        }
        let mut segments = Vec::with_capacity(rows.len() + 1);
        let mut links = vec!["link0".to_owned()];
        let mut post = Isometry3::identity();
        for (row, p) in rows.iter().enumerate() {
            for (what, v) in [
                ("a", p.a),
                ("alpha", p.alpha),
                ("d", p.d),
                ("theta", p.theta),
            ] {
                if !v.is_finite() {
                    return Err(KinError::Dh {
                        row,
                        message: format!("{what} = {v} is not a finite number"),
                    });
                }
            }
            if !matches!(p.kind, JointKind::Revolute | JointKind::Prismatic) {
                return Err(KinError::Dh {
                    row,
                    message: format!(
                        "joint \"{}\" must be revolute or prismatic, not {}",
                        p.name,
                        p.kind.urdf_name()
                    ),
                });
            }
            let limits =
                JointLimits::new(&p.name, p.limits.lower, p.limits.upper).map_err(|e| {
                    KinError::Dh {
                        row,
                        message: e.to_string(),
                    }
                })?;
            let origin = match convention {
                DhConvention::Standard => {
                    let o = post * rz_tz(p.theta, p.d);
                    post = tx_rx(p.a, p.alpha);
                    o
                }
                DhConvention::Modified => tx_rx(p.a, p.alpha) * rz_tz(p.theta, p.d),
            };
            segments.push((
                p.name.clone(),
                Segment {
                    origin,
                    kind: p.kind,
                    axis: Vector3::z_axis(),
                    mimic: None,
                },
                limits,
            ));
            links.push(format!("link{}", row + 1));
        }
        segments.push((
            "tool_joint".to_owned(),
            Segment {
                origin: post,
                kind: JointKind::Fixed,
                axis: Vector3::z_axis(),
                mimic: None,
            },
            JointLimits::UNBOUNDED,
        ));
        links.push("tool".to_owned());
        SerialChain::from_segments("dh", links, segments)
    }
}
