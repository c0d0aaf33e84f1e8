//! Trajectories: joint-space motion with a time profile, Cartesian straight
//! lines of the tool point, and validation of every sample.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Isometry3, Point3, Translation3};

use crate::error::{KinError, Result};
use crate::model::Kinematics;
use crate::numeric::IkTarget;

/// How a motion speeds up and slows down.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// Constant speed: `s(τ) = τ` (what the lab report did).
    Linear,
    /// Cubic, zero velocity at both ends: `s = 3τ² − 2τ³`.
    Cubic,
    /// Quintic, zero velocity and acceleration at both ends: `s = 10τ³ − 15τ⁴ + 6τ⁵`.
    Quintic,
    /// Trapezoidal velocity per joint under its velocity and acceleration limits
    /// (rad/s and rad/s², or m/s and m/s², one per joint), every joint timed to
    /// arrive together. Joint space only.
    Trapezoidal {
        /// Largest speed of each joint.
        max_velocity: Vec<f64>,
        /// Largest acceleration of each joint.
        max_acceleration: Vec<f64>,
    },
}

/// The kinds of [`Profile`], by name: what the command line and Python take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProfileKind {
    /// [`Profile::Linear`].
    Linear,
    /// [`Profile::Cubic`].
    Cubic,
    /// [`Profile::Quintic`].
    Quintic,
    /// [`Profile::Trapezoidal`].
    Trapezoidal,
}

impl ProfileKind {
    /// Every kind, in the order of [`ProfileKind::NAMES`].
    pub const ALL: [ProfileKind; 4] = [
        ProfileKind::Linear,
        ProfileKind::Cubic,
        ProfileKind::Quintic,
        ProfileKind::Trapezoidal,
    ];

    /// The names [`FromStr`] accepts.
    pub const NAMES: [&'static str; 4] = ["linear", "cubic", "quintic", "trapezoidal"];

    /// The kind's name (`linear`, `cubic`, `quintic`, `trapezoidal`).
    pub fn name(self) -> &'static str {
        match self {
            ProfileKind::Linear => "linear",
            ProfileKind::Cubic => "cubic",
            ProfileKind::Quintic => "quintic",
            ProfileKind::Trapezoidal => "trapezoidal",
        }
    }
}

impl fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ProfileKind {
    type Err = KinError;

    /// ```
    /// use rprkin_kin::ProfileKind;
    /// assert_eq!("cubic".parse::<ProfileKind>()?, ProfileKind::Cubic);
    /// assert_eq!(
    ///     "smooth".parse::<ProfileKind>().unwrap_err().to_string(),
    ///     "profile \"smooth\" is not one of: linear, cubic, quintic, trapezoidal"
    /// );
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        crate::error::parse_choice("profile", s, &ProfileKind::ALL, ProfileKind::name)
    }
}

impl Profile {
    /// The profile of `kind`; the trapezoidal one takes per-joint limits
    /// (SI units, one per joint), which no other kind takes.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] naming `max_velocity` or
    /// `max_acceleration` when the trapezoidal profile lacks one, or another
    /// profile is given one.
    pub fn new(
        kind: ProfileKind,
        max_velocity: Option<Vec<f64>>,
        max_acceleration: Option<Vec<f64>>,
    ) -> Result<Profile> {
        let missing = |name: &str| {
            KinError::parameter(
                name,
                f64::NAN,
                "the trapezoidal profile needs one limit per joint",
            )
        };
        match (kind, max_velocity, max_acceleration) {
            (ProfileKind::Trapezoidal, Some(max_velocity), Some(max_acceleration)) => {
                Ok(Profile::Trapezoidal {
                    max_velocity,
                    max_acceleration,
                })
            }
            (ProfileKind::Trapezoidal, None, _) => Err(missing("max_velocity")),
            (ProfileKind::Trapezoidal, _, None) => Err(missing("max_acceleration")),
            (other, v, a) if v.is_some() || a.is_some() => Err(KinError::parameter(
                if v.is_some() {
                    "max_velocity"
                } else {
                    "max_acceleration"
                },
                f64::NAN,
                format!("only the trapezoidal profile takes limits, not the {other} profile"),
            )),
            (ProfileKind::Linear, ..) => Ok(Profile::Linear),
            (ProfileKind::Cubic, ..) => Ok(Profile::Cubic),
            (ProfileKind::Quintic, ..) => Ok(Profile::Quintic),
        }
    }

    /// The profile's kind.
    pub fn kind(&self) -> ProfileKind {
        match self {
            Profile::Linear => ProfileKind::Linear,
            Profile::Cubic => ProfileKind::Cubic,
            Profile::Quintic => ProfileKind::Quintic,
            Profile::Trapezoidal { .. } => ProfileKind::Trapezoidal,
        }
    }

    /// Fraction of the motion done at normalised time `tau` ∈ [0, 1] (not for `Trapezoidal`).
    fn fraction(&self, tau: f64) -> f64 {
        match self {
            Profile::Cubic => tau * tau * (3.0 - 2.0 * tau),
            Profile::Quintic => tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
            _ => tau,
        }
    }

    /// The profile's name (`linear`, `cubic`, `quintic`, `trapezoidal`).
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// Samples of a motion: times (seconds) and joint vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Sample times, seconds, from 0.
    pub t: Vec<f64>,
    /// Joint vector at each sample.
    pub q: Vec<Vec<f64>>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Tool point at every sample, metres.
    pub fn points(&self, arm: &(impl Kinematics + ?Sized)) -> Vec<Point3<f64>> {
        self.q.iter().map(|q| arm.fk_point_unchecked(q)).collect()
    }

    /// Joint velocities at every sample (rad/s or m/s): central differences
    /// of the samples, one-sided at the ends ([`derivative`]). Second-order
    /// accurate inside, first-order at the ends; no profile is assumed, so
    /// it is the same for every kind of trajectory.
    ///
    /// ```
    /// use rprkin_kin::Trajectory;
    /// let tr = Trajectory { t: vec![0.0, 1.0, 2.0], q: vec![vec![0.0], vec![1.0], vec![4.0]] };
    /// assert_eq!(tr.velocities(), vec![vec![1.0], vec![2.0], vec![3.0]]);
    /// ```
    pub fn velocities(&self) -> Vec<Vec<f64>> {
        per_joint(&self.t, &self.q, 1)
    }

    /// Joint accelerations at every sample (rad/s² or m/s²): the same
    /// differences applied to [`velocities`](Trajectory::velocities).
    pub fn accelerations(&self) -> Vec<Vec<f64>> {
        per_joint(&self.t, &self.q, 2)
    }
}

/// Two joint vectors of a concatenation may differ by this much where one
/// part ends and the next begins (radians or metres).
pub const JOIN_TOLERANCE: f64 = 1e-9;

/// # Trajectories from samples
impl Trajectory {
    /// A trajectory from the user's samples: one joint vector per time, the
    /// times finite and strictly increasing (shifted so the first is 0), every
    /// joint vector validated against `arm`. Between samples it is taken as
    /// linear ([`at`](Trajectory::at)).
    ///
    /// ```
    /// use rprkin_kin::{Rpr, Trajectory};
    /// let tr = Trajectory::from_samples(&Rpr::default(), vec![10.0, 10.5, 11.0],
    ///     vec![vec![0.0, 1.0, 0.0], vec![0.2, 1.1, 0.0], vec![0.4, 1.2, 0.1]])?;
    /// assert_eq!(tr.t, [0.0, 0.5, 1.0]);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for fewer than 2 samples, a count of
    /// joint vectors that differs from the times, or times that are not
    /// finite and strictly increasing (naming the first bad one);
    /// [`KinError::Trajectory`] naming the first sample that fails
    /// [`Kinematics::validate`].
    pub fn from_samples(
        arm: &(impl Kinematics + ?Sized),
        t: Vec<f64>,
        q: Vec<Vec<f64>>,
    ) -> Result<Self> {
        if t.len() != q.len() || t.len() < 2 {
            return Err(KinError::parameter(
                "samples",
                t.len() as f64,
                format!(
                    "a trajectory needs one joint vector per time, at least 2 ({} times, {} joint vectors)",
                    t.len(),
                    q.len()
                ),
            ));
        }
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(KinError::parameter(
                format!("t[{k}]"),
                t[k],
                "sample times must be finite seconds",
            ));
        }
        if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(KinError::parameter(
                format!("t[{}]", k + 1),
                t[k + 1],
                format!("sample times must increase strictly (t[{k}] = {})", t[k]),
            ));
        }
        let t0 = t[0];
        let traj = Trajectory {
            t: t.iter().map(|v| v - t0).collect(),
            q,
        };
        validate_trajectory(arm, &traj)?;
        Ok(traj)
    }

    /// Duration, seconds (the last sample's time).
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// The joint vector at `time` (seconds, clamped to the trajectory), linear
    /// between the samples around it: inside the limits whenever the samples are.
    ///
    /// # Panics
    /// When the trajectory is empty.
    pub fn at(&self, time: f64) -> Vec<f64> {
        let n = self.t.len();
        let k = self.t.partition_point(|v| *v <= time);
        if k == 0 {
            return self.q[0].clone();
        }
        if k == n {
            return self.q[n - 1].clone();
        }
        let (ta, tb) = (self.t[k - 1], self.t[k]);
        let u = ((time - ta) / (tb - ta)).clamp(0.0, 1.0);
        self.q[k - 1]
            .iter()
            .zip(&self.q[k])
            .map(|(a, b)| a + u * (b - a))
            .collect()
    }

    /// The same motion at `samples` evenly spaced times over its duration
    /// (start and end kept exactly), linear between the old samples.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for fewer than 2 samples or a trajectory
    /// without duration.
    pub fn resampled(&self, samples: usize) -> Result<Trajectory> {
        let timing = Timing {
            samples,
            duration: self.duration(),
        }
        .validated()?;
        let t = timing.times();
        let q = t.iter().map(|ti| self.at(*ti)).collect();
        Ok(Trajectory { t, q })
    }

    /// `parts` one after another: each part's times shifted to start where
    /// the one before ends, and its first sample, which must equal the last
    /// sample before it within [`JOIN_TOLERANCE`], dropped.
    ///
    /// ```
    /// use rprkin_kin::{Rpr, Trajectory};
    /// let arm = Rpr::default();
    /// let a = Trajectory::from_samples(&arm, vec![0.0, 1.0], vec![vec![0.0, 1.0, 0.0], vec![0.5, 1.0, 0.0]])?;
    /// let b = Trajectory::from_samples(&arm, vec![0.0, 2.0], vec![vec![0.5, 1.0, 0.0], vec![0.5, 2.0, 0.0]])?;
    /// let ab = Trajectory::concatenate(&arm, &[a, b])?;
    /// assert_eq!(ab.t, [0.0, 1.0, 3.0]);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for no parts, or where a part does not
    /// start where the one before ends (naming the parts, the joint and the
    /// gap); [`KinError::Trajectory`] for a sample that fails
    /// [`Kinematics::validate`].
    pub fn concatenate(arm: &(impl Kinematics + ?Sized), parts: &[Trajectory]) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Err(KinError::parameter(
                "trajectories",
                0.0,
                "concatenating needs at least one trajectory",
            ));
        };
        let mut out = first.clone();
        for (i, part) in parts.iter().enumerate().skip(1) {
            let (Some(end), Some(start)) = (out.q.last(), part.q.first()) else {
                return Err(KinError::parameter(
                    format!("trajectories[{i}]"),
                    0.0,
                    "a trajectory to concatenate has no samples",
                ));
            };
            if let Some((j, gap)) = largest_step(end, start).filter(|(_, g)| *g > JOIN_TOLERANCE) {
                let (joint, unit) = arm
                    .joints()
                    .get(j)
                    .map_or(("?".to_owned(), String::new()), |jt| {
                        (jt.name.clone(), jt.kind.unit().to_string())
                    });
                return Err(KinError::parameter(
                    format!("trajectories[{i}]"),
                    gap,
                    format!(
                        "does not start where trajectories[{}] ends: joint \"{joint}\" (index {j}) would jump {gap:.6} {unit} (at most {JOIN_TOLERANCE:e})",
                        i - 1
                    ),
                ));
            }
            let shift = out.duration() - part.t[0];
            out.t.extend(part.t.iter().skip(1).map(|v| v + shift));
            out.q.extend(part.q.iter().skip(1).cloned());
        }
        validate_trajectory(arm, &out)?;
        Ok(out)
    }
}

/// Central differences of `y` over `t` (one-sided at the ends; 0 where two samples share a time).
pub fn derivative(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let dt = t[b] - t[a];
            if dt > 0.0 { (y[b] - y[a]) / dt } else { 0.0 }
        })
        .collect()
}

/// The `order`-th derivative of each joint's samples, row per sample.
fn per_joint(t: &[f64], q: &[Vec<f64>], order: usize) -> Vec<Vec<f64>> {
    let dof = q.first().map_or(0, Vec::len);
    let mut columns: Vec<Vec<f64>> = (0..dof)
        .map(|j| q.iter().map(|row| row[j]).collect())
        .collect();
    for _ in 0..order {
        for c in columns.iter_mut() {
            *c = derivative(t, c);
        }
    }
    (0..q.len())
        .map(|k| columns.iter().map(|c| c[k]).collect())
        .collect()
}

/// Sample count and duration of a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Samples, start and end included (≥ 2).
    pub samples: usize,
    /// Duration, seconds (> 0).
    pub duration: f64,
}

impl Timing {
    fn validated(self) -> Result<Self> {
        if self.samples < 2 {
            return Err(KinError::parameter(
                "samples",
                self.samples as f64,
                "a motion needs at least 2 samples",
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(KinError::parameter(
                "duration",
                self.duration,
                "must be a finite number of seconds > 0",
            ));
        }
        Ok(self)
    }

    /// Sample times from 0 to exactly `duration`.
    fn times(&self) -> Vec<f64> {
        let n = self.samples - 1;
        (0..=n)
            .map(|k| {
                if k == n {
                    self.duration
                } else {
                    self.duration * k as f64 / n as f64
                }
            })
            .collect()
    }
}

/// A sample of a trajectory failed: which one, when, and why.
fn at_sample(index: usize, time: f64, source: KinError) -> KinError {
    KinError::Trajectory {
        index,
        time,
        source: Box::new(source),
    }
}

/// Joint-space motion from `q0` to `q1` under `profile`, both ends validated.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for either end;
/// [`KinError::InvalidParameter`] for bad timing or profile limits; for
/// `Trapezoidal`, when a joint cannot make the move in the duration, naming it.
///
/// ```
/// use rprkin_kin::{Kinematics, Profile, Rpr, Timing, joint_trajectory};
/// let arm = Rpr::default();
/// let tr = joint_trajectory(&arm, &[0.0, 1.0, 0.0], &[1.0, 2.0, 0.5], &Profile::Quintic, Timing { samples: 11, duration: 2.0 })?;
/// assert_eq!(tr.len(), 11);
/// assert!((tr.q[5][1] - 1.5).abs() < 1e-12); // halfway in time is halfway in space for a symmetric profile
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
pub fn joint_trajectory(
    arm: &(impl Kinematics + ?Sized),
    q0: &[f64],
    q1: &[f64],
    profile: &Profile,
    timing: Timing,
) -> Result<Trajectory> {
    arm.validate(q0)?;
    arm.validate(q1)?;
    let timing = timing.validated()?;
    let t = timing.times();
    let q = match profile {
        Profile::Trapezoidal {
            max_velocity,
            max_acceleration,
        } => trapezoid(
            arm,
            q0,
            q1,
            max_velocity,
            max_acceleration,
            timing.duration,
            &t,
        )?,
        _ => t
            .iter()
            .map(|&ti| {
                let s = profile.fraction(ti / timing.duration);
                q0.iter().zip(q1).map(|(a, b)| a + s * (b - a)).collect()
            })
            .collect(),
    };
    Ok(Trajectory {
        t,
        q: exact_ends(q, q0, q1),
    })
}

/// Joint-space motion through `waypoints` (two or more joint vectors), at
/// rest at both ends and moving through every via point without stopping:
/// quintic Hermite segments with zero acceleration at the via points, so
/// position, velocity and acceleration are continuous.
///
/// * Each segment's share of the time is proportional to its largest joint
///   change, rounded to whole sample steps so that every via point is a
///   sample, exactly.
/// * At a via point each joint's velocity is the harmonic mean of the
///   neighbouring segments' slopes, or 0 where the joint turns back there
///   (Fritsch–Butland): no joint overshoots a via point it turns at.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for a via point (as a
/// [`KinError::Trajectory`] naming the sample it becomes); [`KinError::InvalidParameter`] for
/// fewer than two via points or fewer sample steps than segments; a sample
/// outside the limits, naming it.
///
/// ```
/// use rprkin_kin::{Rpr, Timing, via_trajectory};
/// let arm = Rpr::default();
/// let via = [vec![0.0, 1.0, 0.0], vec![0.5, 1.5, 0.2], vec![1.0, 1.0, 0.4]];
/// let tr = via_trajectory(&arm, &via, Timing { samples: 41, duration: 2.0 })?;
/// assert!(via.iter().all(|v| tr.q.contains(v))); // every via point is a sample
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
pub fn via_trajectory(
    arm: &(impl Kinematics + ?Sized),
    waypoints: &[Vec<f64>],
    timing: Timing,
) -> Result<Trajectory> {
    let timing = timing.validated()?;
    let k = waypoints.len();
    if k < 2 {
        return Err(KinError::parameter(
            "waypoints",
            k as f64,
            "a motion through via points needs at least 2 of them",
        ));
    }
    let steps = timing.samples - 1;
    if steps < k - 1 {
        return Err(KinError::parameter(
            "samples",
            timing.samples as f64,
            format!("{k} via points need at least {k} samples, one per via point"),
        ));
    }
    let t = timing.times();
    let dt = timing.duration / steps as f64;
    // Whole steps per segment, proportional to the largest joint change (largest remainder).
    let spans: Vec<f64> = waypoints
        .windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (b - a).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let total: f64 = spans.iter().sum();
    let free = steps - (k - 1);
    let share: Vec<f64> = spans
        .iter()
        .map(|s| {
            if total > 0.0 {
                s / total * free as f64
            } else {
                free as f64 / (k - 1) as f64
            }
        })
        .collect();
    let mut seg: Vec<usize> = share.iter().map(|x| 1 + x.floor() as usize).collect();
    let mut left = steps - seg.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..k - 1).collect();
    order.sort_by(|&a, &b| {
        let (fa, fb) = (share[a] - share[a].floor(), share[b] - share[b].floor());
        fb.total_cmp(&fa).then(a.cmp(&b))
    });
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        seg[i] += 1;
        left -= 1;
    }
    let h: Vec<f64> = seg.iter().map(|m| *m as f64 * dt).collect();
    // Each via point is checked as the sample it becomes.
    let mut at = 0;
    for (i, w) in waypoints.iter().enumerate() {
        arm.validate(w).map_err(|e| at_sample(at, t[at], e))?;
        at += seg.get(i).copied().unwrap_or(0);
    }
    // Velocities at the via points, joint by joint.
    let n = arm.dof();
    let mut v = vec![vec![0.0; n]; k];
    for i in 1..k - 1 {
        for j in 0..n {
            let d0 = (waypoints[i][j] - waypoints[i - 1][j]) / h[i - 1];
            let d1 = (waypoints[i + 1][j] - waypoints[i][j]) / h[i];
            v[i][j] = if d0 * d1 > 0.0 {
                2.0 * d0 * d1 / (d0 + d1)
            } else {
                0.0
            };
        }
    }
    let mut q = Vec::with_capacity(t.len());
    for (i, m) in seg.iter().enumerate() {
        let (p0, p1, v0, v1) = (&waypoints[i], &waypoints[i + 1], &v[i], &v[i + 1]);
        for step in 0..*m {
            let s = step as f64 / *m as f64;
            let (s3, s4, s5) = (s * s * s, s * s * s * s, s * s * s * s * s);
            let h01 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5;
            let h10 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5;
            let h11 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5;
            q.push(
                (0..n)
                    .map(|j| p0[j] + (p1[j] - p0[j]) * h01 + h[i] * (v0[j] * h10 + v1[j] * h11))
                    .collect(),
            );
        }
    }
    q.push(waypoints[k - 1].clone());
    let tr = Trajectory { t, q };
    validate_trajectory(arm, &tr)?;
    Ok(tr)
}

/// The samples with the ends exactly `q0` and `q1` and every value between
/// them (rounding in `a + s (b − a)` can land an ulp outside, and so outside a limit).
fn exact_ends(mut q: Vec<Vec<f64>>, q0: &[f64], q1: &[f64]) -> Vec<Vec<f64>> {
    for row in q.iter_mut() {
        for ((v, a), b) in row.iter_mut().zip(q0).zip(q1) {
            *v = v.clamp(a.min(*b), a.max(*b));
        }
    }
    if let Some(first) = q.first_mut() {
        first.copy_from_slice(q0);
    }
    if let Some(last) = q.last_mut() {
        last.copy_from_slice(q1);
    }
    q
}

/// The shortest time (seconds) in which a trapezoidal move from `q0` to `q1`
/// can be made under per-joint `vmax` and `amax`: the slowest joint's time.
///
/// # Errors
/// [`KinError::InvalidParameter`] for limit lists of the wrong length or
/// non-positive limits; the errors of [`Kinematics::validate`] for the ends.
///
/// ```
/// use rprkin_kin::{Rpr, trapezoid_duration};
/// // theta_a moves 1 rad at <= 1 rad/s, <= 2 rad/s²: 1/1 + 1/2 = 1.5 s.
/// let t = trapezoid_duration(&Rpr::default(), &[0.0, 1.0, 0.0], &[1.0, 1.0, 0.0], &[1.0; 3], &[2.0; 3])?;
/// assert!((t - 1.5).abs() < 1e-12);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
pub fn trapezoid_duration(
    arm: &(impl Kinematics + ?Sized),
    q0: &[f64],
    q1: &[f64],
    vmax: &[f64],
    amax: &[f64],
) -> Result<f64> {
    arm.validate(q0)?;
    arm.validate(q1)?;
    check_trapezoid_limits(arm.dof(), vmax, amax)?;
    Ok((0..arm.dof())
        .map(|i| min_time((q1[i] - q0[i]).abs(), vmax[i], amax[i]))
        .fold(0.0, f64::max))
}

/// Shortest time to move `d` at speed <= `v` and acceleration <= `a`.
fn min_time(d: f64, v: f64, a: f64) -> f64 {
    if d <= v * v / a {
        2.0 * (d / a).sqrt()
    } else {
        d / v + v / a
    }
}

fn check_trapezoid_limits(n: usize, vmax: &[f64], amax: &[f64]) -> Result<()> {
    for (name, v) in [("max_velocity", vmax), ("max_acceleration", amax)] {
        if v.len() != n {
            return Err(KinError::parameter(
                name,
                v.len() as f64,
                format!("needs one value per joint ({n})"),
            ));
        }
        if let Some(bad) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(KinError::parameter(
                name,
                *bad,
                "each limit must be a finite number > 0",
            ));
        }
    }
    Ok(())
}

fn trapezoid(
    arm: &(impl Kinematics + ?Sized),
    q0: &[f64],
    q1: &[f64],
    vmax: &[f64],
    amax: &[f64],
    duration: f64,
    t: &[f64],
) -> Result<Vec<Vec<f64>>> {
    let n = arm.dof();
    check_trapezoid_limits(n, vmax, amax)?;
    // Per joint: the cruise speed that makes the move in exactly `duration`,
    // accelerating at its limit: D = v (T − v/a), the smaller root.
    let mut plans = Vec::with_capacity(n);
    for i in 0..n {
        let d = (q1[i] - q0[i]).abs();
        let (v, a) = (vmax[i], amax[i]);
        let t_min = min_time(d, v, a);
        if t_min > duration * (1.0 + 1e-12) {
            let joint = &arm.joints()[i];
            return Err(KinError::parameter(
                "duration",
                duration,
                format!(
                    "joint \"{}\" needs at least {t_min:.3} s to move {d:.3} {unit} at velocity <= {v:.3} {unit}/s and acceleration <= {a:.3} {unit}/s²",
                    joint.name,
                    unit = joint.kind.unit()
                ),
            ));
        }
        let disc = (a * a * duration * duration - 4.0 * a * d).max(0.0);
        let cruise = if d == 0.0 {
            0.0
        } else {
            0.5 * (a * duration - disc.sqrt())
        };
        plans.push((d, cruise, a));
    }
    let distance_at = |(d, v, a): (f64, f64, f64), ti: f64| -> f64 {
        if d == 0.0 {
            return 0.0;
        }
        let ta = v / a;
        if ti < ta {
            0.5 * a * ti * ti
        } else if ti <= duration - ta {
            0.5 * a * ta * ta + v * (ti - ta)
        } else {
            let r = duration - ti;
            d - 0.5 * a * r * r
        }
    };
    Ok(t.iter()
        .map(|&ti| {
            (0..n)
                .map(|i| {
                    let s = distance_at(plans[i], ti).clamp(0.0, plans[i].0);
                    q0[i] + s * (q1[i] - q0[i]).signum()
                })
                .collect()
        })
        .collect())
}

/// Straight-line motion of the tool point from `p0` to `p1` (metres), the
/// four-joint arm's pitch going from `pitch0` to `pitch1` (radians), with IK at
/// every sample, each sample the solution nearest the previous one (starting
/// from `start`, a joint vector for the first sample's nearest solution).
///
/// # Errors
/// [`KinError::Trajectory`] naming the first sample whose point cannot be
/// reached, with its time and the IK error (distance outside the workspace, or
/// the joint limit); [`KinError::InvalidParameter`] for `Trapezoidal` or bad timing.
#[allow(clippy::too_many_arguments)]
pub fn cartesian_trajectory(
    arm: &(impl Kinematics + ?Sized),
    p0: &Point3<f64>,
    p1: &Point3<f64>,
    pitch: Option<(f64, f64)>,
    start: &[f64],
    profile: &Profile,
    timing: Timing,
) -> Result<Trajectory> {
    follow_line(arm, &Line::Point { p0, p1, pitch }, start, profile, timing)
}

/// The pose at fraction `s` of the way from `t0` to `t1`: the position on
/// the straight line, the rotation by spherical linear interpolation (the
/// shorter way round; when the two are half a turn apart either way is as
/// short, and the turn is about the axis of `t0⁻¹ t1` as nalgebra gives it).
pub fn pose_at(t0: &Isometry3<f64>, t1: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let p = t0.translation.vector + (t1.translation.vector - t0.translation.vector) * s;
    let r = t0
        .rotation
        .try_slerp(&t1.rotation, s, 1e-12)
        .unwrap_or_else(|| t0.rotation * (t0.rotation.inverse() * t1.rotation).powf(s));
    Isometry3::from_parts(Translation3::from(p), r)
}

/// Straight-line motion of the tool pose from `t0` to `t1`: the position
/// along the line, the orientation by slerp ([`pose_at`]), both at the
/// profile's fraction; numeric IK at every sample, the first nearest
/// `start`, each next reached continuously from the one before (as
/// [`cartesian_trajectory`] tracks its line). For arms that take pose
/// targets (a [`SerialChain`](crate::SerialChain)).
///
/// # Errors
/// [`KinError::Trajectory`] naming the first sample that cannot be reached
/// (not converged, or a jump a joint cannot make), with its time;
/// [`KinError::UnsupportedTarget`] for an arm without pose IK;
/// [`KinError::InvalidParameter`] for `Trapezoidal` or bad timing.
pub fn pose_trajectory(
    arm: &(impl Kinematics + ?Sized),
    t0: &Isometry3<f64>,
    t1: &Isometry3<f64>,
    start: &[f64],
    profile: &Profile,
    timing: Timing,
) -> Result<Trajectory> {
    follow_line(arm, &Line::Pose { t0, t1 }, start, profile, timing)
}

/// `line` sampled under `profile` and `timing`, IK at every sample: the
/// first nearest `start`, each next reached continuously from the one before.
fn follow_line(
    arm: &(impl Kinematics + ?Sized),
    line: &Line<'_>,
    start: &[f64],
    profile: &Profile,
    timing: Timing,
) -> Result<Trajectory> {
    if let Profile::Trapezoidal { .. } = profile {
        return Err(KinError::parameter(
            "profile",
            f64::NAN,
            "the trapezoidal profile is for joint-space motion only",
        ));
    }
    let timing = timing.validated()?;
    let t = timing.times();
    let mut q = Vec::with_capacity(t.len());
    let mut current = start.to_vec();
    let mut s_prev = 0.0;
    for (k, &ti) in t.iter().enumerate() {
        let s = profile.fraction(ti / timing.duration);
        let qk = if k == 0 {
            arm.ik_nearest(&line.at(s), &current)
        } else {
            line.track(arm, (s_prev, &current), s, CONTINUITY_DEPTH)
        }
        .map_err(|e| at_sample(k, ti, e))?;
        current.clone_from(&qk);
        s_prev = s;
        q.push(qk);
    }
    Ok(Trajectory { t, q })
}

/// The tool point through `points` (metres) at times `t` (seconds, from 0,
/// non-decreasing), at a fixed tool `pitch` (radians; arms with a tool pitch),
/// with IK at every point: the first the solution nearest `start`, each next
/// one reached continuously from the previous along the straight chord
/// between them (as [`cartesian_trajectory`] tracks its line). The path of a
/// G-code program, sampled within its tolerance.
///
/// # Errors
/// [`KinError::Trajectory`] naming the first point that cannot be reached
/// (distance outside the workspace, the joint limit, a jump a joint cannot
/// make), with its index and time; [`KinError::InvalidParameter`] when `t`
/// and `points` differ in length, are empty, or `t` is not finite and
/// non-decreasing from 0.
pub fn path_trajectory(
    arm: &(impl Kinematics + ?Sized),
    t: Vec<f64>,
    points: &[Point3<f64>],
    pitch: Option<f64>,
    start: &[f64],
) -> Result<Trajectory> {
    if t.len() != points.len() || t.is_empty() {
        return Err(KinError::parameter(
            "path samples",
            t.len() as f64,
            format!(
                "need one time per point, at least one ({} points)",
                points.len()
            ),
        ));
    }
    // Finite first, so that the order check compares numbers only.
    if !t.iter().all(|v| v.is_finite()) || t[0] != 0.0 || t.windows(2).any(|w| w[1] < w[0]) {
        return Err(KinError::parameter(
            "path times",
            t[0],
            "must be finite and non-decreasing from 0 s",
        ));
    }
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(t.len());
    let mut current = start.to_vec();
    for (k, (p, &ti)) in points.iter().zip(&t).enumerate() {
        let qk = if k == 0 {
            arm.ik_nearest(&IkTarget::point(*p, pitch), &current)
        } else {
            let line = Line::Point {
                p0: &points[k - 1],
                p1: p,
                pitch: pitch.map(|a| (a, a)),
            };
            line.track(arm, (0.0, &current), 1.0, CONTINUITY_DEPTH)
        }
        .map_err(|e| at_sample(k, ti, e))?;
        current.clone_from(&qk);
        q.push(qk);
    }
    Ok(Trajectory { t, q })
}

/// The largest step a joint may make between two IK solutions along a
/// Cartesian line before the step is split (radians or metres).
const CONTINUITY_STEP: f64 = 0.1;
/// How often a step may be halved: a step still larger than
/// [`CONTINUITY_STEP`] over 2⁻³⁰ of the line is a jump, not motion.
const CONTINUITY_DEPTH: u32 = 30;

/// A straight tool line with its pitch, or a pose path (straight line,
/// rotation by slerp), at path fraction `s` ∈ [0, 1].
enum Line<'a> {
    Point {
        p0: &'a Point3<f64>,
        p1: &'a Point3<f64>,
        pitch: Option<(f64, f64)>,
    },
    Pose {
        t0: &'a Isometry3<f64>,
        t1: &'a Isometry3<f64>,
    },
}

impl Line<'_> {
    fn at(&self, s: f64) -> IkTarget {
        match self {
            Line::Point { p0, p1, pitch } => {
                let p = *p0 + (*p1 - *p0) * s;
                IkTarget::point(p, pitch.map(|(a, b)| a + s * (b - a)))
            }
            Line::Pose { t0, t1 } => IkTarget::Pose(pose_at(t0, t1, s)),
        }
    }

    /// The solution at `s` reached continuously from `q` at `s0`: each step is
    /// the solution nearest the previous one, halved until no joint moves more
    /// than [`CONTINUITY_STEP`]; a joint that still jumps after
    /// [`CONTINUITY_DEPTH`] halvings (its limits or a singularity force a
    /// change of branch) is a [`KinError::JointJump`].
    fn track(
        &self,
        arm: &(impl Kinematics + ?Sized),
        (s0, q0): (f64, &[f64]),
        s1: f64,
        depth: u32,
    ) -> Result<Vec<f64>> {
        let q1 = arm.ik_nearest(&self.at(s1), q0)?;
        let Some((i, step)) = largest_step(q0, &q1) else {
            return Ok(q1);
        };
        if step <= CONTINUITY_STEP {
            return Ok(q1);
        }
        if depth == 0 {
            let joint = &arm.joints()[i];
            return Err(KinError::JointJump {
                joint: joint.name.clone(),
                index: i,
                from: q0[i],
                to: q1[i],
                unit: joint.kind.unit(),
            });
        }
        let mid = 0.5 * (s0 + s1);
        let qm = self.track(arm, (s0, q0), mid, depth - 1)?;
        self.track(arm, (mid, &qm), s1, depth - 1)
    }
}

/// The joint that moves most from `a` to `b`, and by how much.
fn largest_step(a: &[f64], b: &[f64]) -> Option<(usize, f64)> {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// Checks every sample: one joint vector per time, each of the right length, finite and inside the limits.
///
/// # Errors
/// [`KinError::Trajectory`] for the first bad sample, naming its index and time.
pub fn validate_trajectory(arm: &(impl Kinematics + ?Sized), traj: &Trajectory) -> Result<()> {
    if traj.t.len() != traj.q.len() {
        return Err(KinError::parameter(
            "trajectory",
            traj.q.len() as f64,
            "needs one joint vector per time",
        ));
    }
    for (k, (t, q)) in traj.t.iter().zip(&traj.q).enumerate() {
        arm.validate(q).map_err(|e| at_sample(k, *t, e))?;
    }
    Ok(())
}
