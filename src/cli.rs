//! The command line: `rprkin [animate|fk|ik|validate|urdf|workspace] …`.

use std::ffi::OsString;
use std::io::IsTerminal as _;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{Arm, JointKind, Kinematics, Profile, Timing};
use serde::Serialize;

use crate::AppError;
use crate::app::{AnimateRequest, ArmKind, LoadedArm, Motion, PathKind, animate, load_arm};

/// The default demo's start point Ps and final point Pf (metres): together they move all three joints of the RPR arm.
pub const DEMO_START: [f64; 3] = [1.5, 0.0, 1.5];
/// See [`DEMO_START`].
pub const DEMO_FINAL: [f64; 3] = [0.0, 2.0, 1.2];
/// The four-joint arm's default motion (metres), with pitch 0.
pub const ARM4_START: [f64; 3] = [0.35, 0.0, 0.25];
/// See [`ARM4_START`].
pub const ARM4_FINAL: [f64; 3] = [0.1, 0.3, 0.35];

#[derive(Parser, Debug)]
#[command(
    name = "rprkin",
    version,
    about = "Animate robot arms from a start to a final pose, validated, into PNG frames, a GIF and a Foxglove MCAP.",
    long_about = "Animate robot arms from a start to a final pose, validated, into PNG frames, a GIF and a Foxglove MCAP.\n\nWith no subcommand it runs the default demo: the RPR arm in inverse mode from (1.5, 0, 1.5) m to (0, 2, 1.2) m, 60 frames at 30 frames/s, 640x480, into out/.\n\nUnits on the command line: degrees for revolute joints and pitch (radians with --radians), metres for prismatic joints and points."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Print a machine-readable JSON result on standard output.
    #[arg(long, global = true)]
    json: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Animate an arm from a start to a final pose (forward or inverse mode).
    Animate(AnimateArgs),
    /// Forward kinematics: tool point, tool pose and every link frame.
    Fk(JointsArgs),
    /// Inverse kinematics: every solution (closed form), the nearest marked.
    Ik(IkArgs),
    /// Check a joint vector against the limits.
    Validate(JointsArgs),
    /// Print (or write) an arm's URDF.
    Urdf(UrdfArgs),
    /// Sample the reachable workspace, print its bounds and render the point cloud.
    Workspace(WorkspaceArgs),
}

#[derive(Args, Debug, Clone)]
struct ArmArgs {
    /// Built-in arm.
    #[arg(long, value_enum, conflicts_with = "urdf")]
    arm: Option<ArmKind>,
    /// A serial arm from a URDF file.
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// Tip link of the URDF chain (default: its only leaf).
    #[arg(long, requires = "urdf", value_name = "LINK")]
    tip: Option<String>,
    /// Revolute joint values and pitch in radians instead of degrees.
    #[arg(long)]
    radians: bool,
}

#[derive(Args, Debug)]
struct AnimateArgs {
    #[command(flatten)]
    arm: ArmArgs,
    /// Forward mode: start joint values, comma-separated (degrees for revolute joints, metres for prismatic).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, requires = "to_joints", conflicts_with_all = ["from_point", "to_point"])]
    from_joints: Option<Vec<f64>>,
    /// Forward mode: final joint values.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "from_joints"
    )]
    to_joints: Option<Vec<f64>>,
    /// Inverse mode: start point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "to_point"
    )]
    from_point: Option<Vec<f64>>,
    /// Inverse mode: final point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "from_point"
    )]
    to_point: Option<Vec<f64>>,
    /// Four-joint arm, inverse mode: tool pitch t2+t3+t4 at the start (degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    from_pitch: f64,
    /// Four-joint arm, inverse mode: tool pitch at the end (degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    to_pitch: f64,
    /// Interpolate joints, or move the tool on a straight line.
    #[arg(long, value_enum, default_value_t = PathKind::Joint)]
    path: PathKind,
    /// Time profile.
    #[arg(long, value_enum, default_value_t = ProfileArg::Quintic)]
    profile: ProfileArg,
    /// Trapezoidal profile: velocity limit per joint (deg/s or m/s), comma-separated.
    #[arg(long, value_delimiter = ',')]
    max_velocity: Option<Vec<f64>>,
    /// Trapezoidal profile: acceleration limit per joint (deg/s² or m/s²).
    #[arg(long, value_delimiter = ',')]
    max_acceleration: Option<Vec<f64>>,
    /// Frames (samples, start and end included); default 60, or with --profile trapezoidal
    /// as many as the shortest synchronised motion takes at --fps.
    #[arg(long, conflicts_with = "duration")]
    frames: Option<usize>,
    /// Duration in seconds (frames = duration × fps + 1).
    #[arg(long)]
    duration: Option<f64>,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    size: (u32, u32),
    /// Output folder (frames/, NAME.gif, NAME.mcap).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Do not write the GIF.
    #[arg(long)]
    no_gif: bool,
    /// Do not write the MCAP recording.
    #[arg(long)]
    no_mcap: bool,
    /// Do not render (no frames, no GIF): plan, validate and record only.
    #[arg(long)]
    no_render: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum ProfileArg {
    Linear,
    Cubic,
    Quintic,
    Trapezoidal,
}

#[derive(Args, Debug)]
struct JointsArgs {
    #[command(flatten)]
    arm: ArmArgs,
    /// Joint values, comma-separated (degrees for revolute joints unless --radians, metres for prismatic).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    joints: Vec<f64>,
}

#[derive(Args, Debug)]
struct IkArgs {
    #[command(flatten)]
    arm: ArmArgs,
    /// Target tool point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    point: Vec<f64>,
    /// Four-joint arm: tool pitch t2+t3+t4 (degrees).
    #[arg(long, allow_hyphen_values = true)]
    pitch: Option<f64>,
    /// Current joint values (the nearest solution is marked); default the middle of the limits.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    current: Option<Vec<f64>>,
}

#[derive(Args, Debug)]
struct UrdfArgs {
    /// Built-in arm.
    #[arg(long, value_enum, default_value_t = ArmKind::Rpr)]
    arm: ArmKind,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct WorkspaceArgs {
    #[command(flatten)]
    arm: ArmArgs,
    /// Random configurations to sample (the limit corners are added).
    #[arg(long, default_value_t = 4000)]
    samples: usize,
    /// PNG of the point cloud.
    #[arg(long, default_value = "out/workspace.png")]
    out: PathBuf,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    size: (u32, u32),
    /// Do not render the point cloud.
    #[arg(long)]
    no_render: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size \"{s}\" is not WIDTHxHEIGHT"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("size \"{s}\": \"{v}\" is not a whole number of pixels"))
    };
    let (w, h) = (p(w)?, p(h)?);
    if w == 0 || h == 0 || w > rprkin_render::MAX_SIDE || h > rprkin_render::MAX_SIDE {
        return Err(format!(
            "size {w}x{h} px: each side must be 1 to {} px",
            rprkin_render::MAX_SIDE
        ));
    }
    Ok((w, h))
}

impl ArmArgs {
    fn load(&self) -> Result<LoadedArm, AppError> {
        load_arm(self.arm, self.urdf.as_deref(), self.tip.as_deref())
    }

    /// Joint values from the command line's units to SI.
    fn joints_si(&self, arm: &Arm, values: &[f64], what: &str) -> Result<Vec<f64>, AppError> {
        if values.len() != arm.dof() {
            return Err(AppError::Usage(format!(
                "{what} has {} values, the arm has {} joints ({})",
                values.len(),
                arm.dof(),
                arm.joint_names().join(", ")
            )));
        }
        Ok(arm
            .joints()
            .iter()
            .zip(values)
            .map(|(j, v)| {
                if j.kind == JointKind::Prismatic || self.radians {
                    *v
                } else {
                    v.to_radians()
                }
            })
            .collect())
    }

    fn angle_si(&self, v: f64) -> f64 {
        if self.radians { v } else { v.to_radians() }
    }
}

fn point(values: &[f64], what: &str) -> Result<[f64; 3], AppError> {
    match values {
        [x, y, z] => Ok([*x, *y, *z]),
        _ => Err(AppError::Usage(format!(
            "{what} needs three numbers x,y,z in metres, got {}",
            values.len()
        ))),
    }
}

fn print_json(value: &impl Serialize) -> Result<(), AppError> {
    let s = serde_json::to_string_pretty(value).map_err(|e| AppError::Usage(e.to_string()))?;
    println!("{s}");
    Ok(())
}

/// Runs the program with these arguments (the first is the program name).
///
/// # Errors
/// Every failure as an [`AppError`]; `--help` and `--version` print and return `Ok`.
pub fn run(args: impl IntoIterator<Item = impl Into<OsString> + Clone>) -> Result<(), AppError> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return Ok(());
            }
            return Err(AppError::Usage(
                e.render()
                    .to_string()
                    .trim_end()
                    .trim_start_matches("error: ")
                    .to_owned(),
            ));
        }
    };
    let json = cli.json;
    match cli.command {
        None => run_animate(&default_animate()?, json),
        Some(Command::Animate(a)) => run_animate(&a, json),
        Some(Command::Fk(a)) => run_fk(&a, json),
        Some(Command::Ik(a)) => run_ik(&a, json),
        Some(Command::Validate(a)) => run_validate(&a, json),
        Some(Command::Urdf(a)) => run_urdf(&a, json),
        Some(Command::Workspace(a)) => crate::cli::workspace::run(&a, json),
    }
}

/// `rprkin animate` with every argument at its default.
fn default_animate() -> Result<AnimateArgs, AppError> {
    match Cli::try_parse_from(["rprkin", "animate"]) {
        Ok(Cli {
            command: Some(Command::Animate(a)),
            ..
        }) => Ok(a),
        Ok(_) => Err(AppError::Usage(
            "the default animation did not parse as `animate`".into(),
        )),
        Err(e) => Err(AppError::Usage(e.to_string())),
    }
}

fn run_animate(a: &AnimateArgs, json: bool) -> Result<(), AppError> {
    let loaded = a.arm.load()?;
    let arm = &loaded.arm;
    let motion = match (&a.from_joints, &a.to_joints, &a.from_point, &a.to_point) {
        (Some(f), Some(t), _, _) => Motion::Forward {
            from: a.arm.joints_si(arm, f, "--from-joints")?,
            to: a.arm.joints_si(arm, t, "--to-joints")?,
        },
        (_, _, Some(f), Some(t)) => Motion::Inverse {
            from: point(f, "--from-point")?,
            to: point(t, "--to-point")?,
            pitch: arm
                .takes_pitch()
                .then(|| (a.arm.angle_si(a.from_pitch), a.arm.angle_si(a.to_pitch))),
        },
        _ => match arm {
            Arm::Rpr(_) => Motion::Inverse {
                from: DEMO_START,
                to: DEMO_FINAL,
                pitch: None,
            },
            Arm::Arm4(_) => Motion::Inverse {
                from: ARM4_START,
                to: ARM4_FINAL,
                pitch: Some((a.arm.angle_si(a.from_pitch), a.arm.angle_si(a.to_pitch))),
            },
            Arm::Chain(_) => {
                return Err(AppError::Usage(
                    "give the motion of a URDF arm: --from-joints/--to-joints or --from-point/--to-point".into(),
                ));
            }
        },
    };
    if !(a.fps.is_finite() && a.fps > 0.0 && a.fps <= 100.0) {
        return Err(AppError::Usage(format!(
            "--fps {} must be in (0, 100] frames/s",
            a.fps
        )));
    }
    let timing = match (a.frames, a.duration) {
        (Some(n), _) => Some(Timing {
            samples: n,
            duration: (n.max(2) - 1) as f64 / a.fps,
        }),
        (None, Some(d)) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(AppError::Usage(format!(
                    "--duration {d} must be a number of seconds > 0"
                )));
            }
            Some(Timing {
                samples: (d * a.fps).round() as usize + 1,
                duration: d,
            })
        }
        (None, None) => None,
    };
    if let Some(t) = timing
        && !(2..=100_000).contains(&t.samples)
    {
        return Err(AppError::Usage(format!(
            "--frames {} must be 2 to 100000",
            t.samples
        )));
    }
    let profile = match a.profile {
        ProfileArg::Linear => Profile::Linear,
        ProfileArg::Cubic => Profile::Cubic,
        ProfileArg::Quintic => Profile::Quintic,
        ProfileArg::Trapezoidal => {
            let (Some(v), Some(acc)) = (&a.max_velocity, &a.max_acceleration) else {
                return Err(AppError::Usage("--profile trapezoidal needs --max-velocity and --max-acceleration, one value per joint".into()));
            };
            Profile::Trapezoidal {
                max_velocity: a.arm.joints_si(arm, v, "--max-velocity")?,
                max_acceleration: a.arm.joints_si(arm, acc, "--max-acceleration")?,
            }
        }
    };
    let req = AnimateRequest {
        motion,
        path: a.path,
        profile,
        timing,
        fps: a.fps,
        size: a.size,
        out: a.out.clone(),
        render: !a.no_render,
        gif: !a.no_gif,
        mcap: !a.no_mcap,
        arm: loaded.clone(),
    };
    let bar = if json || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(0);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} frames ({per_sec}, {eta})",
        ) {
            b.set_style(style.progress_chars("=> "));
        }
        b.set_message("rendering");
        b
    };
    let report = animate(&req, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let report = report?;
    if json {
        return print_json(&report);
    }
    let mode = match &report.motion {
        Motion::Forward { .. } => "forward",
        Motion::Inverse { .. } => "inverse",
    };
    println!(
        "arm {}, {mode} mode, {} path, {} profile: {} samples over {:.3} s, every pose validated",
        report.arm,
        match report.path {
            PathKind::Joint => "joint",
            PathKind::Cartesian => "cartesian",
        },
        report.profile,
        report.samples,
        report.duration_s
    );
    println!("start q = {}", fmt_q(arm, &report.q_start));
    println!("final q = {}", fmt_q(arm, &report.q_end));
    for f in &report.files {
        println!("wrote {}", f.display());
    }
    if let Some(ad) = &report.adapter {
        println!("rendered on {ad}");
    }
    println!("wall time {:.3} s", report.wall_s);
    Ok(())
}

/// A joint vector for people: degrees for revolute joints, metres for prismatic ones.
pub fn fmt_q(arm: &dyn Kinematics, q: &[f64]) -> String {
    arm.joints()
        .iter()
        .zip(q)
        .map(|(j, v)| {
            if j.kind == JointKind::Prismatic {
                format!("{} {v:.4} m", j.name)
            } else {
                format!("{} {:.4}°", j.name, v.to_degrees())
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[derive(Serialize)]
struct FkOut {
    arm: String,
    q: Vec<f64>,
    tool_point: [f64; 3],
    tool_quaternion_xyzw: [f64; 4],
    frames: Vec<FrameOut>,
}

#[derive(Serialize)]
struct FrameOut {
    link: String,
    position: [f64; 3],
    quaternion_xyzw: [f64; 4],
}

fn run_fk(a: &JointsArgs, json: bool) -> Result<(), AppError> {
    let loaded = a.arm.load()?;
    let arm = &loaded.arm;
    let q = a.arm.joints_si(arm, &a.joints, "--joints")?;
    let pose = arm.fk_pose(&q)?;
    let frames = arm.fk_frames(&q)?;
    let quat = |r: &rprkin_kin::nalgebra::UnitQuaternion<f64>| {
        [r.coords.x, r.coords.y, r.coords.z, r.coords.w]
    };
    let t = pose.translation.vector;
    let out = FkOut {
        arm: arm.name().into(),
        q: q.clone(),
        tool_point: [t.x, t.y, t.z],
        tool_quaternion_xyzw: quat(&pose.rotation),
        frames: arm
            .link_names()
            .iter()
            .zip(&frames)
            .map(|(l, f)| FrameOut {
                link: l.clone(),
                position: [f.translation.x, f.translation.y, f.translation.z],
                quaternion_xyzw: quat(&f.rotation),
            })
            .collect(),
    };
    if json {
        return print_json(&out);
    }
    println!("{}: q = {}", out.arm, fmt_q(arm, &q));
    println!("tool point ({:.6}, {:.6}, {:.6}) m", t.x, t.y, t.z);
    let (r, p, y) = pose.rotation.euler_angles();
    println!(
        "tool orientation rpy ({:.4}°, {:.4}°, {:.4}°)",
        r.to_degrees(),
        p.to_degrees(),
        y.to_degrees()
    );
    for f in &out.frames {
        println!(
            "  {:<12} ({:.6}, {:.6}, {:.6}) m",
            f.link, f.position[0], f.position[1], f.position[2]
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct IkOut {
    arm: String,
    target: [f64; 3],
    pitch: Option<f64>,
    solutions: Vec<Vec<f64>>,
    nearest: usize,
    free_joint: Option<usize>,
}

fn run_ik(a: &IkArgs, json: bool) -> Result<(), AppError> {
    let loaded = a.arm.load()?;
    let arm = &loaded.arm;
    let target = Point3::from(point(&a.point, "--point")?);
    let pitch = a.pitch.map(|p| a.arm.angle_si(p));
    if arm.takes_pitch() && pitch.is_none() {
        return Err(AppError::Usage(
            "the four-joint arm's IK needs --pitch (degrees, t2+t3+t4)".into(),
        ));
    }
    let current = match &a.current {
        Some(c) => a.arm.joints_si(arm, c, "--current")?,
        None => arm.mid_configuration(),
    };
    let nearest = arm.ik_point(&target, pitch, &current)?;
    let (solutions, free_joint) = match arm {
        Arm::Rpr(r) => {
            let all = r.ik_all_with_free(&target, current[0])?;
            (
                all.solutions.iter().map(|s| s.to_vec()).collect::<Vec<_>>(),
                all.free_joint,
            )
        }
        Arm::Arm4(r) => {
            let all = r.ik_all_with_free(&target, pitch.unwrap_or(0.0), current[0])?;
            (
                all.solutions.iter().map(|s| s.to_vec()).collect(),
                all.free_joint,
            )
        }
        Arm::Chain(_) => (vec![nearest.clone()], None),
    };
    let index = solutions.iter().position(|s| *s == nearest).unwrap_or(0);
    let out = IkOut {
        arm: arm.name().into(),
        target: [target.x, target.y, target.z],
        pitch,
        solutions,
        nearest: index,
        free_joint,
    };
    if json {
        return print_json(&out);
    }
    println!(
        "{}: {} solution(s) for ({:.4}, {:.4}, {:.4}) m{}",
        out.arm,
        out.solutions.len(),
        target.x,
        target.y,
        target.z,
        pitch
            .map(|p| format!(", pitch {:.3}°", p.to_degrees()))
            .unwrap_or_default()
    );
    for (i, s) in out.solutions.iter().enumerate() {
        println!("  {} {}", if i == index { '*' } else { ' ' }, fmt_q(arm, s));
    }
    if let Some(j) = free_joint {
        println!(
            "joint {} is free on this target (kept at its current value)",
            arm.joints()[j].name
        );
    }
    if matches!(arm, Arm::Chain(_)) {
        println!("(numeric IK: the solution nearest --current)");
    }
    Ok(())
}

fn run_validate(a: &JointsArgs, json: bool) -> Result<(), AppError> {
    let loaded = a.arm.load()?;
    let arm = &loaded.arm;
    let q = a.arm.joints_si(arm, &a.joints, "--joints")?;
    arm.validate(&q)?;
    if json {
        return print_json(&serde_json::json!({ "arm": arm.name(), "q": q, "valid": true }));
    }
    println!("{}: valid: {}", arm.name(), fmt_q(arm, &q));
    Ok(())
}

fn run_urdf(a: &UrdfArgs, json: bool) -> Result<(), AppError> {
    let loaded = load_arm(Some(a.arm), None, None)?;
    match &a.out {
        Some(path) => {
            let tmp = crate::temp_beside(path);
            std::fs::write(&tmp, &loaded.urdf)
                .and_then(|()| std::fs::rename(&tmp, path))
                .map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    AppError::io(path, e)
                })?;
            if json {
                print_json(&serde_json::json!({ "arm": loaded.arm.name(), "file": path }))?;
            } else {
                println!("wrote {}", path.display());
            }
        }
        None if json => {
            print_json(&serde_json::json!({ "arm": loaded.arm.name(), "urdf": loaded.urdf }))?
        }
        None => print!("{}", loaded.urdf),
    }
    Ok(())
}

mod workspace;
