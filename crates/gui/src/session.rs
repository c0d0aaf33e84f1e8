//! What the window shows and edits, without any widget: the arm, its joint
//! values, the typed fields and their errors, the IK solutions, the planned
//! animation and where its timeline is. Every computation goes to
//! `rprkin-app` (planning, scenes) or `rprkin-kin` (FK, IK, validation).

use rprkin_app::plan::DEFAULT_FPS;
use rprkin_app::scene::{Animation, Decorations, View, arm_scene, target_marker};
use rprkin_app::{Motion, MotionRequest, PathKind, Plan, Robot, TimingRequest, plan};
use rprkin_kin::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rprkin_kin::{IkSolutionSet, IkTarget, Joint, KinError, Profile, ProfileKind};
use rprkin_render::Scene;

/// Forward mode (joints in, tool point out) or inverse mode (target in, joints out).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Set the joints, read the tool pose.
    Forward,
    /// Give a target, solve for the joints.
    Inverse,
}

/// The tool pose read out: point, roll–pitch–yaw and, for the four-joint arm, the pitch φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readouts {
    /// Tool point, metres.
    pub point: Point3<f64>,
    /// Roll, pitch, yaw of the tool frame (x–y–z fixed axes), radians.
    pub rpy: (f64, f64, f64),
    /// Tool pitch t2 + t3 + t4, radians (arms with a tool pitch).
    pub tool_pitch: Option<f64>,
}

impl Readouts {
    /// The readouts as one copyable line: `Px Py Pz` in metres, then roll, pitch, yaw (and φ) in degrees.
    pub fn text(&self) -> String {
        let (r, p, y) = self.rpy;
        let mut s = format!(
            "Px {:.4} m  Py {:.4} m  Pz {:.4} m  roll {:.2}°  pitch {:.2}°  yaw {:.2}°",
            self.point.x,
            self.point.y,
            self.point.z,
            r.to_degrees(),
            p.to_degrees(),
            y.to_degrees()
        );
        if let Some(phi) = self.tool_pitch {
            s.push_str(&format!("  φ {:.2}°", phi.to_degrees()));
        }
        s
    }
}

/// An IK solve: the target it was for and every solution found.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The target, as solved.
    pub target: IkTarget,
    /// The solutions (every closed-form branch inside the limits, or the numeric answer).
    pub set: IkSolutionSet,
}

/// The inverse-mode target as typed: point in metres, angles in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetFields {
    /// x, y, z, metres.
    pub point: [String; 3],
    /// Tool pitch φ, degrees (arms with a tool pitch).
    pub pitch: String,
    /// Roll, pitch, yaw, degrees (chains, when `orientation` is on).
    pub rpy: [String; 3],
    /// Chains: solve for the full pose (on; the default with six joints or
    /// more) or the point only.
    pub orientation: bool,
}

/// The animation's settings as typed (joint values in display units, points in metres).
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationFields {
    /// Forward mode: start joints.
    pub start_joints: Vec<String>,
    /// Forward mode: final joints.
    pub final_joints: Vec<String>,
    /// Inverse mode: start point Ps, metres.
    pub start_point: [String; 3],
    /// Inverse mode: final point Pf, metres.
    pub final_point: [String; 3],
    /// Inverse mode, arms with a tool pitch: start and final pitch, degrees.
    pub pitch: [String; 2],
    /// Joint or Cartesian path.
    pub path: PathKind,
    /// The time profile.
    pub profile: ProfileKind,
    /// Trapezoidal: velocity limit per joint, comma-separated (°/s or m/s).
    pub max_velocity: String,
    /// Trapezoidal: acceleration limit per joint, comma-separated (°/s² or m/s²).
    pub max_acceleration: String,
    /// Samples (empty: the default, or from the duration).
    pub frames: String,
    /// Duration, seconds (empty: from the frames).
    pub duration: String,
    /// Samples per second.
    pub fps: String,
}

/// Where the animation's timeline stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    /// The sample shown.
    pub frame: usize,
    /// Playback time, seconds from the start.
    pub clock: f64,
    /// Whether it plays.
    pub playing: bool,
    /// Start again at the end.
    pub looping: bool,
    /// Speed factor (1 = real time).
    pub speed: f64,
}

/// The speed factors offered.
pub const SPEEDS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// The window's state.
pub struct Session {
    robot: Robot,
    q: Vec<f64>,
    /// Typed joint values, display units, one per joint.
    pub fields: Vec<String>,
    /// The message for a typed joint value that was refused, one per joint.
    pub field_errors: Vec<Option<String>>,
    /// Forward or inverse mode.
    pub mode: Mode,
    /// The inverse-mode target.
    pub target: TargetFields,
    /// The last solve.
    pub solved: Option<Solved>,
    /// Why the last solve failed.
    pub solve_error: Option<String>,
    /// The animation's settings.
    pub anim: AnimationFields,
    /// The planned animation.
    pub plan: Option<Plan>,
    /// Why the last Animate failed.
    pub anim_error: Option<String>,
    /// The timeline.
    pub playback: Playback,
    /// Whether the view shows the animation's frame (else the slider pose).
    pub showing_animation: bool,
    /// What the frames show besides the arm.
    pub decorations: Decorations,
    /// Whether the arm's IK takes a full pose (chains; not the closed-form arms).
    pub takes_pose: bool,
}

/// `value` (SI) in `joint`'s display unit, as typed text.
fn display_text(joint: &Joint, value: f64) -> String {
    let digits = if joint.kind.is_rotational() { 2 } else { 4 };
    trim(format!("{:.digits$}", joint.display_unit().from_si(value)))
}

/// `1.5000` → `1.5`, `30.00` → `30`, `-0.00` → `0`.
fn trim(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// A metre or degree value as typed text.
fn number_text(v: f64, digits: usize) -> String {
    trim(format!("{v:.digits$}"))
}

/// The number in `text`, or a message naming the field.
pub fn parse_number(what: &str, text: &str) -> Result<f64, String> {
    let t = text.trim().replace('−', "-");
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{what}: \"{}\" is not a number", text.trim())),
    }
}

/// Comma-separated numbers, or a message naming the field.
fn parse_list(what: &str, text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|p| parse_number(what, p))
        .collect::<Result<Vec<f64>, String>>()
}

impl Session {
    /// A session on `robot` at its home pose, with its default animation.
    pub fn new(robot: Robot) -> Self {
        let arm = robot.model();
        let q = arm.neutral();
        let fields = arm
            .joints()
            .iter()
            .zip(&q)
            .map(|(j, v)| display_text(j, *v))
            .collect();
        let n = arm.dof();
        let anim = default_animation(&robot, &q);
        // Asked of the arm itself: does its IK accept a pose target at all?
        let takes_pose = !matches!(
            arm.ik_solutions(&IkTarget::Pose(arm.fk_pose_unchecked(&q)), &q),
            Err(KinError::UnsupportedTarget { .. })
        );
        let mode = match robot.default_motion() {
            Some(Motion::Inverse { .. }) => Mode::Inverse,
            _ => Mode::Forward,
        };
        let mut s = Session {
            q,
            fields,
            field_errors: vec![None; n],
            mode,
            target: TargetFields {
                point: Default::default(),
                pitch: "0".into(),
                rpy: Default::default(),
                // A full pose only where the arm has the joints to match one.
                orientation: takes_pose && n >= 6,
            },
            solved: None,
            solve_error: None,
            anim,
            plan: None,
            anim_error: None,
            playback: Playback {
                frame: 0,
                clock: 0.0,
                playing: false,
                looping: false,
                speed: 1.0,
            },
            showing_animation: false,
            decorations: Decorations::default(),
            takes_pose,
            robot,
        };
        s.target_from_current();
        s
    }

    /// The arm.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The joint values, SI units (radians, metres).
    pub fn joints(&self) -> &[f64] {
        &self.q
    }

    /// Sets every joint (SI units) after validating them; the fields follow.
    ///
    /// # Errors
    /// The arm's validation message (joint, value, bound in display units).
    pub fn set_joints(&mut self, q: &[f64]) -> Result<(), String> {
        self.robot
            .model()
            .validate(q)
            .map_err(|e| e.in_degrees().to_string())?;
        self.q = q.to_vec();
        self.sync_fields();
        Ok(())
    }

    /// Sets joint `i` to `value` (SI units); a value outside the limits is
    /// refused with the validation message, kept beside the field.
    pub fn set_joint(&mut self, i: usize, value: f64) -> Result<(), String> {
        let mut q = self.q.clone();
        let Some(slot) = q.get_mut(i) else {
            return Err(format!("there is no joint {i}"));
        };
        *slot = value;
        self.showing_animation = false;
        self.playback.playing = false;
        match self.robot.model().validate(&q) {
            Ok(()) => {
                self.q = q;
                self.field_errors[i] = None;
                self.fields[i] = display_text(&self.robot.model().joints()[i], value);
                Ok(())
            }
            Err(e) => {
                let msg = e.in_degrees().to_string();
                self.field_errors[i] = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// Sets joint `i` from its typed field (display units).
    pub fn apply_field(&mut self, i: usize) -> Result<(), String> {
        let joint = &self.robot.model().joints()[i];
        let value = parse_number(joint.display_name(), &self.fields[i])
            .map(|v| joint.display_unit().to_si(v));
        match value {
            Ok(v) => self.set_joint(i, v),
            Err(msg) => {
                self.field_errors[i] = Some(msg.clone());
                Err(msg)
            }
        }
    }

    /// Every field rewritten from the joint values, errors cleared.
    fn sync_fields(&mut self) {
        let arm = self.robot.model();
        for (i, (j, v)) in arm.joints().iter().zip(&self.q).enumerate() {
            self.fields[i] = display_text(j, *v);
            self.field_errors[i] = None;
        }
    }

    /// Back to the home pose: the animation stops and the view shows the sliders' pose.
    pub fn reset(&mut self) {
        self.q = self.robot.model().neutral();
        self.sync_fields();
        self.showing_animation = false;
        self.playback.playing = false;
        self.solve_error = None;
    }

    /// The tool pose at the current joints.
    pub fn readouts(&self) -> Readouts {
        let arm = self.robot.model();
        let pose = arm.fk_pose_unchecked(&self.q);
        Readouts {
            point: Point3::from(pose.translation.vector),
            rpy: pose.rotation.euler_angles(),
            tool_pitch: arm.tool_pitch(&self.q),
        }
    }

    /// The target fields set to the current tool pose.
    pub fn target_from_current(&mut self) {
        let r = self.readouts();
        for k in 0..3 {
            self.target.point[k] = number_text(r.point[k], 4);
        }
        let (a, b, c) = r.rpy;
        self.target.rpy = [a, b, c].map(|v| number_text(v.to_degrees(), 2));
        self.target.pitch = number_text(r.tool_pitch.unwrap_or(0.0).to_degrees(), 2);
    }

    /// The typed target as an IK target: a point, a point and pitch (arms
    /// with a tool pitch), or a full pose (chains with orientation on).
    pub fn target(&self) -> Result<IkTarget, String> {
        let t = &self.target;
        let axis = ["x", "y", "z"];
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = parse_number(&format!("target {}", axis[k]), &t.point[k])?;
        }
        let point = Point3::from(p);
        let arm = self.robot.model();
        if arm.has_tool_pitch() {
            let pitch = parse_number("target pitch φ", &t.pitch)?.to_radians();
            return Ok(IkTarget::point(point, Some(pitch)));
        }
        if t.orientation && self.takes_pose {
            let names = ["target roll", "target pitch", "target yaw"];
            let mut a = [0.0; 3];
            for k in 0..3 {
                a[k] = parse_number(names[k], &t.rpy[k])?.to_radians();
            }
            let rot = UnitQuaternion::from_euler_angles(a[0], a[1], a[2]);
            return Ok(IkTarget::Pose(Isometry3::from_parts(
                Translation3::from(point.coords),
                rot,
            )));
        }
        Ok(IkTarget::Position(point))
    }

    /// Solves for the typed target from the current joints: every
    /// closed-form branch (or the numeric answer for a chain), the nearest
    /// one marked. A failure is kept in [`Session::solve_error`].
    pub fn solve(&mut self) {
        let result = self.target().and_then(|target| {
            self.robot
                .model()
                .ik_solutions(&target, &self.q)
                .map(|set| Solved { target, set })
                .map_err(|e| e.in_degrees().to_string())
        });
        match result {
            Ok(s) => {
                self.solved = Some(s);
                self.solve_error = None;
            }
            Err(e) => {
                self.solved = None;
                self.solve_error = Some(e);
            }
        }
    }

    /// Moves to solution `k` of the last solve.
    pub fn pick_solution(&mut self, k: usize) -> Result<(), String> {
        let q = self
            .solved
            .as_ref()
            .and_then(|s| s.set.solutions.get(k))
            .cloned()
            .ok_or_else(|| format!("there is no solution {}", k + 1))?;
        self.showing_animation = false;
        self.playback.playing = false;
        self.set_joints(&q)
    }

    /// One solution as a line: each joint by its display name in display units.
    pub fn describe(&self, q: &[f64]) -> String {
        self.robot
            .model()
            .joints()
            .iter()
            .zip(q)
            .map(|(j, v)| {
                format!(
                    "{} {}{}",
                    j.display_name(),
                    display_text(j, *v),
                    j.display_unit().suffix()
                )
            })
            .collect::<Vec<_>>()
            .join("  ")
    }

    /// The animation's start (or final) set to the current pose: its joints
    /// in forward mode, its tool point (and pitch) in inverse mode.
    pub fn animation_end_from_current(&mut self, final_end: bool) {
        let arm = self.robot.model();
        let joints: Vec<String> = arm
            .joints()
            .iter()
            .zip(&self.q)
            .map(|(j, v)| display_text(j, *v))
            .collect();
        let r = self.readouts();
        let point = [0, 1, 2].map(|k| number_text(r.point[k], 4));
        let pitch = number_text(r.tool_pitch.unwrap_or(0.0).to_degrees(), 2);
        let a = &mut self.anim;
        if final_end {
            a.final_joints = joints;
            a.final_point = point;
            a.pitch[1] = pitch;
        } else {
            a.start_joints = joints;
            a.start_point = point;
            a.pitch[0] = pitch;
        }
    }

    /// The typed animation as a motion request (what `rprkin animate` would be given).
    ///
    /// # Errors
    /// A message naming the field that does not parse.
    pub fn motion_request(&self) -> Result<MotionRequest, String> {
        let arm = self.robot.model();
        let a = &self.anim;
        let joints = |fields: &[String], what: &str| -> Result<Vec<f64>, String> {
            arm.joints()
                .iter()
                .zip(fields)
                .map(|(j, t)| {
                    parse_number(&format!("{what} {}", j.display_name()), t)
                        .map(|v| j.display_unit().to_si(v))
                })
                .collect()
        };
        let point = |fields: &[String; 3], what: &str| -> Result<[f64; 3], String> {
            let mut p = [0.0; 3];
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                p[k] = parse_number(&format!("{what} {axis}"), &fields[k])?;
            }
            Ok(p)
        };
        let motion = match self.mode {
            Mode::Forward => Motion::Forward {
                from: joints(&a.start_joints, "start")?,
                to: joints(&a.final_joints, "final")?,
            },
            Mode::Inverse => {
                let pitch = if arm.has_tool_pitch() {
                    Some((
                        parse_number("start pitch φ", &a.pitch[0])?.to_radians(),
                        parse_number("final pitch φ", &a.pitch[1])?.to_radians(),
                    ))
                } else {
                    None
                };
                Motion::inverse(
                    point(&a.start_point, "start point")?,
                    point(&a.final_point, "final point")?,
                    pitch,
                )
            }
        };
        let per_joint = |text: &str, what: &str| -> Result<Vec<f64>, String> {
            let v = parse_list(what, text)?;
            if v.len() != arm.dof() {
                return Err(format!(
                    "{what} has {} values, the arm has {} joints",
                    v.len(),
                    arm.dof()
                ));
            }
            Ok(arm
                .joints()
                .iter()
                .zip(v)
                .map(|(j, v)| j.display_unit().to_si(v))
                .collect())
        };
        let (vmax, amax) = if a.profile == ProfileKind::Trapezoidal {
            (
                Some(per_joint(&a.max_velocity, "max velocity")?),
                Some(per_joint(&a.max_acceleration, "max acceleration")?),
            )
        } else {
            (None, None)
        };
        let profile =
            Profile::new(a.profile, vmax, amax).map_err(|e| e.in_degrees().to_string())?;
        let optional = |text: &str, what: &str| -> Result<Option<f64>, String> {
            if text.trim().is_empty() {
                Ok(None)
            } else {
                parse_number(what, text).map(Some)
            }
        };
        let frames = optional(&a.frames, "frames")?
            .map(|f| {
                if f.fract() == 0.0 && f >= 0.0 && f <= usize::MAX as f64 {
                    Ok(f as usize)
                } else {
                    Err(format!(
                        "frames {f} must be a whole number from 2 to {}",
                        rprkin_app::MAX_SAMPLES
                    ))
                }
            })
            .transpose()?;
        Ok(MotionRequest {
            motion,
            path: a.path,
            profile,
            timing: TimingRequest {
                frames,
                duration: optional(&a.duration, "duration")?,
                fps: parse_number("fps", &a.fps)?,
            },
            seed: Some(self.q.clone()),
        })
    }

    /// Plans the typed animation and starts playing it from the first frame.
    /// A failure (a bad field, a joint out of its limits, an unreachable
    /// point, a path through the workspace's hole) is kept in [`Session::anim_error`].
    pub fn animate(&mut self) {
        let planned = self
            .motion_request()
            .and_then(|req| plan(&self.robot, &req).map_err(|e| e.in_degrees().to_string()));
        match planned {
            Ok(p) => {
                self.plan = Some(p);
                self.anim_error = None;
                self.playback.frame = 0;
                self.playback.clock = 0.0;
                self.playback.playing = true;
                self.showing_animation = true;
                self.show_frame();
            }
            Err(e) => {
                self.anim_error = Some(e);
            }
        }
    }

    /// Samples in the planned animation (0 without one).
    pub fn frame_count(&self) -> usize {
        self.plan.as_ref().map_or(0, |p| p.trajectory.len())
    }

    /// Shows sample `k` of the animation (clamped to the last), pausing it.
    pub fn seek(&mut self, k: usize) {
        let n = self.frame_count();
        if n == 0 {
            return;
        }
        let k = k.min(n - 1);
        self.playback.playing = false;
        self.playback.frame = k;
        self.playback.clock = self.plan.as_ref().map_or(0.0, |p| p.trajectory.t[k]);
        self.showing_animation = true;
        self.show_frame();
    }

    /// Play or pause; playing from the last frame starts again.
    pub fn toggle_play(&mut self) {
        let n = self.frame_count();
        if n == 0 {
            return;
        }
        if !self.playback.playing && self.playback.frame + 1 >= n {
            self.seek(0);
        }
        self.playback.playing = !self.playback.playing;
        self.showing_animation = true;
    }

    /// Advances playback by `dt` seconds of wall time; returns whether the shown frame changed.
    pub fn advance(&mut self, dt: f64) -> bool {
        let Some(p) = &self.plan else {
            return false;
        };
        if !self.playback.playing {
            return false;
        }
        let duration = p.duration();
        let mut clock = self.playback.clock + dt * self.playback.speed;
        if clock > duration {
            if self.playback.looping && duration > 0.0 {
                clock %= duration;
            } else {
                clock = duration;
                self.playback.playing = false;
            }
        }
        self.playback.clock = clock;
        let t = &p.trajectory.t;
        let k = t
            .partition_point(|tk| *tk <= clock + 1e-12)
            .saturating_sub(1);
        let changed = k != self.playback.frame;
        self.playback.frame = k;
        self.show_frame();
        changed
    }

    /// The joints and fields set to the shown frame.
    fn show_frame(&mut self) {
        if let Some(q) = self
            .plan
            .as_ref()
            .and_then(|p| p.trajectory.q.get(self.playback.frame))
        {
            self.q = q.clone();
            self.sync_fields();
        }
    }

    /// The scene to draw in `view`: the animation's frame (tool path and
    /// markers) while it is shown, else the arm at the sliders' pose with the
    /// inverse-mode target as a marker.
    pub fn scene(&self, view: &View) -> Result<Scene, String> {
        let mut scene = match (&self.plan, self.showing_animation) {
            (Some(p), true) => {
                let anim = Animation::new(
                    &self.robot,
                    &p.trajectory.q,
                    Some(&p.motion),
                    view,
                    &self.decorations,
                );
                anim.scene(self.playback.frame.min(anim.len().saturating_sub(1)))
            }
            _ => arm_scene(&self.robot, &self.q, view, None),
        }
        .map_err(|e| e.in_degrees().to_string())?;
        scene.overlay = None;
        if !self.showing_animation
            && self.mode == Mode::Inverse
            && let Ok(t) = self.target()
        {
            let p = match t {
                IkTarget::Position(p) | IkTarget::PositionPitch { position: p, .. } => p,
                IkTarget::Pose(pose) => Point3::from(pose.translation.vector),
            };
            scene.solids.push(target_marker(view, p));
        }
        Ok(scene)
    }
}

/// The animation fields of a new session: the robot's default motion, else
/// from the home pose (`Kinematics::neutral`) halfway to every joint's upper limit.
fn default_animation(robot: &Robot, home: &[f64]) -> AnimationFields {
    let arm = robot.model();
    let joints = |q: &[f64]| -> Vec<String> {
        arm.joints()
            .iter()
            .zip(q)
            .map(|(j, v)| display_text(j, *v))
            .collect()
    };
    let pt = |p: Point3<f64>| [0, 1, 2].map(|k| number_text(p[k], 4));
    // Halfway from home to each joint's upper limit: a motion every joint takes part in.
    let far: Vec<f64> = arm
        .joints()
        .iter()
        .zip(home)
        .map(|(j, h)| j.limits.clamp(h + 0.5 * (j.sampling_range().1 - h)))
        .collect();
    let mid = far;
    let (mut start_point, mut final_point) = (
        pt(arm.fk_point_unchecked(home)),
        pt(arm.fk_point_unchecked(&mid)),
    );
    let (mut start_joints, mut final_joints) = (joints(home), joints(&mid));
    match robot.default_motion() {
        Some(Motion::Inverse { from, to, .. }) => {
            start_point = from.map(|v| number_text(v, 4));
            final_point = to.map(|v| number_text(v, 4));
        }
        Some(Motion::Forward { from, to }) => {
            start_joints = joints(from);
            final_joints = joints(to);
        }
        None => {}
    }
    let limit = |rot: f64, lin: f64| {
        arm.joints()
            .iter()
            .map(|j| number_text(if j.kind.is_rotational() { rot } else { lin }, 2))
            .collect::<Vec<_>>()
            .join(", ")
    };
    AnimationFields {
        start_joints,
        final_joints,
        start_point,
        final_point,
        pitch: ["0".into(), "0".into()],
        path: PathKind::Joint,
        profile: ProfileKind::Quintic,
        max_velocity: limit(90.0, 0.5),
        max_acceleration: limit(180.0, 1.0),
        frames: String::new(),
        duration: String::new(),
        fps: number_text(DEFAULT_FPS, 2),
    }
}
