//! The clap definitions, and the one conversion of raw values (degrees, comma
//! lists, flags) into the application library's typed requests.

use std::path::PathBuf;
use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser as _};
use clap::{Args, Parser, Subcommand};
use rprkin_app::VideoFormat;
use rprkin_app::gcode::{GcodeOptions, Plane};
use rprkin_app::scene::{Decorations, ViewAngles};
use rprkin_app::{
    BuiltinArm, Motion, MotionRequest, OutputRequest, Outputs, PackagePaths, PathKind, Robot,
    TimingRequest,
};
use rprkin_kin::{KinError, Kinematics, Profile, ProfileKind};

use super::CliError;

/// A clap parser for a typed choice: its names listed in `--help`, parsed by its `FromStr`.
fn choice<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: FromStr<Err = KinError> + Clone + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

#[derive(Parser, Debug)]
#[command(
    name = "rprkin",
    version,
    about = "Animate robot arms from a start to a final pose, validated, into PNG frames, a GIF and a Foxglove MCAP.",
    long_about = "Animate robot arms from a start to a final pose, validated, into PNG frames, a GIF and a Foxglove MCAP.\n\nWith no subcommand it runs the default demo: the RPR arm in inverse mode from (1.5, 0, 1.5) m to (0, 2, 1.2) m, 60 frames at 30 frames/s, 640x480, into out/.\n\nUnits on the command line: degrees for revolute joints and pitch (radians with --radians), metres for prismatic joints and points."
)]
pub(super) struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Print a machine-readable JSON result on standard output.
    #[arg(long, global = true)]
    pub json: bool,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
pub(super) enum Command {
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
    /// Stream the arm live to Foxglove over WebSocket and take joint and tool targets from it.
    Serve(ServeArgs),
}

impl Command {
    /// Whether the user typed radians (`--radians`).
    pub fn radians(&self) -> bool {
        match self {
            Command::Animate(a) => a.arm.radians,
            Command::Fk(a) | Command::Validate(a) => a.arm.radians,
            Command::Ik(a) => a.arm.radians,
            Command::Workspace(a) => a.arm.radians,
            Command::Serve(a) => a.arm.radians,
            Command::Urdf(_) => false,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub(super) struct ArmArgs {
    /// Built-in arm.
    #[arg(long, value_parser = choice::<BuiltinArm>(&BuiltinArm::NAMES), conflicts_with = "urdf")]
    pub arm: Option<BuiltinArm>,
    /// A serial arm from a URDF file.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Tip link of the URDF chain (default: its only leaf).
    #[arg(long, requires = "urdf", value_name = "LINK")]
    pub tip: Option<String>,
    /// Where the ROS package NAME of `package://NAME/…` mesh URIs is (repeatable; searched before ROS_PACKAGE_PATH, AMENT_PREFIX_PATH and the folders above the URDF).
    #[arg(long = "package-path", requires = "urdf", value_name = "NAME=DIR", value_parser = package_spec)]
    pub package_paths: Vec<(String, PathBuf)>,
    /// Revolute joint values and pitch in radians instead of degrees.
    #[arg(long)]
    pub radians: bool,
}

/// The motion: its ends (forward or inverse mode), path, profile and timing.
#[derive(Args, Debug)]
pub(super) struct MotionArgs {
    /// Forward mode: start joint values, comma-separated (degrees for revolute joints, metres for prismatic).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, requires = "to_joints", conflicts_with_all = ["from_point", "to_point"])]
    pub from_joints: Option<Vec<f64>>,
    /// Forward mode: final joint values.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "from_joints"
    )]
    pub to_joints: Option<Vec<f64>>,
    /// Inverse mode: start point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "to_point"
    )]
    pub from_point: Option<Vec<f64>>,
    /// Inverse mode: final point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "from_point"
    )]
    pub to_point: Option<Vec<f64>>,
    /// Four-joint arm, inverse mode: tool pitch t2+t3+t4 at the start (degrees; default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub from_pitch: Option<f64>,
    /// Four-joint arm, inverse mode: tool pitch at the end (degrees; default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub to_pitch: Option<f64>,
    /// Interpolate joints, or move the tool on a straight line.
    #[arg(long, value_parser = choice::<PathKind>(&PathKind::NAMES), default_value = "joint")]
    pub path: PathKind,
    /// Time profile.
    #[arg(long, value_parser = choice::<ProfileKind>(&ProfileKind::NAMES), default_value = "quintic")]
    pub profile: ProfileKind,
    /// Trapezoidal profile: velocity limit per joint (deg/s or m/s), comma-separated;
    /// with --gcode, the tool slows down where a joint would exceed it.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub max_velocity: Option<Vec<f64>>,
    /// Trapezoidal profile: acceleration limit per joint (deg/s² or m/s²); with --gcode,
    /// speed changes (and the start and stop) are stretched to keep within it.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub max_acceleration: Option<Vec<f64>>,
    /// Frames (samples, start and end included); default 60, or with --profile trapezoidal
    /// as many as the shortest synchronised motion takes at --fps.
    #[arg(long, conflicts_with = "duration", allow_negative_numbers = true)]
    pub frames: Option<i64>,
    /// Duration in seconds (frames = duration × fps + 1).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Frames per second.
    #[arg(long, default_value_t = rprkin_app::plan::DEFAULT_FPS, allow_negative_numbers = true)]
    pub fps: f64,
}

#[derive(Args, Debug)]
pub(super) struct AnimateArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Output folder (frames/, NAME.gif, NAME.mcap).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Do not write the GIF.
    #[arg(long)]
    pub no_gif: bool,
    /// Do not write the MCAP recording.
    #[arg(long)]
    pub no_mcap: bool,
    /// Do not render (no frames, no GIF, no joint plot): plan, validate and record only.
    #[arg(long)]
    pub no_render: bool,
    /// Do not write the joint plot (NAME_joints.png: position, velocity, acceleration over time).
    #[arg(long)]
    pub no_plot: bool,
    /// Also write a video, NAME.mp4 or NAME.webm, by piping the frames into ffmpeg (on the PATH).
    #[arg(long, value_name = "FORMAT", value_parser = PossibleValuesParser::new(VideoFormat::NAMES))]
    pub video: Option<String>,
    /// Camera direction: iso (default), front, side, top, or AZ,EL in degrees.
    #[arg(
        long,
        default_value = "iso",
        value_name = "VIEW",
        allow_negative_numbers = true
    )]
    pub view: String,
    /// Camera zoom (1 frames the whole motion; 2 is twice as close).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub zoom: f64,
    /// Do not draw the tool path and the start and target markers.
    #[arg(long)]
    pub no_path: bool,
    /// Samples per pixel: 4 (anti-aliased) or 1 (jagged edges, two to three
    /// times faster on a software adapter such as llvmpipe).
    #[arg(long, default_value_t = 4, value_parser = PossibleValuesParser::new(["1", "4"]).try_map(|s| s.parse::<u32>()))]
    pub msaa: u32,
    /// Devices drawing the frames, each every other frame: 0 lets the
    /// renderer choose (two on a CPU adapter through Vulkan, such as
    /// lavapipe, for 16 frames or more: faster, for more memory), 1 or 2.
    #[arg(long, default_value_t = 0, value_parser = PossibleValuesParser::new(["0", "1", "2"]).try_map(|s| s.parse::<usize>()))]
    pub devices: usize,
    /// Draw every link frame's x, y, z axes (red, green, blue).
    #[arg(long)]
    pub triads: bool,
    /// Start of the recording's clock, seconds since the Unix epoch (default: now).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub start_time: Option<f64>,
    /// Follow a G-code program with the tool point (G0/G1/G2/G3, G17-G19, G20/G21, G90/G91, G92, G4, F, M2/M30).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["from_joints", "to_joints", "from_point", "to_point", "from_pitch", "to_pitch", "path", "profile", "frames", "duration"])]
    pub gcode: Option<PathBuf>,
    /// G-code: where the program's zero is, X,Y,Z metres in the arm's base frame
    /// (default: the built-in arms' demo start point, else the tool point at the middle of the limits).
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "gcode"
    )]
    pub origin: Option<Vec<f64>>,
    /// G-code: how the program's X, Y, Z map onto the arm (xy: as x, y, z; xz: a wall facing -y; yz: a wall facing +x).
    #[arg(long, value_parser = choice::<Plane>(&Plane::NAMES), default_value = "xy", requires = "gcode")]
    pub plane: Plane,
    /// G-code, four-joint arm: the tool pitch held along the path (degrees; default 0).
    #[arg(long, allow_hyphen_values = true, requires = "gcode")]
    pub pitch: Option<f64>,
    /// G-code: largest distance of the sampled path from the programmed one, metres.
    #[arg(long, default_value_t = rprkin_app::gcode::DEFAULT_TOLERANCE, requires = "gcode")]
    pub tolerance: f64,
    /// G-code: speed of G0 moves, metres per second.
    #[arg(long, default_value_t = rprkin_app::gcode::DEFAULT_RAPID_SPEED, requires = "gcode")]
    pub rapid_speed: f64,
}

#[derive(Args, Debug)]
pub(super) struct ServeArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Host to listen on (0.0.0.0 for every interface).
    #[arg(long, default_value = rprkin_app::live::DEFAULT_HOST)]
    pub host: String,
    /// Port to listen on (0 picks a free one).
    #[arg(long, default_value_t = rprkin_app::live::DEFAULT_PORT)]
    pub port: u16,
    /// Also record everything streamed into this MCAP file (written when the server stops).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub(super) struct JointsArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Joint values, comma-separated (degrees for revolute joints unless --radians, metres for prismatic).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub joints: Vec<f64>,
}

#[derive(Args, Debug)]
pub(super) struct IkArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Target tool point x,y,z in metres.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub point: Vec<f64>,
    /// Four-joint arm: tool pitch t2+t3+t4 (degrees).
    #[arg(long, allow_hyphen_values = true)]
    pub pitch: Option<f64>,
    /// Current joint values (the nearest solution is marked); default the middle of the limits.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub current: Option<Vec<f64>>,
}

#[derive(Args, Debug)]
pub(super) struct UrdfArgs {
    /// Built-in arm.
    #[arg(long, value_parser = choice::<BuiltinArm>(&BuiltinArm::NAMES), default_value = "rpr")]
    pub arm: BuiltinArm,
    /// Write to this file instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub(super) struct WorkspaceArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Random configurations to sample (the limit corners are added).
    #[arg(long, default_value_t = 4000, allow_negative_numbers = true)]
    pub samples: i64,
    /// PNG of the point cloud.
    #[arg(long, default_value = "out/workspace.png")]
    pub out: PathBuf,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Do not render the point cloud.
    #[arg(long)]
    pub no_render: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    rprkin_app::parse_size(s, (1, rprkin_app::MAX_IMAGE_SIDE), "px")
}

/// `--package-path NAME=DIR`.
fn package_spec(s: &str) -> Result<(String, PathBuf), String> {
    PackagePaths::parse_spec(s)
}

impl ArmArgs {
    /// The robot: the URDF file, or the built-in arm (default RPR).
    pub fn load(&self) -> Result<Robot, CliError> {
        Ok(match &self.urdf {
            Some(path) => {
                Robot::from_urdf_file(path, self.tip.as_deref())?.with_packages(&self.package_paths)
            }
            None => Robot::builtin(self.arm.unwrap_or(BuiltinArm::Rpr)),
        })
    }

    /// Joint values from the command line's units (degrees unless
    /// `--radians`, metres) to SI; `what` names the option in errors.
    pub fn joints_si(
        &self,
        arm: &(impl Kinematics + ?Sized),
        values: &[f64],
        what: &str,
    ) -> Result<Vec<f64>, CliError> {
        if values.len() != arm.dof() {
            return Err(CliError::Usage(format!(
                "{what} has {} values, the arm has {} joints ({})",
                values.len(),
                arm.dof(),
                rprkin_kin::name_list(arm.joint_names().into_iter())
            )));
        }
        Ok(arm
            .joints()
            .iter()
            .zip(values)
            .map(|(j, v)| {
                if self.radians {
                    *v
                } else {
                    j.display_unit().to_si(*v)
                }
            })
            .collect())
    }

    /// An angle from the command line's unit to radians.
    pub fn angle_si(&self, v: f64) -> f64 {
        if self.radians { v } else { v.to_radians() }
    }
}

/// Seconds since the Unix epoch as nanoseconds (0 to year 2554).
pub(super) fn epoch_ns(seconds: f64) -> Result<u64, CliError> {
    let ns = seconds * 1e9;
    if ns.is_finite() && ns >= 0.0 && ns < u64::MAX as f64 {
        Ok(ns.round() as u64)
    } else {
        Err(CliError::Usage(format!(
            "--start-time {seconds} must be seconds since 1970 (0 to 1.8e10)"
        )))
    }
}

/// Three numbers x,y,z in metres.
pub(super) fn point(values: &[f64], what: &str) -> Result<[f64; 3], CliError> {
    match values {
        [x, y, z] => Ok([*x, *y, *z]),
        _ => Err(CliError::Usage(format!(
            "{what} needs three numbers x,y,z in metres, got {}",
            values.len()
        ))),
    }
}

impl MotionArgs {
    /// The motion's ends in SI units: given joints or points, else the robot's
    /// default motion (with `--from-pitch`/`--to-pitch` for an arm with a tool pitch).
    fn motion(&self, joints: &ArmArgs, robot: &Robot) -> Result<Motion, CliError> {
        let arm = robot.model();
        let given = self.from_pitch.is_some() || self.to_pitch.is_some();
        if given && !arm.has_tool_pitch() {
            return Err(CliError::Usage(format!(
                "arm \"{}\" has no tool pitch: --from-pitch and --to-pitch are for the four-joint arm",
                arm.name()
            )));
        }
        if given && self.from_joints.is_some() {
            return Err(CliError::Usage(
                "--from-pitch and --to-pitch are for inverse mode (--from-point/--to-point); forward mode sets every joint".into(),
            ));
        }
        let pitch = arm.has_tool_pitch().then(|| {
            (
                joints.angle_si(self.from_pitch.unwrap_or(0.0)),
                joints.angle_si(self.to_pitch.unwrap_or(0.0)),
            )
        });
        match (&self.from_joints, &self.to_joints, &self.from_point, &self.to_point) {
            (Some(f), Some(t), _, _) => Ok(Motion::Forward {
                from: joints.joints_si(arm, f, "--from-joints")?,
                to: joints.joints_si(arm, t, "--to-joints")?,
            }),
            (_, _, Some(f), Some(t)) => Ok(Motion::inverse(
                point(f, "--from-point")?,
                point(t, "--to-point")?,
                pitch,
            )),
            _ => match robot.default_motion() {
                Some(Motion::Inverse { from, to, .. }) => Ok(Motion::inverse(*from, *to, pitch)),
                Some(m) => Ok(m.clone()),
                None => Err(CliError::Usage(
                    "give the motion of a URDF arm: --from-joints/--to-joints or --from-point/--to-point".into(),
                )),
            },
        }
    }

    /// Whether the motion's ends were given (`--from-joints` or `--from-point`).
    pub fn given(&self) -> bool {
        self.from_joints.is_some() || self.from_point.is_some()
    }

    /// The time profile, with its limits in SI units.
    pub fn profile(&self, joints: &ArmArgs, robot: &Robot) -> Result<Profile, CliError> {
        let arm = robot.model();
        let limits = |v: &Option<Vec<f64>>, what| {
            v.as_ref()
                .map(|v| joints.joints_si(arm, v, what))
                .transpose()
        };
        Ok(Profile::new(
            self.profile,
            limits(&self.max_velocity, "--max-velocity")?,
            limits(&self.max_acceleration, "--max-acceleration")?,
        )?)
    }

    /// Samples, duration and frame rate.
    pub fn timing(&self) -> Result<TimingRequest, CliError> {
        Ok(TimingRequest {
            frames: self
                .frames
                .map(|n| {
                    usize::try_from(n).map_err(|_| {
                        CliError::Usage(format!(
                            "--frames {n} must be a whole number from 2 to {}",
                            rprkin_app::MAX_SAMPLES
                        ))
                    })
                })
                .transpose()?,
            duration: self.duration,
            fps: self.fps,
        })
    }

    /// The motion request, SI units (`joints` says how the values were typed).
    pub fn request(&self, joints: &ArmArgs, robot: &Robot) -> Result<MotionRequest, CliError> {
        Ok(MotionRequest {
            motion: self.motion(joints, robot)?,
            path: self.path,
            profile: self.profile(joints, robot)?,
            timing: self.timing()?,
            seed: None,
        })
    }
}

impl AnimateArgs {
    /// `rprkin animate` with every argument at its default.
    pub fn defaults() -> Result<AnimateArgs, CliError> {
        match Cli::try_parse_from(["rprkin", "animate"]) {
            Ok(Cli {
                command: Some(Command::Animate(a)),
                ..
            }) => Ok(a),
            Ok(_) => Err(CliError::Usage(
                "the default animation did not parse as `animate`".into(),
            )),
            Err(e) => Err(CliError::Usage(e.to_string())),
        }
    }

    /// The G-code options, SI units (`--pitch` in degrees unless `--radians`).
    pub fn gcode_options(&self, robot: &Robot) -> Result<GcodeOptions, CliError> {
        let mut o = GcodeOptions::for_robot(robot);
        if let Some(v) = &self.origin {
            o.origin = point(v, "--origin")?;
        }
        if let Some(p) = self.pitch {
            if !robot.model().has_tool_pitch() {
                return Err(CliError::Usage(format!(
                    "arm \"{}\" has no tool pitch: --pitch is for the four-joint arm",
                    robot.name()
                )));
            }
            o.pitch = Some(self.arm.angle_si(p));
        }
        o.plane = self.plane;
        o.tolerance = self.tolerance;
        o.rapid_speed = self.rapid_speed;
        o.fps = self.motion.fps;
        let arm = robot.model();
        o.max_velocity = self
            .motion
            .max_velocity
            .as_ref()
            .map(|v| self.arm.joints_si(arm, v, "--max-velocity"))
            .transpose()?;
        o.max_acceleration = self
            .motion
            .max_acceleration
            .as_ref()
            .map(|v| self.arm.joints_si(arm, v, "--max-acceleration"))
            .transpose()?;
        Ok(o)
    }

    /// The typed requests: what to plan and what to write.
    pub fn requests(&self, robot: &Robot) -> Result<(MotionRequest, OutputRequest), CliError> {
        Ok((
            self.motion.request(&self.arm, robot)?,
            self.output_request()?,
        ))
    }

    /// What to write and where.
    pub fn output_request(&self) -> Result<OutputRequest, CliError> {
        let out = OutputRequest {
            dir: self.out.clone(),
            size: self.size,
            outputs: Outputs {
                frames: !self.no_render,
                gif: !self.no_render && !self.no_gif,
                mcap: !self.no_mcap,
                plot: !self.no_render && !self.no_plot,
                video: match self.video.as_deref() {
                    Some(_) if self.no_render => {
                        return Err(CliError::Usage(
                            "--video needs the frames: it does not go with --no-render".into(),
                        ));
                    }
                    Some(name) => VideoFormat::ALL.into_iter().find(|v| v.name() == name),
                    None => None,
                },
            },
            cancel: rprkin_app::Cancel::new(),
            start_time_ns: self.start_time.map(epoch_ns).transpose()?,
            angles: self.view.parse::<ViewAngles>()?,
            zoom: self.zoom,
            msaa: self.msaa,
            devices: self.devices,
            decorations: Decorations {
                path: !self.no_path,
                markers: !self.no_path,
                triads: self.triads,
                grid_label: true,
            },
        };
        if !(self.zoom.is_finite()
            && (rprkin_app::scene::ZOOM_RANGE.0..=rprkin_app::scene::ZOOM_RANGE.1)
                .contains(&self.zoom))
        {
            return Err(CliError::Usage(format!(
                "--zoom {} must lie in [{}, {}]",
                self.zoom,
                rprkin_app::scene::ZOOM_RANGE.0,
                rprkin_app::scene::ZOOM_RANGE.1
            )));
        }
        Ok(out)
    }
}
