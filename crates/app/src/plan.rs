//! From a motion request to a validated trajectory: endpoints solved, timing
//! resolved (every default and check in one place), every sample validated.

use std::fmt;
use std::str::FromStr;

use rprkin_kin::nalgebra::{Isometry3, Point3};
use rprkin_kin::{
    IkTarget, KinError, Profile, Timing, Trajectory, cartesian_trajectory, joint_trajectory,
    trapezoid_duration, validate_trajectory,
};
use serde::Serialize;

use crate::error::{AppError, Result};
use crate::robot::Robot;

/// Most samples (frames) a motion may have.
pub const MAX_SAMPLES: usize = 100_000;
/// Highest frame rate, frames/s (a GIF holds at most 100: its delays are hundredths of a second).
pub const MAX_FPS: f64 = 100.0;
/// Lowest frame rate, frames/s (one frame every 100 s).
pub const MIN_FPS: f64 = 0.01;
/// Samples of a motion without `frames` or `duration` (except the trapezoidal profile).
pub const DEFAULT_SAMPLES: usize = 60;
/// Frames per second when none is given.
pub const DEFAULT_FPS: f64 = 30.0;

/// Forward mode (joint vectors, SI units) or inverse mode (tool points,
/// metres; pitch in radians for arms with a tool pitch).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum Motion {
    /// From joint vector to joint vector.
    Forward {
        /// Start joint vector.
        from: Vec<f64>,
        /// Final joint vector.
        to: Vec<f64>,
    },
    /// From tool point to tool point.
    Inverse {
        /// Start point Ps, metres.
        from: [f64; 3],
        /// Final point Pf, metres.
        to: [f64; 3],
        /// Start and final tool pitch, radians (arms with a tool pitch only).
        pitch: Option<(f64, f64)>,
    },
}

impl Motion {
    /// Inverse mode from `from` to `to` (metres), with start and final pitch (radians) where the arm takes one.
    pub fn inverse(from: [f64; 3], to: [f64; 3], pitch: Option<(f64, f64)>) -> Self {
        Motion::Inverse { from, to, pitch }
    }

    /// `forward` or `inverse`.
    pub fn mode(&self) -> &'static str {
        match self {
            Motion::Forward { .. } => "forward",
            Motion::Inverse { .. } => "inverse",
        }
    }
}

/// Joint-space or Cartesian (straight tool line) motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PathKind {
    /// Interpolate joint values.
    #[default]
    Joint,
    /// Move the tool point on a straight line, IK at every sample.
    Cartesian,
}

impl PathKind {
    /// The names [`FromStr`] accepts: `joint`, `cartesian`.
    pub const NAMES: [&'static str; 2] = ["joint", "cartesian"];

    /// The kind's name.
    pub fn name(self) -> &'static str {
        match self {
            PathKind::Joint => "joint",
            PathKind::Cartesian => "cartesian",
        }
    }
}

impl fmt::Display for PathKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PathKind {
    type Err = KinError;

    fn from_str(s: &str) -> std::result::Result<Self, KinError> {
        rprkin_kin::parse_choice(
            "path",
            s,
            &[PathKind::Joint, PathKind::Cartesian],
            PathKind::name,
        )
    }
}

/// How many samples, over how long: at most two of frames, duration and fps decide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingRequest {
    /// Samples, start and end included (2 to [`MAX_SAMPLES`]).
    pub frames: Option<usize>,
    /// Duration, seconds (> 0).
    pub duration: Option<f64>,
    /// Samples per second (0 to [`MAX_FPS`]). Default [`DEFAULT_FPS`].
    pub fps: f64,
}

impl Default for TimingRequest {
    fn default() -> Self {
        TimingRequest {
            frames: None,
            duration: None,
            fps: DEFAULT_FPS,
        }
    }
}

/// What to plan: the motion's ends, the path between them, the profile and the timing.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRequest {
    /// The motion's ends.
    pub motion: Motion,
    /// Joint or Cartesian path. Default joint.
    pub path: PathKind,
    /// Time profile. Default quintic.
    pub profile: Profile,
    /// Samples and duration.
    pub timing: TimingRequest,
    /// Inverse mode: the configuration the start point's solution is nearest
    /// (default: the middle of the limits).
    pub seed: Option<Vec<f64>>,
}

impl MotionRequest {
    /// `motion` on a joint path with the quintic profile and default timing.
    pub fn new(motion: Motion) -> Self {
        MotionRequest {
            motion,
            path: PathKind::Joint,
            profile: Profile::Quintic,
            timing: TimingRequest::default(),
            seed: None,
        }
    }

    /// The robot's default motion with every other setting at its default.
    ///
    /// # Errors
    /// [`AppError::Request`] when the robot has no default motion (a URDF arm).
    pub fn default_for(robot: &Robot) -> Result<Self> {
        robot
            .default_motion()
            .cloned()
            .map(MotionRequest::new)
            .ok_or_else(|| {
                AppError::Request(format!(
                    "arm \"{}\" has no default motion: give its start and final joints or points",
                    robot.name()
                ))
            })
    }
}

/// A planned motion: the validated trajectory and the request it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Times and joint vectors, every sample inside the limits.
    pub trajectory: Trajectory,
    /// The motion, as requested.
    pub motion: Motion,
    /// The path kind.
    pub path: PathKind,
    /// The profile.
    pub profile: Profile,
    /// Samples per second (the GIF's and the recording's rate).
    pub fps: f64,
    /// The path the tool was programmed to follow, base frame, metres (a
    /// G-code program's points, arcs as chords), drawn in recordings; empty
    /// for other motions.
    pub program_path: Vec<Point3<f64>>,
}

impl Plan {
    /// A plan of a trajectory made elsewhere (validated against the robot's limits).
    ///
    /// # Errors
    /// [`KinError::Trajectory`] naming the first bad sample; [`AppError::InvalidOption`] for a bad `fps`.
    pub fn from_trajectory(
        robot: &Robot,
        trajectory: Trajectory,
        motion: Motion,
        path: PathKind,
        profile: Profile,
        fps: f64,
    ) -> Result<Self> {
        check_fps(fps)?;
        validate_trajectory(robot.model(), &trajectory)?;
        Ok(Plan {
            trajectory,
            motion,
            path,
            profile,
            fps,
            program_path: Vec::new(),
        })
    }

    /// Duration, seconds.
    pub fn duration(&self) -> f64 {
        self.trajectory.t.last().copied().unwrap_or(0.0)
    }
}

/// Checks a frame rate: [`MIN_FPS`] to [`MAX_FPS`] frames/s.
pub(crate) fn check_fps(fps: f64) -> Result<()> {
    if (MIN_FPS..=MAX_FPS).contains(&fps) {
        Ok(())
    } else {
        Err(AppError::option(
            "fps",
            fps,
            format!("must be {MIN_FPS} to {MAX_FPS} frames/s"),
        ))
    }
}

/// The joint vectors at both ends (a Cartesian path solves its end with the
/// other samples), and the points and pitches a Cartesian path runs between.
struct Ends {
    q0: Vec<f64>,
    q1: Option<Vec<f64>>,
    points: (Point3<f64>, Point3<f64>),
    pitch: Option<(f64, f64)>,
}

fn solve_ends(robot: &Robot, req: &MotionRequest) -> Result<Ends> {
    let arm = robot.model();
    match &req.motion {
        Motion::Forward { from, to } => {
            let (p0, p1) = (arm.fk(from)?, arm.fk(to)?);
            let pitch = arm.tool_pitch(from).zip(arm.tool_pitch(to));
            Ok(Ends {
                q0: from.clone(),
                q1: Some(to.clone()),
                points: (p0, p1),
                pitch,
            })
        }
        Motion::Inverse { from, to, pitch } => {
            let (ps, pf) = (Point3::from(*from), Point3::from(*to));
            let seed = req.seed.clone().unwrap_or_else(|| arm.mid_configuration());
            let q0 = arm.ik_nearest(&IkTarget::point(ps, pitch.map(|p| p.0)), &seed)?;
            // A Cartesian path meets an unreachable end at the first sample that leaves the workspace.
            let q1 = match req.path {
                PathKind::Joint => {
                    Some(arm.ik_nearest(&IkTarget::point(pf, pitch.map(|p| p.1)), &q0)?)
                }
                PathKind::Cartesian => None,
            };
            Ok(Ends {
                q0,
                q1,
                points: (ps, pf),
                pitch: *pitch,
            })
        }
    }
}

/// Samples and duration: given, or the defaults ([`DEFAULT_SAMPLES`] at the
/// frame rate; for the trapezoidal profile the shortest synchronised time at it).
fn resolve_timing(robot: &Robot, req: &MotionRequest, ends: &Ends) -> Result<Timing> {
    let TimingRequest {
        frames,
        duration,
        fps,
    } = req.timing;
    check_fps(fps)?;
    if let Some(d) = duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(AppError::option(
            "duration",
            d,
            "must be a finite number of seconds > 0",
        ));
    }
    let samples_for = |d: f64| (d * fps).round() + 1.0;
    let (samples, duration) = match (frames, duration, &req.profile) {
        (Some(n), Some(d), _) => (n as f64, d),
        (Some(n), None, _) => (n as f64, (n.max(2) - 1) as f64 / fps),
        (None, Some(d), _) => (samples_for(d), d),
        (
            None,
            None,
            Profile::Trapezoidal {
                max_velocity,
                max_acceleration,
            },
        ) => {
            let q1 = ends.q1.as_deref().unwrap_or(&ends.q0);
            let d =
                trapezoid_duration(robot.model(), &ends.q0, q1, max_velocity, max_acceleration)?
                    .max(1.0 / fps);
            ((d * fps - 1e-9).ceil() + 1.0, d)
        }
        (None, None, _) => (DEFAULT_SAMPLES as f64, (DEFAULT_SAMPLES - 1) as f64 / fps),
    };
    if !(2.0..=MAX_SAMPLES as f64).contains(&samples) {
        let option = if frames.is_none() && req.timing.duration.is_some() {
            "duration"
        } else {
            "frames"
        };
        let value = match (option, req.timing.duration) {
            ("duration", Some(d)) => d.to_string(),
            _ => samples.to_string(),
        };
        return Err(AppError::option(
            option,
            value,
            format!("a motion needs 2 to {MAX_SAMPLES} samples ({duration} s at {fps} frames/s)"),
        ));
    }
    Ok(Timing {
        samples: samples as usize,
        duration,
    })
}

/// The rate pictures play a plan's samples at: the requested fps, or where
/// frames and duration both were given (and so set the spacing), the
/// samples' own rate, within [`MIN_FPS`]…[`MAX_FPS`].
fn playback_rate(req: &TimingRequest, timing: Timing) -> f64 {
    match (req.frames, req.duration) {
        (Some(_), Some(d)) => ((timing.samples.max(2) - 1) as f64 / d).clamp(MIN_FPS, MAX_FPS),
        _ => req.fps,
    }
}

/// Plans a request: both ends solved (inverse mode) and validated, the timing
/// resolved, the trajectory sampled and every sample validated.
///
/// # Errors
/// [`AppError::Kin`] naming the bad endpoint or the first bad sample (its
/// index, time, joint, value and bound); [`AppError::InvalidOption`] for bad timing.
pub fn plan(robot: &Robot, req: &MotionRequest) -> Result<Plan> {
    let arm = robot.model();
    if req.path == PathKind::Cartesian && matches!(req.profile, Profile::Trapezoidal { .. }) {
        return Err(AppError::option(
            "profile",
            "trapezoidal",
            "the trapezoidal profile times joint-space paths only (use linear, cubic or quintic with a Cartesian path)",
        ));
    }
    let ends = solve_ends(robot, req)?;
    let timing = resolve_timing(robot, req, &ends)?;
    let trajectory = match (&ends.q1, req.path) {
        (Some(q1), PathKind::Joint) => joint_trajectory(arm, &ends.q0, q1, &req.profile, timing)?,
        _ => cartesian_trajectory(
            arm,
            &ends.points.0,
            &ends.points.1,
            ends.pitch,
            &ends.q0,
            &req.profile,
            timing,
        )?,
    };
    validate_trajectory(arm, &trajectory)?;
    Ok(Plan {
        trajectory,
        motion: req.motion.clone(),
        path: req.path,
        profile: req.profile.clone(),
        fps: playback_rate(&req.timing, timing),
        program_path: Vec::new(),
    })
}

/// Plans a joint-space motion through `waypoints` (two or more joint
/// vectors; [`rprkin_kin::via_trajectory`]), timed as [`plan`] times a
/// motion: `frames` and `duration` as given, else [`DEFAULT_SAMPLES`] (or
/// one per via point, when there are more) at the frame rate.
///
/// # Errors
/// [`AppError::InvalidOption`] for bad timing; [`AppError::Kin`] naming the
/// bad via point or sample, or too few via points or samples.
pub fn plan_via(robot: &Robot, waypoints: &[Vec<f64>], timing: TimingRequest) -> Result<Plan> {
    let (Some(first), Some(last)) = (waypoints.first(), waypoints.last()) else {
        return Err(AppError::Kin(KinError::InvalidParameter {
            name: "waypoints".into(),
            value: 0.0,
            reason: "a motion through via points needs at least 2 of them".into(),
        }));
    };
    let req = MotionRequest {
        timing: TimingRequest {
            frames: timing
                .frames
                .or((timing.duration.is_none()).then_some(DEFAULT_SAMPLES.max(waypoints.len()))),
            ..timing
        },
        ..MotionRequest::new(Motion::Forward {
            from: first.clone(),
            to: last.clone(),
        })
    };
    let ends = Ends {
        q0: first.clone(),
        q1: Some(last.clone()),
        points: (Point3::origin(), Point3::origin()),
        pitch: None,
    };
    let timing = resolve_timing(robot, &req, &ends)?;
    let trajectory = rprkin_kin::via_trajectory(robot.model(), waypoints, timing)?;
    Ok(Plan {
        trajectory,
        motion: req.motion,
        path: PathKind::Joint,
        profile: Profile::Quintic,
        fps: playback_rate(&req.timing, timing),
        program_path: Vec::new(),
    })
}

/// The frame rate of samples `t` when none is given: (samples − 1) / duration,
/// kept within [`MIN_FPS`]…[`MAX_FPS`].
fn sample_rate(t: &[f64]) -> f64 {
    let d = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    if t.len() < 2 || d <= 0.0 {
        return DEFAULT_FPS;
    }
    ((t.len() - 1) as f64 / d).clamp(MIN_FPS, MAX_FPS)
}

/// A plan of the user's samples ([`Trajectory::from_samples`]: times
/// strictly increasing, shifted to start at 0; every sample validated),
/// a joint motion from the first sample to the last with the linear profile
/// (the samples are taken as linear between them). `fps` is the rate of
/// pictures and recordings (one frame a sample); default: the samples' own
/// mean rate, within [`MIN_FPS`]…[`MAX_FPS`].
///
/// # Errors
/// [`AppError::Kin`] naming the bad time or sample; [`AppError::InvalidOption`] for a bad `fps`.
pub fn plan_samples(
    robot: &Robot,
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    fps: Option<f64>,
) -> Result<Plan> {
    let trajectory = Trajectory::from_samples(robot.model(), t, q)?;
    let fps = fps.unwrap_or_else(|| sample_rate(&trajectory.t));
    check_fps(fps)?;
    let motion = Motion::Forward {
        from: trajectory.q[0].clone(),
        to: trajectory.q[trajectory.len() - 1].clone(),
    };
    Ok(Plan {
        trajectory,
        motion,
        path: PathKind::Joint,
        profile: Profile::Linear,
        fps,
        program_path: Vec::new(),
    })
}

/// `plan` at evenly spaced times over its duration, linear between its
/// samples ([`Trajectory::resampled`]): `frames` samples, or one every
/// 1/`fps` s (rounded so that the last falls on the end; the plan's rate
/// becomes the spacing's). With neither, at the plan's own rate.
///
/// # Errors
/// [`AppError::InvalidOption`] for both at once, a bad `fps`, or a sample
/// count outside 2…[`MAX_SAMPLES`]; [`AppError::Kin`] for a sample that
/// fails the robot's [`validate`](rprkin_kin::Kinematics::validate) (a plan
/// of another arm).
pub fn resample(
    robot: &Robot,
    plan: &Plan,
    frames: Option<usize>,
    fps: Option<f64>,
) -> Result<Plan> {
    let duration = plan.duration();
    let samples = match (frames, fps) {
        (Some(_), Some(f)) => {
            return Err(AppError::option(
                "fps",
                f,
                "give frames or fps to resample, not both: the duration stays",
            ));
        }
        (Some(n), None) => n,
        (None, f) => {
            let f = f.unwrap_or(plan.fps);
            check_fps(f)?;
            ((duration * f).round() as usize + 1).max(2)
        }
    };
    if !(2..=MAX_SAMPLES).contains(&samples) {
        return Err(AppError::option(
            "frames",
            samples,
            format!("a motion needs 2 to {MAX_SAMPLES} samples ({duration} s)"),
        ));
    }
    let trajectory = plan.trajectory.resampled(samples)?;
    validate_trajectory(robot.model(), &trajectory)?;
    Ok(Plan {
        fps: sample_rate(&trajectory.t),
        trajectory,
        ..plan.clone()
    })
}

/// `plans` one after another ([`Trajectory::concatenate`]: each must start
/// where the one before ends). The motion runs from the first's start to the
/// last's end (inverse mode where every part is; else forward, joint vectors);
/// the path and profile are the parts' where they all agree (else joint,
/// linear); the rate is theirs where they all agree, else the samples' mean.
///
/// # Errors
/// [`AppError::Kin`] for no parts, a part that does not start where the one
/// before ends (naming the joint and the gap), or a sample outside the limits.
pub fn concatenate(robot: &Robot, plans: &[Plan]) -> Result<Plan> {
    let parts: Vec<Trajectory> = plans.iter().map(|p| p.trajectory.clone()).collect();
    let trajectory = Trajectory::concatenate(robot.model(), &parts)?;
    let (first, last) = (&plans[0], &plans[plans.len() - 1]);
    let motion = match (&first.motion, &last.motion) {
        (
            Motion::Inverse {
                from, pitch: p0, ..
            },
            Motion::Inverse { to, pitch: p1, .. },
        ) if plans
            .iter()
            .all(|p| matches!(p.motion, Motion::Inverse { .. })) =>
        {
            Motion::inverse(*from, *to, p0.zip(*p1).map(|(a, b)| (a.0, b.1)))
        }
        _ => Motion::Forward {
            from: trajectory.q[0].clone(),
            to: trajectory.q[trajectory.len() - 1].clone(),
        },
    };
    let all = |f: &dyn Fn(&Plan, &Plan) -> bool| plans.iter().all(|p| f(p, first));
    Ok(Plan {
        motion,
        path: if all(&|p, f| p.path == f.path) {
            first.path
        } else {
            PathKind::Joint
        },
        profile: if all(&|p, f| p.profile == f.profile) {
            first.profile.clone()
        } else {
            Profile::Linear
        },
        fps: if all(&|p, f| p.fps == f.fps) {
            first.fps
        } else {
            sample_rate(&trajectory.t)
        },
        trajectory,
        program_path: plans
            .iter()
            .flat_map(|p| p.program_path.iter().copied())
            .collect(),
    })
}

/// A straight-line motion of the tool pose from `t0` to `t1` (position on
/// the line, orientation by slerp; [`rprkin_kin::pose_trajectory`]) with
/// numeric IK at every sample, the first nearest `seed` (default the middle
/// of the limits), timed as [`plan`] times a motion. Recorded as an
/// inverse-mode Cartesian motion between the two positions.
///
/// # Errors
/// [`AppError::Kin`] naming the first sample that cannot be reached (its
/// index, time and why), or an arm without pose IK; [`AppError::InvalidOption`]
/// for bad timing or the trapezoidal profile.
pub fn plan_pose(
    robot: &Robot,
    (t0, t1): (&Isometry3<f64>, &Isometry3<f64>),
    seed: Option<&[f64]>,
    profile: &Profile,
    timing: TimingRequest,
) -> Result<Plan> {
    let arm = robot.model();
    let (p0, p1) = (t0.translation.vector, t1.translation.vector);
    let req = MotionRequest {
        path: PathKind::Cartesian,
        profile: profile.clone(),
        timing,
        seed: seed.map(<[f64]>::to_vec),
        ..MotionRequest::new(Motion::inverse(p0.into(), p1.into(), None))
    };
    if matches!(profile, Profile::Trapezoidal { .. }) {
        return Err(AppError::option(
            "profile",
            "trapezoidal",
            "the trapezoidal profile times joint-space paths only (use linear, cubic or quintic with a Cartesian path)",
        ));
    }
    let start = match seed {
        Some(s) => {
            arm.validate(s)?;
            s.to_vec()
        }
        None => arm.mid_configuration(),
    };
    let ends = Ends {
        q0: start.clone(),
        q1: None,
        points: (p0.into(), p1.into()),
        pitch: None,
    };
    let timing = resolve_timing(robot, &req, &ends)?;
    let trajectory = rprkin_kin::pose_trajectory(arm, t0, t1, &start, profile, timing)?;
    validate_trajectory(arm, &trajectory)?;
    Ok(Plan {
        trajectory,
        motion: req.motion,
        path: PathKind::Cartesian,
        profile: req.profile,
        fps: playback_rate(&req.timing, timing),
        program_path: Vec::new(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::robot::BuiltinArm;

    #[test]
    fn frames_and_duration_set_the_playback_rate() {
        let robot = Robot::builtin(BuiltinArm::Rpr);
        let motion = Motion::Forward {
            from: vec![0.0, 1.0, 0.0],
            to: vec![1.0, 2.0, 0.5],
        };
        let with = |frames, duration| {
            plan(
                &robot,
                &MotionRequest {
                    timing: TimingRequest {
                        frames,
                        duration,
                        fps: 30.0,
                    },
                    ..MotionRequest::new(motion.clone())
                },
            )
            .unwrap()
        };
        // 11 samples over 1 s play at 10 frames/s, in real time.
        let p = with(Some(11), Some(1.0));
        assert_eq!(p.fps, 10.0);
        // One of the two leaves the rate as asked.
        assert_eq!(with(Some(11), None).fps, 30.0);
        assert_eq!(with(None, Some(1.0)).fps, 30.0);
        // A rate a GIF cannot play is held at the most it can.
        assert_eq!(with(Some(1001), Some(1.0)).fps, MAX_FPS);
    }
}
