//! Numeric inverse kinematics for any [`SerialChain`]: damped least squares
//! with Levenberg–Marquardt damping, iterates kept inside the joint limits,
//! and seeded random restarts.
//!
//! Each iteration solves `(J Jᵀ + λ I) y = e`, `Δq = Jᵀ y` (the damped
//! least-squares step, equal to `(JᵀJ + λ I)⁻¹ Jᵀ e`, with a 6 × 6 or 3 × 3
//! LDLᵀ solve whatever the number of joints), projects `q + Δq` onto the
//! limits, and accepts it only if the error shrinks. The damping follows
//! Sugihara (2011, "Solvability-unconcerned inverse kinematics by the
//! Levenberg–Marquardt method"): `λ = b · (κ‖e‖² + w)` with `κ` =
//! [`ERROR_DAMPING`], the floor `w` = `damping`, and a multiplier `b` that
//! grows by 10 after a rejected step and falls back by 10 after an accepted
//! one. Position errors are in metres and orientation errors in radians,
//! weighted alike. An attempt ends when the error is within tolerance, when
//! λ passes `max_damping` (stalled), or after `max_iterations`; the next
//! attempt starts from a uniformly random in-limit configuration drawn from an
//! RNG seeded with `rng_seed`, so results are reproducible. Short attempts
//! with many restarts beat long ones. Measured with `ik_stats` (1000 random
//! full poses at 1e-9 per seed), 12 iterations an attempt against 20 solved
//! every pose as well, and cut the 90th percentile on the 7-joint iiwa from
//! 19.5–25.3 µs to 17.6–18.7 µs (three seeds; median 5.5–5.8 µs both) and
//! on the UR5 from 64–65 µs to 45–46 µs (two seeds; median 7.9 → 10.1 and
//! 12.2 → 10.3 µs); 8 or 10 were slower on the iiwa.
//!
//! A random restart (not the seed's attempt, and not after the 40th) also
//! ends when it stalls: its error no longer falls by a fifth over two
//! iterations while it is still more than 1 cm plus 0.01 rad from the
//! target (see `STALL_RATIO`). In `ik_stats` on the iiwa, 40 % of the
//! attempts failed, and all but two of those spent their whole 12
//! iterations: half of all the iterations. Stopping the restarts that stall
//! cut a target's iterations from 16.9 to 15.9 on average and their 90th
//! percentile from 33 to 28, with every target still solved. Stopping the
//! seed's attempt too would have saved more (13.7 on average) but, when a
//! moving target was followed from the last answer, it gave up on more
//! seeds and so jumped to far-off solutions more often; and when every
//! restart could stop, targets on the joint limits that only slow descents
//! reach failed more often (6 of 20,000 against 1), until the attempts
//! after the 40th ran their whole budget again (1). Over six such walks of
//! 20,000 targets the rule as it stands failed 5 targets against 3 without
//! it (`docs/benchmarks-history.md` has the runs).

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Matrix6xX, Point3, Rotation3, Translation3, UnitQuaternion,
    Vector3, Vector6,
};
use rand::SeedableRng as _;
use rand::rngs::SmallRng;

use crate::chain::SerialChain;
use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, wrap_to_pi};
use crate::model::Kinematics;
use crate::simd::{Lanes as _, Level};

/// How far a pose target may be from a rigid transform (entries of `RᵀR − I`,
/// of the bottom row, and of `|q| − 1` for a quaternion).
pub const RIGID_TOLERANCE: f64 = 1e-9;

/// Weight `κ` of the squared error in the damping `λ = b · (κ‖e‖² + w)` of numeric IK.
pub const ERROR_DAMPING: f64 = 0.1;

/// What inverse kinematics should reach.
///
/// Which kinds an arm takes: the RPR arm a position; the four-joint arm a
/// position with its tool pitch; a [`SerialChain`] (numeric IK) a position or a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkTarget {
    /// A tool point, metres; orientation free.
    Position(Point3<f64>),
    /// A tool point, metres, and the tool pitch in the arm's vertical plane,
    /// radians (the four-joint arm's t2 + t3 + t4).
    PositionPitch {
        /// The tool point, metres.
        position: Point3<f64>,
        /// The tool pitch, radians.
        pitch: f64,
    },
    /// A full tool pose.
    Pose(Isometry3<f64>),
}

impl IkTarget {
    /// A position target, or a position-and-pitch one when `pitch` is given (radians).
    pub fn point(position: Point3<f64>, pitch: Option<f64>) -> Self {
        match pitch {
            Some(pitch) => IkTarget::PositionPitch { position, pitch },
            None => IkTarget::Position(position),
        }
    }

    /// A pose target from a 4 × 4 homogeneous matrix, checked to be a rigid
    /// transform within [`RIGID_TOLERANCE`]: finite, `RᵀR = I` (largest
    /// entry error), `det R = +1`, bottom row `[0, 0, 0, 1]`. Nothing is
    /// projected: a matrix that is not rigid is an error.
    ///
    /// # Errors
    /// [`KinError::NonFiniteTarget`] for NaN or infinity;
    /// [`KinError::InvalidTarget`] naming the failed check and its value.
    ///
    /// ```
    /// use rprkin_kin::{IkTarget, KinError, nalgebra::Matrix4};
    /// assert!(IkTarget::pose_from_matrix(&Matrix4::identity()).is_ok());
    /// let mirror = Matrix4::from_diagonal(&[1.0, 1.0, -1.0, 1.0].into());
    /// assert!(matches!(IkTarget::pose_from_matrix(&mirror), Err(KinError::InvalidTarget { .. })));
    /// ```
    pub fn pose_from_matrix(m: &Matrix4<f64>) -> Result<Self> {
        if let Some(v) = m.iter().find(|v| !v.is_finite()) {
            return Err(KinError::NonFiniteTarget {
                what: "pose",
                value: *v,
            });
        }
        let bottom = m.fixed_view::<1, 4>(3, 0);
        let row_error = (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax();
        if row_error > RIGID_TOLERANCE {
            return Err(KinError::InvalidTarget {
                what: "bottom row error",
                value: row_error,
                allowed: "the bottom row must be [0, 0, 0, 1]",
            });
        }
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let ortho = (r.transpose() * r - Matrix3::identity()).amax();
        if ortho > RIGID_TOLERANCE {
            return Err(KinError::InvalidTarget {
                what: "rotation orthonormality error max|RᵀR − I|",
                value: ortho,
                allowed: "at most 1e-9",
            });
        }
        let det = r.determinant();
        if det < 0.0 {
            return Err(KinError::InvalidTarget {
                what: "rotation determinant",
                value: det,
                allowed: "a rotation has determinant +1; this one mirrors",
            });
        }
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        Ok(IkTarget::Pose(Isometry3::from_parts(
            Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
            rotation,
        )))
    }

    /// What kind of target this is, in words (`"position"`, `"position and pitch"`, `"pose"`).
    pub fn kind(&self) -> &'static str {
        match self {
            IkTarget::Position(_) => "position",
            IkTarget::PositionPitch { .. } => "position and pitch",
            IkTarget::Pose(_) => "pose",
        }
    }

    /// The target's tool point, metres.
    pub fn position(&self) -> Point3<f64> {
        match self {
            IkTarget::Position(p) | IkTarget::PositionPitch { position: p, .. } => *p,
            IkTarget::Pose(t) => t.translation.vector.into(),
        }
    }
}

/// Stopping criteria and settings of numeric IK, with documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumericIkOptions {
    /// Success when the tool point is within this distance, metres. Default `1e-9`.
    pub position_tolerance: f64,
    /// Success when the tool orientation is within this angle, radians (pose targets). Default `1e-9`.
    pub orientation_tolerance: f64,
    /// Iterations per attempt (a random restart that stalls stops sooner:
    /// see the module docs). Default 12.
    pub max_iterations: usize,
    /// Attempts in all: the seed, then random restarts. Default 100.
    pub max_attempts: usize,
    /// Damping floor `w` (m² or rad²), the damping that remains as the error vanishes. Default `1e-6`.
    pub damping: f64,
    /// An attempt counts as stalled when λ grows past this. Default `1e6`.
    pub max_damping: f64,
    /// Seed of the restart RNG. Default 0.
    pub rng_seed: u64,
    /// Weight of each error row (x, y, z, rx, ry, rz; Robotics Toolbox's
    /// `mask` as 0 and 1). A 0 leaves that row free: `[0, 0, 0, 1, 1, 1]`
    /// on a pose target asks for the orientation alone, `[1, 1, 1, 0, 0, 0]`
    /// for the position alone. The tolerances apply to the weighted errors
    /// (`√w` times each row). Default all 1.
    pub weights: [f64; 6],
    /// Keep revolute joints this far inside their limits, radians: every
    /// iterate, restart and answer lies in `[lower + m, upper − m]` (a bound
    /// that is infinite stays so). Default 0.
    pub angular_margin: f64,
    /// The same for prismatic joints, metres. Default 0.
    pub linear_margin: f64,
}

impl Default for NumericIkOptions {
    fn default() -> Self {
        NumericIkOptions {
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            max_iterations: 12,
            max_attempts: 100,
            damping: 1e-6,
            max_damping: 1e6,
            rng_seed: 0,
            weights: [1.0; 6],
            angular_margin: 0.0,
            linear_margin: 0.0,
        }
    }
}

impl NumericIkOptions {
    fn validated(&self) -> Result<()> {
        for (k, w) in self.weights.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(KinError::parameter(
                    format!("weights[{k}]"),
                    *w,
                    "must be a finite number >= 0",
                ));
            }
        }
        if self.weights.iter().all(|w| *w == 0.0) {
            return Err(KinError::parameter(
                "weights",
                0.0,
                "at least one error row must have a weight > 0",
            ));
        }
        for (name, v) in [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("damping", self.damping),
            ("max_damping", self.max_damping),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KinError::parameter(name, v, "must be a finite number > 0"));
            }
        }
        for (name, v) in [
            ("angular_margin", self.angular_margin),
            ("linear_margin", self.linear_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(KinError::parameter(name, v, "must be a finite number >= 0"));
            }
        }
        for (name, v) in [
            ("max_iterations", self.max_iterations),
            ("max_attempts", self.max_attempts),
        ] {
            if v == 0 {
                return Err(KinError::parameter(name, 0.0, "must be at least 1"));
            }
        }
        Ok(())
    }
}

/// The joints with their limits narrowed by the options' margins, or
/// `None` when both margins are 0.
///
/// # Errors
/// [`KinError::InvalidParameter`] naming the margin and the first joint
/// whose range is not wider than twice it.
fn narrowed(joints: &[Joint], opts: &NumericIkOptions) -> Result<Option<Vec<Joint>>> {
    if opts.angular_margin == 0.0 && opts.linear_margin == 0.0 {
        return Ok(None);
    }
    joints
        .iter()
        .map(|j| {
            let (name, m, unit) = match j.kind {
                JointKind::Prismatic => ("linear_margin", opts.linear_margin, "m"),
                _ => ("angular_margin", opts.angular_margin, "rad"),
            };
            let mut j = j.clone();
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            if lo.is_finite() && hi.is_finite() && hi - lo <= 2.0 * m {
                return Err(KinError::parameter(
                    name,
                    m,
                    format!(
                        "joint \"{}\" spans only {:.6} {unit} ([{lo}, {hi}]): twice the margin must be less",
                        j.name,
                        hi - lo
                    ),
                ));
            }
            j.limits.lower = lo + m;
            j.limits.upper = hi - m;
            Ok(j)
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// A converged numeric IK answer.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericIkSolution {
    /// The joint vector, inside the limits (continuous joints wrapped into (−π, π]).
    pub q: Vec<f64>,
    /// Remaining position error, metres.
    pub position_error: f64,
    /// Remaining orientation error, radians (0 for position targets).
    pub orientation_error: f64,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Attempts used (1 when the seed converged).
    pub attempts: usize,
}

/// Error vector (position rows, then orientation rows) of pose `t` against
/// `target`, each row times `√w` (`root_w`), and the weighted position and
/// orientation errors.
fn error(target: &IkTarget, t: &Isometry3<f64>, root_w: &Vector6<f64>) -> (Vector6<f64>, f64, f64) {
    let e = raw_error(target, t).component_mul(root_w);
    let pe = e.fixed_rows::<3>(0).norm();
    let oe = e.fixed_rows::<3>(3).norm();
    (e, pe, oe)
}

/// The weights' square roots, and whether they are all 1.
fn root_weights(opts: &NumericIkOptions) -> (Vector6<f64>, bool) {
    let w = Vector6::from_iterator(opts.weights.iter().map(|w| w.sqrt()));
    (w, opts.weights.iter().all(|w| *w == 1.0))
}

/// Scales the Jacobian's rows by `√w` (skipped for unit weights).
fn weigh_rows(j: &mut Matrix6xX<f64>, root_w: &Vector6<f64>, unit: bool) {
    if !unit {
        for (r, w) in root_w.iter().enumerate() {
            j.row_mut(r).scale_mut(*w);
        }
    }
}

/// Unweighted error vector of pose `t` against `target`: position rows, then orientation rows.
fn raw_error(target: &IkTarget, t: &Isometry3<f64>) -> Vector6<f64> {
    match target {
        // Numeric IK refuses pitch targets before it iterates; treated as the position alone.
        IkTarget::Position(p) | IkTarget::PositionPitch { position: p, .. } => {
            let ep = p.coords - t.translation.vector;
            Vector6::new(ep.x, ep.y, ep.z, 0.0, 0.0, 0.0)
        }
        IkTarget::Pose(goal) => {
            let ep = goal.translation.vector - t.translation.vector;
            let er: Vector3<f64> = (goal.rotation * t.rotation.inverse()).scaled_axis();
            Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
        }
    }
}

/// The damped step `Jᵀ (J Jᵀ + λ I)⁻¹ e` into `dq`, over the joints marked
/// `active` (the others get 0): the position rows alone (3 × 3) or all six.
#[inline(always)]
fn damped_step(
    j: &Matrix6xX<f64>,
    e: &Vector6<f64>,
    lambda: f64,
    position_only: bool,
    active: &[bool],
    dq: &mut [f64],
) -> bool {
    simd_dispatch!(|s| if position_only {
        damped_step_rows::<_, 3>(s, j, &[e[0], e[1], e[2]], lambda, active, dq)
    } else {
        damped_step_rows::<_, 6>(s, j, &(*e).into(), lambda, active, dq)
    })
}

/// `J Jᵀ + λ I` over the first `R` ≤ 6 rows and the active columns of the
/// column-major 6-row `j`: row k of the result is kept in two groups of
/// lanes (entries 0..4 and 4..6) through the loop over the columns, each
/// entry summing its products `v[r] · v[k]` in the order of the columns (the
/// bits of the scalar sum).
#[inline(always)]
fn normal_matrix<S: Level, const R: usize>(
    simd: S,
    j: &[f64],
    lambda: f64,
    active: &[bool],
) -> [[f64; R]; R] {
    let zero = simd.lanes([0.0; 4]);
    let (mut lo, mut hi) = ([zero; R], [zero; R]);
    for k in 0..R {
        let mut d = [0.0; 8];
        d[k] = lambda;
        lo[k] = simd.lanes([d[0], d[1], d[2], d[3]]);
        hi[k] = simd.lanes([d[4], d[5], d[6], d[7]]);
    }
    for (c, _) in j.chunks_exact(6).zip(active).filter(|(_, on)| **on) {
        let (vlo, vhi) = (
            simd.lanes([c[0], c[1], c[2], c[3]]),
            simd.lanes([c[4], c[5], 0.0, 0.0]),
        );
        for k in 0..R {
            let b = zero.splat(c[k]);
            lo[k] = lo[k] + vlo * b;
            if R > 4 {
                hi[k] = hi[k] + vhi * b;
            }
        }
    }
    let mut a = [[0.0; R]; R];
    for (row, (l, h)) in a.iter_mut().zip(lo.iter().zip(&hi)) {
        let (l, h) = (l.to_array(), h.to_array());
        for (r, x) in row.iter_mut().enumerate() {
            *x = if r < 4 { l[r] } else { h[r - 4] };
        }
    }
    a
}

/// [`damped_step`] on the first `R` rows of `j`, in fixed-size arrays: the
/// solve is most of an iteration's arithmetic, and nalgebra's general
/// Cholesky spent several times the flops' worth on it.
#[inline(always)]
fn damped_step_rows<S: Level, const R: usize>(
    simd: S,
    j: &Matrix6xX<f64>,
    e: &[f64; R],
    lambda: f64,
    active: &[bool],
    dq: &mut [f64],
) -> bool {
    let a = normal_matrix::<S, R>(simd, j.as_slice(), lambda, active);
    let Some(y) = ldlt_solve(&a, e) else {
        return false;
    };
    // Column-major: the columns are the chunks of 6; their first R rows.
    for ((d, on), c) in dq.iter_mut().zip(active).zip(j.as_slice().chunks_exact(6)) {
        *d = if *on {
            (0..R).map(|r| c[r] * y[r]).sum()
        } else {
            0.0
        };
    }
    true
}

/// `A⁻¹ b` for a symmetric positive-definite `A` (its lower triangle is
/// read) by the LDLᵀ factorisation, `A = L D Lᵀ` with `L` unit lower
/// triangular; `None` when a pivot `D[i]` is not positive (or not finite),
/// which damping `λ > 0` rules out for finite Jacobians.
///
/// The solve is a chain of dependent operations, so its time is its
/// latency: a pivot of the Cholesky form `L Lᵀ` waits for a square root and
/// then a division, one of LDLᵀ for a division alone. On the 2-core Zen 4
/// the 6 × 6 solve took about half the time (121–162 ns against 243–252 in
/// one timing loop), and the iiwa's numeric IK spent the same iterations on the
/// 1,000 targets of `ik_stats` with it.
// Indices, as in the textbook formulas the loops follow.
#[allow(clippy::needless_range_loop)]
#[inline]
fn ldlt_solve<const R: usize>(a: &[[f64; R]; R], b: &[f64; R]) -> Option<[f64; R]> {
    // Row i of L, and w[i][k] = L[i][k] · D[k] (reused by the later rows).
    let mut l = [[0.0; R]; R];
    let mut w = [[0.0; R]; R];
    let mut d_inv = [0.0; R];
    for i in 0..R {
        for k in 0..i {
            let mut v = a[i][k];
            for m in 0..k {
                v -= w[i][m] * l[k][m];
            }
            w[i][k] = v;
            l[i][k] = v * d_inv[k];
        }
        let mut d = a[i][i];
        for m in 0..i {
            d -= w[i][m] * l[i][m];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        d_inv[i] = 1.0 / d;
    }
    // L z = b, then D Lᵀ y = z.
    let mut y = *b;
    for i in 0..R {
        for m in 0..i {
            y[i] -= l[i][m] * y[m];
        }
    }
    for i in (0..R).rev() {
        y[i] *= d_inv[i];
        for m in i + 1..R {
            y[i] -= l[m][i] * y[m];
        }
    }
    Some(y)
}

/// The step over the joints that can move: a joint on a limit whose step
/// pushes it further out is taken out and the step solved again without it,
/// so the others make up for it instead of the step being clipped.
fn limited_step(
    joints: &[Joint],
    q: &[f64],
    system: (&Matrix6xX<f64>, &Vector6<f64>, f64, bool),
    active: &mut [bool],
    dq: &mut [f64],
) -> bool {
    let (j, e, lambda, position_only) = system;
    active.fill(true);
    loop {
        if !damped_step(j, e, lambda, position_only, active, dq) {
            return false;
        }
        let mut changed = false;
        for (((act, d), qi), joint) in active.iter_mut().zip(dq.iter()).zip(q).zip(joints) {
            let blocked =
                (*qi >= joint.limits.upper && *d > 0.0) || (*qi <= joint.limits.lower && *d < 0.0);
            if *act && blocked {
                *act = false;
                changed = true;
            }
        }
        if !changed {
            return true;
        }
    }
}

/// # Numeric inverse kinematics
impl SerialChain {
    /// Solves for a joint vector that puts the tool at `target`, starting
    /// from `seed` (or the middle of the limits), with random restarts:
    /// [`solve_numeric`] on this chain.
    ///
    /// # Errors
    /// As [`solve_numeric`].
    ///
    /// ```
    /// use rprkin_kin::{IkTarget, Kinematics, NumericIkOptions, Rpr, SerialChain};
    /// let chain = SerialChain::from_urdf_str(&Rpr::default().to_urdf(), None)?;
    /// let goal = chain.fk(&[0.4, 1.1, 0.3])?;
    /// let sol = chain.ik(&IkTarget::Position(goal), None, &NumericIkOptions::default())?;
    /// assert!((chain.fk(&sol.q)? - goal).norm() < 1e-9);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn ik(
        &self,
        target: &IkTarget,
        seed: Option<&[f64]>,
        opts: &NumericIkOptions,
    ) -> Result<NumericIkSolution> {
        solve_numeric(self, target, seed, opts)
    }
}

/// Scratch space of one numeric IK solve, reused across attempts.
struct Scratch {
    jac: Matrix6xX<f64>,
    /// The Jacobian at the trial iterate: computed with its pose (one pass
    /// over the chain for both) and kept when the step is accepted.
    trial_jac: Matrix6xX<f64>,
    dq: Vec<f64>,
    trial: Vec<f64>,
    active: Vec<bool>,
}

impl Scratch {
    /// Scratch space for an arm of `n` joints.
    fn new(n: usize) -> Self {
        Scratch {
            jac: Matrix6xX::zeros(n),
            trial_jac: Matrix6xX::zeros(n),
            dq: vec![0.0; n],
            trial: vec![0.0; n],
            active: vec![true; n],
        }
    }
}

/// Checks the target: a kind numeric IK takes, every number finite; returns whether it is position-only.
fn check_numeric_target(arm: &(impl Kinematics + ?Sized), target: &IkTarget) -> Result<bool> {
    let (position_only, finite) = match target {
        IkTarget::PositionPitch { .. } => {
            return Err(KinError::UnsupportedTarget {
                arm: arm.name().to_owned(),
                target: target.kind(),
                supported: "a position or a pose (numeric IK)",
            });
        }
        IkTarget::Position(p) => (true, p.coords.iter().all(|v| v.is_finite())),
        IkTarget::Pose(t) => (
            false,
            t.translation
                .vector
                .iter()
                .chain(t.rotation.coords.iter())
                .all(|v| v.is_finite()),
        ),
    };
    if !finite {
        return Err(KinError::NonFiniteTarget {
            what: "pose",
            value: f64::NAN,
        });
    }
    if let IkTarget::Pose(t) = target {
        let norm_error = (t.rotation.coords.norm() - 1.0).abs();
        if norm_error > RIGID_TOLERANCE {
            return Err(KinError::InvalidTarget {
                what: "quaternion length error ||q| − 1|",
                value: norm_error,
                allowed: "at most 1e-9: a rotation is a unit quaternion",
            });
        }
    }
    Ok(position_only)
}

/// Smallest damping floor, m² or rad² (keeps the 6 × 6 solve well posed).
const MIN_DAMPING: f64 = 1e-20;

/// An attempt whose errors are within this factor of the tolerances when its
/// iterations run out gets `max_iterations` more, up to [`MAX_EXTENSIONS`] times.
const NEAR_FACTOR: f64 = 1e6;
const MAX_EXTENSIONS: usize = 3;

/// An attempt counts as near only within this of the target as well
/// (metres, radians), whatever the tolerances: at a tolerance of 1e-6,
/// `NEAR_FACTOR` alone would call every attempt within a metre near and
/// extend hopeless ones (measured on the iiwa, 3000 random poses at 1e-6:
/// p90 85 iterations, against 33 with the cap; at 1e-9 nothing changes).
const NEAR_CAP: f64 = 1e-3;

/// A random restart stops as stalled when, after at least `STALL_AFTER`
/// iterations and an accepted step, its error `pe + oe` (metres plus
/// radians, weighted) is still above `STALL_RATIO` times what it was two
/// iterations before, and above `STALL_FLOOR`: a descent that converges
/// shrinks its error faster than that, one that is caught in a local minimum
/// or on the limits shrinks it little, and a fresh random start is the
/// better use of the iterations left. A rejected step is not counted
/// against an attempt (it raises the damping, and `max_damping` ends an
/// attempt that keeps failing), and neither is a descent within 1 cm plus
/// 0.01 rad of the target, which is where damped least squares converges
/// fastest.
const STALL_AFTER: usize = 3;
const STALL_RATIO: f64 = 0.8;
const STALL_FLOOR: f64 = 1e-2;

/// The attempts that may stop as stalled: the restarts up to this one. The
/// first attempt (the seed, often the current pose) always runs its full
/// budget, so that a solution near the seed is not traded for one from a
/// random start; and attempts after this one do too, for the targets that
/// only slow descents reach.
const STALL_ATTEMPTS: usize = 40;

fn near(pe: f64, oe: f64, opts: &NumericIkOptions) -> bool {
    pe <= (NEAR_FACTOR * opts.position_tolerance).min(NEAR_CAP)
        && oe <= (NEAR_FACTOR * opts.orientation_tolerance).min(NEAR_CAP)
}

/// One attempt: damped least-squares steps from `q` (updated in place) until
/// the tolerances are met, the damping passes its ceiling, the iterations
/// run out, or (`may_stall`) it stalls. `goal` is the target and whether it
/// is position-only. Returns the position and orientation errors and the
/// iterations spent.
fn descend(
    arm: &(impl Kinematics + ?Sized),
    joints: &[Joint],
    goal: (&IkTarget, bool),
    opts: &NumericIkOptions,
    q: &mut Vec<f64>,
    s: &mut Scratch,
    may_stall: bool,
) -> (f64, f64, usize) {
    let (target, position_only) = goal;
    let converged =
        |pe: f64, oe: f64| pe <= opts.position_tolerance && oe <= opts.orientation_tolerance;
    let mut boost = 1.0;
    let (root_w, unit) = root_weights(opts);
    let pose = arm.jacobian_into(q, &mut s.jac);
    weigh_rows(&mut s.jac, &root_w, unit);
    let (mut e, mut pe, mut oe) = error(target, &pose, &root_w);
    let mut cost = e.norm_squared();
    let mut iterations = 0;
    let mut budget = opts.max_iterations;
    let mut extensions = 0;
    // pe + oe after the last two iterations (index: iterations % 2).
    let mut recent = [f64::INFINITY; 2];
    // Whether the last step was accepted (a rejected one raises the damping instead).
    let mut accepted = false;
    while iterations < budget {
        if converged(pe, oe) {
            break;
        }
        let now = pe + oe;
        if may_stall
            && accepted
            && iterations >= STALL_AFTER
            && now > STALL_RATIO * recent[iterations % 2]
            && now > STALL_FLOOR
        {
            break;
        }
        recent[iterations % 2] = now;
        iterations += 1;
        if iterations == budget && extensions < MAX_EXTENSIONS && near(pe, oe, opts) {
            // Nearly there (within NEAR_FACTOR of the tolerances and NEAR_CAP): finish here
            // rather than start again from a random configuration.
            budget += opts.max_iterations;
            extensions += 1;
        }
        // Near the solution the damping floor gives way to the error itself
        // (λ ∝ ‖e‖², Yamashita–Fukushima), so ill-conditioned directions still
        // converge fast instead of being halved at every step.
        let floor = opts.damping.min(cost).max(MIN_DAMPING);
        let lambda = boost * (ERROR_DAMPING * cost + floor);
        if !limited_step(
            joints,
            q,
            (&s.jac, &e, lambda, position_only),
            &mut s.active,
            &mut s.dq,
        ) {
            boost *= 10.0;
            continue;
        }
        for ((t, qi), (d, joint)) in s
            .trial
            .iter_mut()
            .zip(q.iter())
            .zip(s.dq.iter().zip(joints))
        {
            *t = joint.limits.clamp(qi + d);
        }
        // The trial's pose and Jacobian in one pass: most steps are accepted,
        // and an accepted step would need its Jacobian next anyway.
        let trial_pose = arm.jacobian_into(&s.trial, &mut s.trial_jac);
        let (te, tpe, toe) = error(target, &trial_pose, &root_w);
        let tcost = te.norm_squared();
        if tcost < cost {
            std::mem::swap(q, &mut s.trial);
            std::mem::swap(&mut s.jac, &mut s.trial_jac);
            (e, pe, oe, cost) = (te, tpe, toe, tcost);
            accepted = true;
            boost = (boost * 0.1).max(1.0);
            weigh_rows(&mut s.jac, &root_w, unit);
        } else {
            accepted = false;
            boost *= 10.0;
            if lambda > opts.max_damping {
                break;
            }
        }
    }
    (pe, oe, iterations)
}

/// Checks a numeric IK request without solving it: the options, the
/// target's kind and numbers, and the margins against the arm's joints (what
/// [`solve_numeric`] refuses before it iterates; a batch checks once).
///
/// # Errors
/// As [`solve_numeric`], less [`KinError::NotConverged`] and the seed's errors.
pub fn check_numeric_request(
    arm: &(impl Kinematics + ?Sized),
    target: &IkTarget,
    opts: &NumericIkOptions,
) -> Result<()> {
    checked_request(arm, target, opts).map(|_| ())
}

/// [`check_numeric_request`], returning whether the target is position-only
/// and the joints narrowed by the margins.
fn checked_request(
    arm: &(impl Kinematics + ?Sized),
    target: &IkTarget,
    opts: &NumericIkOptions,
) -> Result<(bool, Option<Vec<Joint>>)> {
    opts.validated()?;
    let position_only = check_numeric_target(arm, target)?;
    if position_only && opts.weights[..3].iter().all(|w| *w == 0.0) {
        return Err(KinError::parameter(
            "weights",
            0.0,
            "x, y and z are all 0, which leaves nothing of a position target to solve: orientation-only IK needs a pose target",
        ));
    }
    Ok((position_only, narrowed(arm.joints(), opts)?))
}

/// Numeric IK on any arm (see the module docs): a joint vector that puts the
/// tool at `target`, starting from `seed` (or the middle of the limits), with
/// random restarts. Every iterate, and so the answer, lies inside the joint limits.
///
/// # Errors
/// [`KinError::NonFiniteTarget`] for a NaN or infinite target;
/// [`KinError::InvalidTarget`] for a pose whose quaternion is not of unit length;
/// [`KinError::UnsupportedTarget`] for a pitch target (a generic arm has no
/// pitch); the errors of [`Kinematics::validate`] for the seed;
/// [`KinError::InvalidParameter`] for bad options; and
/// [`KinError::NotConverged`] with the best joint vector and its residuals
/// when no attempt reached the tolerances.
pub fn solve_numeric<K: Kinematics + ?Sized>(
    arm: &K,
    target: &IkTarget,
    seed: Option<&[f64]>,
    opts: &NumericIkOptions,
) -> Result<NumericIkSolution> {
    let (position_only, narrow) = checked_request(arm, target, opts)?;
    let n = arm.dof();
    let joints = narrow.as_deref().unwrap_or(arm.joints());
    let mut q: Vec<f64> = match seed {
        Some(s) => {
            arm.validate(s)?;
            // A seed inside the limits but inside a margin starts at the margin.
            s.iter()
                .zip(joints)
                .map(|(v, j)| j.limits.clamp(*v))
                .collect()
        }
        None => arm
            .mid_configuration()
            .iter()
            .zip(joints)
            .map(|(v, j)| j.limits.clamp(*v))
            .collect(),
    };
    let mut rng = SmallRng::seed_from_u64(opts.rng_seed);
    let mut scratch = Scratch::new(n);
    let mut best: (f64, Vec<f64>, f64, f64) =
        (f64::INFINITY, q.clone(), f64::INFINITY, f64::INFINITY);
    let mut iterations = 0;
    for attempt in 1..=opts.max_attempts {
        if attempt > 1 {
            crate::joint::random_configuration_into(joints, &mut rng, &mut q);
        }
        let (pe, oe, spent) = descend(
            arm,
            joints,
            (target, position_only),
            opts,
            &mut q,
            &mut scratch,
            (2..=STALL_ATTEMPTS).contains(&attempt),
        );
        iterations += spent;
        let score = pe / opts.position_tolerance + oe / opts.orientation_tolerance;
        if score < best.0 {
            best.0 = score;
            best.1.copy_from_slice(&q);
            (best.2, best.3) = (pe, oe);
        }
        if pe <= opts.position_tolerance && oe <= opts.orientation_tolerance {
            for (v, j) in q.iter_mut().zip(arm.joints()) {
                if j.kind == JointKind::Continuous {
                    *v = wrap_to_pi(*v);
                }
            }
            return Ok(NumericIkSolution {
                q,
                position_error: pe,
                orientation_error: oe,
                iterations,
                attempts: attempt,
            });
        }
    }
    Err(KinError::NotConverged {
        best_q: best.1,
        position_error: best.2,
        orientation_error: best.3,
        position_tolerance: opts.position_tolerance,
        orientation_tolerance: opts.orientation_tolerance,
        iterations,
        attempts: opts.max_attempts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, SMatrix};
    use rand::RngExt as _;

    /// The fixed-size solve against nalgebra's Cholesky on random damped
    /// normal matrices `J Jᵀ + λ I`, from well to badly conditioned.
    #[test]
    fn ldlt_solve_agrees_with_nalgebras_cholesky() {
        let mut rng = SmallRng::seed_from_u64(13);
        for k in 0..2000 {
            let cols = 1 + k % 9;
            let j = nalgebra::DMatrix::<f64>::from_fn(6, cols, |_, _| rng.random_range(-2.0..2.0));
            let lambda = [1e-12, 1e-6, 1e-2, 1.0][k % 4];
            let a6: Matrix6<f64> = Matrix6::from_fn(|r, c| (j.row(r) * j.row(c).transpose())[0])
                + Matrix6::identity() * lambda;
            let b = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let want = a6.cholesky().unwrap().solve(&b);
            let rows: [[f64; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| a6[(r, c)]));
            let got = ldlt_solve(&rows, &b.into()).unwrap();
            // Both solves are backward stable: they may differ by a few
            // rounding errors times the condition number (largest over
            // smallest eigenvalue), relative to the solution's size.
            let cond = |e: &[f64]| {
                let (lo, hi) = e
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
                hi / lo
            };
            let bound6 =
                64.0 * f64::EPSILON * cond(a6.symmetric_eigenvalues().as_slice()) * want.norm();
            for i in 0..6 {
                let err = (got[i] - want[i]).abs();
                assert!(err <= bound6, "case {k}: {got:?} against {want:?}");
            }
            // The 3 × 3 form on the position rows.
            let a3 = SMatrix::<f64, 3, 3>::from_fn(|r, c| a6[(r, c)]);
            let b3 = nalgebra::Vector3::new(b[0], b[1], b[2]);
            let want3 = a3.cholesky().unwrap().solve(&b3);
            let rows3: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| a3[(r, c)]));
            let got3 = ldlt_solve(&rows3, &[b[0], b[1], b[2]]).unwrap();
            let bound3 =
                64.0 * f64::EPSILON * cond(a3.symmetric_eigenvalues().as_slice()) * want3.norm();
            for i in 0..3 {
                assert!(
                    (got3[i] - want3[i]).abs() <= bound3,
                    "case {k}: {got3:?} against {want3:?}"
                );
            }
        }
    }

    /// `J Jᵀ + λ I` in lanes, on the baseline lanes and through the
    /// dispatch (AVX2 where the CPU has it), has the bits of the scalar sum
    /// of `v[r] · v[k]` over the active columns in their order.
    #[test]
    fn the_normal_matrix_in_lanes_has_the_scalar_sums_bits() {
        fn check<const R: usize>(j: &[f64], lambda: f64, active: &[bool]) {
            let mut want = [[0.0; R]; R];
            for (r, row) in want.iter_mut().enumerate() {
                row[r] = lambda;
            }
            for (v, _) in j.chunks_exact(6).zip(active).filter(|(_, on)| **on) {
                for (k, row) in want.iter_mut().enumerate() {
                    for (x, vr) in row.iter_mut().zip(v) {
                        *x += vr * v[k];
                    }
                }
            }
            let base = normal_matrix::<_, R>(crate::simd::Base, j, lambda, active);
            let fast: [[f64; R]; R] =
                simd_dispatch!(|s| normal_matrix::<_, R>(s, j, lambda, active));
            let bits = |a: &[[f64; R]; R]| {
                a.as_flattened()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&base), bits(&want), "baseline lanes");
            assert_eq!(bits(&fast), bits(&want), "dispatched lanes");
        }
        let mut rng = SmallRng::seed_from_u64(17);
        for k in 0..3000 {
            let cols = 1 + k % 12;
            let j: Vec<f64> = (0..6 * cols).map(|_| rng.random_range(-2.0..2.0)).collect();
            let active: Vec<bool> = (0..cols).map(|_| rng.random_bool(0.8)).collect();
            let lambda = [0.0, 1e-20, 1e-3, 0.5][k % 4];
            check::<6>(&j, lambda, &active);
            check::<3>(&j, lambda, &active);
        }
    }

    /// "Near" is within a millionfold of the tolerances and a millimetre
    /// (milliradian) of the target.
    #[test]
    fn an_attempt_is_near_within_a_millimetre_at_most() {
        let at = |tol: f64| NumericIkOptions {
            position_tolerance: tol,
            orientation_tolerance: tol,
            ..NumericIkOptions::default()
        };
        assert!(near(5e-4, 5e-4, &at(1e-9)));
        assert!(!near(2e-3, 0.0, &at(1e-9)));
        assert!(!near(0.5, 0.0, &at(1e-6)));
        assert!(!near(0.0, 0.5, &at(1e-6)));
        assert!(near(9e-4, 9e-4, &at(1e-6)));
        assert!(!near(2e-6, 0.0, &at(1e-12)));
        assert!(near(5e-7, 5e-7, &at(1e-12)));
    }

    #[test]
    fn ldlt_solve_refuses_what_is_not_positive_definite() {
        let b = [1.0, 1.0];
        assert!(ldlt_solve(&[[1.0, 0.0], [2.0, 1.0]], &b).is_none()); // indefinite
        assert!(ldlt_solve(&[[0.0, 0.0], [0.0, 1.0]], &b).is_none()); // singular
        assert!(ldlt_solve(&[[f64::NAN, 0.0], [0.0, 1.0]], &b).is_none());
        assert!(ldlt_solve(&[[f64::INFINITY, 0.0], [0.0, 1.0]], &b).is_none());
        let y = ldlt_solve(&[[4.0, 0.0], [2.0, 2.0]], &[2.0, 3.0]).unwrap();
        // [[4, 2], [2, 2]] y = [2, 3]: y = [-0.5, 2].
        assert!((y[0] + 0.5).abs() < 1e-15 && (y[1] - 2.0).abs() < 1e-15);
    }

    fn iiwa() -> SerialChain {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/iiwa14.urdf");
        SerialChain::from_urdf_file(p, None).unwrap()
    }

    /// A descent towards a point out of reach stops making progress at the
    /// edge of the workspace: a restart that may stall stops there, after
    /// at least `STALL_AFTER` iterations, and the same descent that may not
    /// runs its whole budget, for little more.
    #[test]
    fn a_restart_stops_when_it_stalls_and_the_seeds_attempt_does_not() {
        let arm = iiwa();
        let opts = NumericIkOptions::default();
        let far = IkTarget::Position(Point3::new(3.0, 0.0, 0.5));
        let start = arm.mid_configuration();
        let run = |may_stall: bool| {
            let mut q = start.clone();
            let r = descend(
                &arm,
                arm.joints(),
                (&far, true),
                &opts,
                &mut q,
                &mut Scratch::new(7),
                may_stall,
            );
            (r, q)
        };
        let ((pe_full, _, spent_full), _) = run(false);
        let ((pe_cut, _, spent_cut), _) = run(true);
        assert_eq!(spent_full, opts.max_iterations);
        assert!(
            (STALL_AFTER..opts.max_iterations).contains(&spent_cut),
            "{spent_cut}"
        );
        // The rest of the budget won 2.4 % (2.057 m against 2.106 m).
        assert!(
            pe_full > 1.5 && pe_cut >= pe_full && pe_cut < 1.05 * pe_full,
            "{pe_cut} {pe_full}"
        );
        // Through `solve_numeric`: the seed's attempt runs its budget, the
        // restarts stop early.
        let opts = NumericIkOptions {
            max_attempts: 4,
            ..opts
        };
        match solve_numeric(&arm, &far, None, &opts).unwrap_err() {
            KinError::NotConverged {
                iterations,
                attempts,
                ..
            } => {
                assert_eq!(attempts, 4);
                assert!(
                    (opts.max_iterations + 3 * STALL_AFTER..4 * opts.max_iterations)
                        .contains(&iterations),
                    "{iterations}"
                );
            }
            other => panic!("{other}"),
        }
    }

    /// A descent that converges is not taken for a stalled one: from starts
    /// within 0.3 rad of a solution, every restart that may stall reaches
    /// the full pose in as many iterations as one that may not.
    #[test]
    fn a_converging_restart_does_not_stall() {
        let arm = iiwa();
        let opts = NumericIkOptions::default();
        let mut rng = SmallRng::seed_from_u64(5);
        for _ in 0..300 {
            let q0: Vec<f64> = arm
                .joints()
                .iter()
                .map(|j| rng.random_range(j.limits.lower + 0.3..=j.limits.upper - 0.3))
                .collect();
            let goal = IkTarget::Pose(arm.fk_pose_unchecked(&q0));
            let start: Vec<f64> = q0.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
            let run = |may_stall: bool| {
                let mut q = start.clone();
                descend(
                    &arm,
                    arm.joints(),
                    (&goal, false),
                    &opts,
                    &mut q,
                    &mut Scratch::new(7),
                    may_stall,
                )
            };
            let (pe, oe, spent) = run(true);
            assert!(pe <= 1e-9 && oe <= 1e-9, "{pe} {oe} after {spent}");
            assert_eq!(run(false).2, spent);
        }
    }
}
