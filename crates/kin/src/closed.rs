//! Pieces shared by the closed-form solvers: tolerances, solution sets, branch bookkeeping.

use std::f64::consts::TAU;

use nalgebra::Point3;

use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits, angle_representations, within_tolerance};
use crate::model::IkSolutionSet;
use crate::simd::Lanes;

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

/// Checks that each of a batch's slices (`(name, length)`) has one entry
/// a point.
///
/// # Errors
/// [`KinError::InvalidParameter`] naming the first that does not.
pub(crate) fn check_batch_lengths(points: usize, slices: &[(&str, usize)]) -> Result<()> {
    for &(name, len) in slices {
        if len != points {
            return Err(KinError::parameter(
                format!("{name}.len()"),
                len as f64,
                format!("one entry a point: {points} points"),
            ));
        }
    }
    Ok(())
}

/// Rows of a closed-form IK batch in one group of SIMD lanes, one lane a row.
pub(crate) const LANE_ROWS: usize = 4;

/// |coordinate| (metres) under which a batch row takes the SIMD lanes: its
/// squares cannot overflow (the four-joint arm's one-target path hands the
/// `atan2` of a row with an infinite intermediate, beyond about 1e154 m, to
/// `f64::atan2`).
pub(crate) const LANE_COORD_LIMIT: f64 = 1e100;

/// A revolute joint's angles in lanes, by [`angle_representations`]'
/// operations: `value`, the smallest angle + 2πk ≥ lo (a value in
/// [lo, lo + 2π) kept as it is) clamped onto the limits, and masks.
pub(crate) struct Representation<L> {
    /// The first representation ≥ lo, clamped onto the limits.
    pub value: L,
    /// Whether it is ≤ hi: an in-limit value exists.
    pub inside: L,
    /// Whether 2π more is ≤ hi too: a second one exists (a lane with one
    /// goes through `push_branch`).
    pub second: L,
    /// Whether `value` lies on a bound.
    pub on_bound: L,
}

/// [`Representation`] of each lane's `angle` for a revolute joint with
/// `limits` and the limit tolerance `tol` (lo = lower − tol, hi = upper +
/// tol), the operations of `angle_representations` lane by lane.
#[inline(always)]
pub(crate) fn representation<L: Lanes>(
    limits: &JointLimits,
    tol: f64,
    angle: L,
) -> Representation<L> {
    let sp = |v: f64| angle.splat(v);
    let JointLimits { lower, upper } = *limits;
    let (lo, hi) = (lower - tol, upper + tol);
    let shifted = angle + sp(TAU) * ((sp(lo) - angle) / sp(TAU)).ceil();
    let shifted = shifted.simd_lt(sp(lo)).select(shifted + sp(TAU), shifted);
    let in_window = angle.simd_ge(sp(lo)) & angle.simd_lt(sp(lo + TAU));
    let a = in_window.select(angle, shifted);
    let value = a.fast_max(sp(lower)).fast_min(sp(upper));
    Representation {
        value,
        inside: sp(hi).simd_ge(a),
        second: sp(hi).simd_ge(a + sp(TAU)),
        on_bound: value.simd_eq(sp(lower)) | value.simd_eq(sp(upper)),
    }
}

/// [`within_tolerance`] lane by lane, for a prismatic joint: `value`
/// clamped onto the limits, `inside` where it lay within `tol` of them, no
/// second value.
#[inline(always)]
pub(crate) fn within_tolerance_x4<L: Lanes>(
    limits: &JointLimits,
    tol: f64,
    value: L,
) -> Representation<L> {
    let sp = |v: f64| value.splat(v);
    let JointLimits { lower, upper } = *limits;
    let clamped = value.fast_max(sp(lower)).fast_min(sp(upper));
    Representation {
        value: clamped,
        inside: value.simd_ge(sp(lower - tol)) & sp(upper + tol).simd_ge(value),
        second: sp(0.0),
        on_bound: clamped.simd_eq(sp(lower)) | clamped.simd_eq(sp(upper)),
    }
}

/// A joint's values in lanes as `push_branch` takes them by its kind:
/// [`representation`] for a rotational joint, [`within_tolerance_x4`] for a
/// prismatic one.
#[inline(always)]
pub(crate) fn joint_x4<L: Lanes>(joint: &Joint, tol: f64, value: L) -> Representation<L> {
    if joint.kind.is_rotational() {
        representation(&joint.limits, tol, value)
    } else {
        within_tolerance_x4(&joint.limits, tol, value)
    }
}

/// What a closed-form batch works out in its lanes for four rows (lane `k`
/// row `k`), for each of an arm's four limit-free branches `j` (in the
/// order its one-target path pushes them) and joint `i`: `value[j][i]`, the
/// joint's first in-limit value (clamped onto the limits); `keep[j]`, the
/// mask of the rows where the branch reaches and every joint has a value;
/// `on_bound[j]`, where a value lies on a bound; `distance[j]`, the squared
/// distance of the values from the current pose (`dist2`'s sum, in its
/// order); `second`, where a kept branch has a second representation of a
/// joint (then the row goes the one-target way).
pub(crate) struct BranchesX4<F, const N: usize> {
    pub value: [[F; N]; 4],
    pub keep: [F; 4],
    pub on_bound: [F; 4],
    pub distance: [F; 4],
    pub second: F,
}

impl<F: Lanes, const N: usize> BranchesX4<F, N> {
    /// Every lane and mask zero (`none`: lanes of 0.0), to be `set`.
    #[inline(always)]
    pub(crate) fn new(none: F) -> Self {
        BranchesX4 {
            value: [[none; N]; 4],
            keep: [none; 4],
            on_bound: [none; 4],
            distance: [none; 4],
            second: none,
        }
    }

    /// Branch `j`'s values from its joints' representations (`rep[i]` for
    /// joint `i`), where the branch `reached`, against `current`.
    #[inline(always)]
    pub(crate) fn set(
        &mut self,
        j: usize,
        reached: F,
        rep: &[Representation<F>; N],
        current: &[f64; N],
    ) {
        let none = reached.splat(0.0);
        let (mut all, mut two, mut bound, mut distance) = (reached, none, none, none);
        for (i, r) in rep.iter().enumerate() {
            all = all & r.inside;
            two = two | r.second;
            bound = bound | r.on_bound;
            let d = r.value - reached.splat(current[i]);
            distance = if i == 0 { d * d } else { distance + d * d };
            self.value[j][i] = r.value;
        }
        self.second = self.second | (all & two);
        self.keep[j] = all;
        self.on_bound[j] = bound;
        self.distance[j] = distance;
    }
}

/// Each row's branch nearest the current pose, chosen in the lanes (lane `k`
/// row `k`) as [`nearest`](IkSolutions::nearest) chooses among the
/// solutions `push_branch` would add: the branches in order, one that is
/// the [`same_solution`] as a branch already taken left out, and the first
/// of the smallest distance kept. `value` has the joints of that branch (NaN
/// where `found` is clear), and `on_bound` marks the rows where a branch
/// taken has a value on a bound, whose tool point `retain_on_target` would
/// check: those rows' `value` and `found` are not theirs.
pub(crate) struct NearestX4<F, const N: usize> {
    pub value: [F; N],
    pub found: F,
    pub on_bound: F,
}

/// [`NearestX4`] of four rows' branches, with no jump on the data. The row
/// by row choice it replaced in the four-joint arm's batch (a loop over a
/// row's branches, a jump for each test) cost, in `cachegrind`'s simulated
/// branch predictor on 100,000 random targets, 4.0 mispredicted jumps a
/// row and 748 instructions; with this choice 0.5 and 568, and with the
/// rows written out by [`put_rows`] 0.0 and 516 (523 through [`nearest_rows`]).
#[inline(always)]
pub(crate) fn nearest_x4<F: Lanes, const N: usize>(b: &BranchesX4<F, N>) -> NearestX4<F, N> {
    let none = b.second.splat(0.0);
    let eps = none.splat(DUPLICATE_EPS);
    let mut taken = [none; 4];
    let mut best = none.splat(f64::INFINITY);
    let mut out = NearestX4 {
        value: [none.splat(f64::NAN); N],
        found: none,
        on_bound: none,
    };
    for j in 0..4 {
        // `same_solution` with each branch taken before.
        let mut copy = none;
        for (&earlier, values) in taken[..j].iter().zip(&b.value[..j]) {
            let mut same = earlier;
            for (&x, &y) in values.iter().zip(&b.value[j]) {
                same = same & eps.simd_ge((x - y).abs());
            }
            copy = copy | same;
        }
        let take = b.keep[j] ^ (b.keep[j] & copy);
        taken[j] = take;
        out.on_bound = out.on_bound | (take & b.on_bound[j]);
        out.found = out.found | take;
        let nearer = take & b.distance[j].simd_lt(best);
        best = nearer.select(b.distance[j], best);
        for (v, &x) in out.value.iter_mut().zip(&b.value[j]) {
            *v = nearer.select(x, *v);
        }
    }
    out
}

/// The lanes of mask `m` that are set.
#[inline(always)]
pub(crate) fn mask_set<F: Lanes>(m: F) -> [bool; 4] {
    m.to_array().map(|v| v.to_bits() != 0)
}

/// A closed-form batch of `out.len()` rows, each answered with its nearest
/// solution (`out` and `found` as the arms' `ik_nearest_rows` fill them):
/// four rows at a time in the lanes (`lanes(k)`, the branches of rows
/// `k..k + 4`) where `in_lanes(k)`, and otherwise (a group out of the lanes'
/// range, a row with a second representation or a taken branch on a bound,
/// the rows after the last whole group) one row at a time by `one(k)`, the
/// one-target path. Returns the rows found.
///
/// `lanes` must be an `#[inline(always)]` closure. Left out of line, the
/// compiler builds it without the caller's AVX2 and every lane operation
/// in it becomes a call: the four-joint batch took 5,434 instructions a
/// row so, against 523 (`cachegrind`).
#[inline(always)]
pub(crate) fn nearest_rows<F: Lanes, const N: usize>(
    out: &mut [[f64; N]],
    found: &mut [bool],
    in_lanes: impl Fn(usize) -> bool,
    mut lanes: impl FnMut(usize) -> BranchesX4<F, N>,
    mut one: impl FnMut(usize) -> Option<[f64; N]>,
) -> usize {
    let put = |nearest: Option<[f64; N]>, q: &mut [f64; N], f: &mut bool| {
        *q = nearest.unwrap_or([f64::NAN; N]);
        *f = nearest.is_some();
        usize::from(*f)
    };
    let mut count = 0;
    let mut qs = out.chunks_exact_mut(LANE_ROWS);
    let mut fs = found.chunks_exact_mut(LANE_ROWS);
    let mut first = 0;
    for (q, f) in (&mut qs).zip(&mut fs) {
        if in_lanes(first) {
            let branches = lanes(first);
            let nearest = nearest_x4(&branches);
            let slow = mask_set(branches.second | nearest.on_bound);
            count += put_rows(&nearest, slow, |k| one(first + k), q, f);
        } else {
            for (k, (q, f)) in q.iter_mut().zip(f.iter_mut()).enumerate() {
                count += put(one(first + k), q, f);
            }
        }
        first += LANE_ROWS;
    }
    for (k, (q, f)) in qs
        .into_remainder()
        .iter_mut()
        .zip(fs.into_remainder())
        .enumerate()
    {
        count += put(one(first + k), q, f);
    }
    count
}

/// Writes four rows' answers from the lanes: row `k` takes `slow_row(k)`
/// (the one-target path) where `slow[k]`, else the lanes' `nearest` (NaN and
/// not found where it has none). Returns the rows found.
#[inline(always)]
pub(crate) fn put_rows<F: Lanes, const N: usize>(
    nearest: &NearestX4<F, N>,
    slow: [bool; 4],
    mut slow_row: impl FnMut(usize) -> Option<[f64; N]>,
    out: &mut [[f64; N]],
    found: &mut [bool],
) -> usize {
    let in_lanes = mask_set(nearest.found);
    let mut value = [[0.0; LANE_ROWS]; N];
    for (v, lanes) in value.iter_mut().zip(&nearest.value) {
        *v = lanes.to_array();
    }
    let mut count = 0;
    for (k, (q, f)) in out
        .iter_mut()
        .zip(found.iter_mut())
        .enumerate()
        .take(LANE_ROWS)
    {
        let nearest = if slow[k] {
            slow_row(k)
        } else {
            in_lanes[k].then(|| std::array::from_fn(|i| value[i][k]))
        };
        *q = nearest.unwrap_or([f64::NAN; N]);
        *f = nearest.is_some();
        count += usize::from(*f);
    }
    count
}
