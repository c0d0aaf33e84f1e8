//! Pieces shared by the closed-form solvers: tolerances, solution sets, branch bookkeeping.

use std::f64::consts::TAU;

use nalgebra::Point3;

use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits, angle_representations, within_tolerance};
use crate::model::IkSolutionSet;

/// Tolerances of the closed-form inverse kinematics.
///
/// All have documented defaults ([`ClosedFormTolerances::default`]); none is
/// hidden in the solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedFormTolerances {
    /// How far outside the workspace boundary (metres) a target may lie and
    /// still be solved, as if it were on the boundary. Default `1e-9` m.
    pub reach: f64,
    /// How far outside a joint limit (radians or metres) a solution may lie
    /// and still be returned, clamped onto the limit. Default `1e-9`.
    pub limit: f64,
    /// Distance (metres) from a free joint's axis within which that joint is
    /// reported free and takes the caller's value. Default `1e-12` m.
    pub axis: f64,
}

impl Default for ClosedFormTolerances {
    fn default() -> Self {
        ClosedFormTolerances {
            reach: 1e-9,
            limit: 1e-9,
            axis: 1e-12,
        }
    }
}

impl ClosedFormTolerances {
    /// Checks that every tolerance is finite and non-negative.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] naming the bad tolerance.
    pub fn validated(self) -> Result<Self> {
        for (name, v) in [
            ("tolerance.reach", self.reach),
            ("tolerance.limit", self.limit),
            ("tolerance.axis", self.axis),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(KinError::parameter(
                    name,
                    v,
                    "a tolerance must be a finite number >= 0",
                ));
            }
        }
        Ok(self)
    }
}

/// Every in-limit solution of a closed-form IK problem.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IkSolutions<const N: usize> {
    /// The joint vectors, in chain order; empty when the target cannot be reached inside the limits.
    pub solutions: Vec<[f64; N]>,
    /// The index of a joint the target does not determine (the RPR arm's θA
    /// on its axis, the four-joint arm's t1 with the wrist on joint 1's axis);
    /// it then took the caller's value (or 0).
    pub free_joint: Option<usize>,
}

impl<const N: usize> IkSolutions<N> {
    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.solutions.len()
    }

    /// Whether there is no solution.
    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty()
    }

    /// The solution nearest `current` (Euclidean distance in joint space, no
    /// wrapping: the distance a joint-space move would travel).
    pub fn nearest(&self, current: &[f64; N]) -> Option<[f64; N]> {
        self.nearest_index(current).map(|i| self.solutions[i])
    }

    /// The index of the solution nearest `current` (see [`nearest`](IkSolutions::nearest)).
    pub fn nearest_index(&self, current: &[f64; N]) -> Option<usize> {
        (0..self.solutions.len()).min_by(|&a, &b| {
            dist2(&self.solutions[a], current).total_cmp(&dist2(&self.solutions[b], current))
        })
    }

    /// As an [`IkSolutionSet`] with the solution nearest `current` marked; `None` when empty.
    pub(crate) fn into_set(self, current: &[f64; N]) -> Option<IkSolutionSet> {
        let nearest = self.nearest_index(current)?;
        Some(IkSolutionSet {
            solutions: self.solutions.iter().map(|s| s.to_vec()).collect(),
            nearest,
            free_joint: self.free_joint,
            closed_form: true,
        })
    }
}

/// The solution of [`Rpr::ik`](crate::Rpr::ik) or [`Arm4::ik`](crate::Arm4::ik).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution<const N: usize> {
    /// The joint vector nearest the current configuration.
    pub q: [f64; N],
    /// A joint the target does not determine; it kept its current value.
    pub free_joint: Option<usize>,
}

pub(crate) fn dist2<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

pub(crate) fn check_target(p: &Point3<f64>) -> Result<()> {
    for (what, value) in [("x", p.x), ("y", p.y), ("z", p.z)] {
        if !value.is_finite() {
            return Err(KinError::NonFiniteTarget { what, value });
        }
    }
    Ok(())
}

/// Keeps the solutions whose tool point (`fk`) lies within `reach` of
/// `target` (plus rounding): a value clamped onto a limit can move the tool
/// further than that on a long lever, and such a solution is no solution.
/// Only solutions with a value exactly on a bound can have been clamped, so
/// only those are checked (the others cost two comparisons a joint).
#[inline]
pub(crate) fn retain_on_target<const N: usize>(
    joints: &[Joint],
    solutions: &mut Vec<[f64; N]>,
    target: &Point3<f64>,
    reach: f64,
    fk: impl Fn(&[f64; N]) -> Point3<f64>,
) {
    let on_bound = |q: &[f64; N]| {
        q.iter()
            .zip(joints)
            .any(|(v, j)| *v == j.limits.lower || *v == j.limits.upper)
    };
    solutions.retain(|q| !on_bound(q) || on_target(&fk(q), target, reach));
}

/// Whether a tool point lies within `reach` of `target`, plus rounding:
/// [`retain_on_target`]'s test of a solution on a bound.
#[inline]
pub(crate) fn on_target(point: &Point3<f64>, target: &Point3<f64>, reach: f64) -> bool {
    (point - target).norm() <= reach + 16.0 * f64::EPSILON * (1.0 + target.coords.norm())
}

/// Two solutions closer than this (in every joint, radians or metres) are one.
/// Far below any tolerance a user sets: it only merges the copies that
/// coinciding branches (θB = ±π/2, s3 = 0) produce.
pub(crate) const DUPLICATE_EPS: f64 = 1e-12;

/// Whether two solutions are one: closer than [`DUPLICATE_EPS`] in every joint.
#[inline(always)]
pub(crate) fn same_solution<const N: usize>(a: &[f64; N], b: &[f64; N]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= DUPLICATE_EPS)
}

/// Adds every in-limit representation of `raw` (one value per joint, before
/// 2π shifts) to `out`, skipping duplicates.
#[inline(always)]
pub(crate) fn push_branch<const N: usize>(
    joints: &[Joint],
    raw: [f64; N],
    tol: f64,
    out: &mut Vec<[f64; N]>,
) {
    // Candidate values per joint: at most two each for limits up to 2π wide.
    let mut cands = [[0.0f64; 2]; N];
    let mut counts = [0usize; N];
    for i in 0..N {
        let joint = &joints[i];
        let n = if joint.kind.is_rotational() {
            let mut n = 0;
            angle_representations(raw[i], &joint.limits, tol, |a| {
                if n < 2 {
                    cands[i][n] = a;
                    n += 1;
                }
            });
            n
        } else if let Some(v) = within_tolerance(raw[i], &joint.limits, tol) {
            cands[i][0] = v;
            1
        } else {
            0
        };
        if n == 0 {
            return;
        }
        counts[i] = n;
    }
    // Cartesian product of the candidates. A count is 1 or 2, so the digit
    // of joint i is one bit of `code` or none (shifts, not divisions).
    let total: usize = counts.iter().product();
    for mut code in 0..total {
        let mut q = [0.0; N];
        for i in 0..N {
            let bits = counts[i] - 1;
            q[i] = cands[i][code & bits];
            code >>= bits;
        }
        if !out.iter().any(|s| same_solution(s, &q)) {
            out.push(q);
        }
    }
}

/// The smallest distance of `raw` (after any 2π shift for a rotational joint) from `limits`, and that value.
fn nearest_representation(kind: JointKind, limits: &JointLimits, raw: f64) -> (f64, f64) {
    if !kind.is_rotational() {
        return (limits.violation(raw), raw);
    }
    let centre = 0.5 * (limits.lower + limits.upper);
    let shifted = raw + TAU * ((centre - raw) / TAU).round();
    let mut best = (limits.violation(shifted), shifted);
    for s in [shifted - TAU, shifted + TAU] {
        let v = limits.violation(s);
        if v < best.0 {
            best = (v, s);
        }
    }
    best
}

/// Among the raw (limit-free) branches, the one whose worst joint violation
/// is smallest, as an [`KinError::UnreachableInLimits`] error; its `distance`
/// is the smallest miss of any branch clamped into the limits (`fk` gives the
/// tool point of a joint vector).
pub(crate) fn nearest_violation<const N: usize>(
    joints: &[Joint],
    target: &Point3<f64>,
    branches: &[[f64; N]],
    fk: impl Fn(&[f64]) -> Point3<f64>,
) -> KinError {
    let distance = branches
        .iter()
        .map(|raw| {
            let clamped: [f64; N] = std::array::from_fn(|i| {
                let (_, v) = nearest_representation(joints[i].kind, &joints[i].limits, raw[i]);
                joints[i].limits.clamp(v)
            });
            (fk(&clamped) - target).norm()
        })
        .fold(f64::INFINITY, f64::min);
    let mut best: Option<(f64, usize, f64)> = None;
    for raw in branches {
        let mut worst = (0.0, 0usize, raw[0]);
        for i in 0..N {
            let (v, value) = nearest_representation(joints[i].kind, &joints[i].limits, raw[i]);
            if v > worst.0 {
                worst = (v, i, value);
            }
        }
        if best.is_none_or(|b| worst.0 < b.0) {
            best = Some(worst);
        }
    }
    let (_, index, value) = best.unwrap_or((0.0, 0, f64::NAN));
    let joint = &joints[index];
    KinError::UnreachableInLimits {
        target: [target.x, target.y, target.z],
        distance,
        joint: joint.name.clone(),
        index,
        value,
        lower: joint.limits.lower,
        upper: joint.limits.upper,
        unit: joint.kind.unit(),
    }
}

/// Checks a closed-form arm's revolute limits: at most one full turn wide, so
/// every angle has at most two in-limit representations.
pub(crate) fn check_closed_form_limits(joints: &[Joint]) -> Result<()> {
    for j in joints {
        if j.kind.is_rotational() && j.limits.upper - j.limits.lower > TAU + 1e-12 {
            return Err(KinError::parameter(
                format!("{}.upper", j.name),
                j.limits.upper,
                format!(
                    "a closed-form arm's revolute limits may span at most 2π rad (lower is {}); use SerialChain for wider ranges",
                    j.limits.lower
                ),
            ));
        }
    }
    Ok(())
}

/// A length parameter: finite and > 0.
pub(crate) fn positive_length(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(KinError::parameter(
            name,
            value,
            "a length must be a finite number > 0 m",
        ))
    }
}
