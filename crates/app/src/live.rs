//! The arm live in Foxglove: a WebSocket server (the Foxglove SDK's own, no
//! hand-written protocol) streaming the recording's channels at real time,
//! steered from Foxglove through parameters and client-published messages.
//!
//! * **Channels**: `/tf`, `/scene`, `/tool_pose`, `/tool_path` and
//!   `/joint_states`, built by [`ArmChannels`], the code path MCAP recordings
//!   are written through; [`LiveOptions::record`] adds an MCAP sink on the
//!   same context, so the file holds exactly what the clients were sent.
//!   `/scene` and `/tool_path` are sent again whenever a client subscribes
//!   to either; the other three at every tick.
//! * **Motion**: a [`Plan`] plays on a loop at real time, or the arm holds a
//!   pose ([`Kinematics::neutral`](rprkin_kin::Kinematics::neutral) when nothing else is given). Ticks come at
//!   the plan's frame rate (or [`LiveOptions::fps`]).
//! * **Parameters** `joint.<joint name>` (float64, SI: rad or m): reading
//!   them gives the current pose; setting them moves the arm there at once
//!   and stops the loop.
//! * **Client publish** (JSON): `/tool_target` `{"x":…, "y":…, "z":…}` in
//!   metres (and `"pitch"` in radians for an arm with a tool pitch; default
//!   the current pitch) solves IK from the current pose (the nearest
//!   solution) and moves there; `/joint_target` `{"joints": […]}` (SI) moves
//!   in joint space. Moves use [`LiveOptions::moves`] (path, profile, timing).
//! * **Refusals**: a bad command (outside the limits, unreachable, malformed
//!   JSON, unknown joint or topic) leaves the arm where it was; its message,
//!   the command line's (joint values in degrees), goes to the client that
//!   sent it as a status message of level warning and to standard error.
//! * **Slow clients**: the SDK queues at most [`BACKLOG`] messages per client
//!   and drops the oldest when a client does not read; one slow client never
//!   stalls the others, and memory stays bounded.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use foxglove::websocket::{
    AnyClient, Capability, ChannelView, Client, ClientChannel, GetParametersResponder, Parameter,
    ParameterHandler, ParameterValue, ServerListener, SetParametersResponder, Status,
};
use foxglove::{Context, WebSocketServer, WebSocketServerHandle};
use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{IkTarget, Profile, Trajectory};
use serde_json::Value;

use crate::error::{AppError, Result};
use crate::plan::{Motion, MotionRequest, PathKind, Plan, TimingRequest, plan};
use crate::record::{ArmChannels, Recording, now_ns};
use crate::robot::Robot;
use crate::writer::{OutputKind, OutputWriter};

/// Host the server binds by default (this machine only).
pub const DEFAULT_HOST: &str = "127.0.0.1";
/// Port the server binds by default (Foxglove's usual one); 0 picks a free port.
pub const DEFAULT_PORT: u16 = 8765;
/// Prefix of the joint parameters' names: `joint.<joint name>`.
pub const JOINT_PARAMETER_PREFIX: &str = "joint.";
/// Topic of tool-point targets (JSON `{"x", "y", "z"[, "pitch"]}`).
pub const TOOL_TARGET_TOPIC: &str = "/tool_target";
/// Topic of joint targets (JSON `{"joints": [...]}`).
pub const JOINT_TARGET_TOPIC: &str = "/joint_target";
/// Messages queued per client before the oldest are dropped.
pub const BACKLOG: usize = 1024;
/// Ticks per second when no plan sets the rate.
pub const DEFAULT_RATE: f64 = crate::plan::DEFAULT_FPS;

/// How commanded moves are planned: the path, profile and timing of
/// `rprkin animate` (the timing's `fps` is ignored: moves play at the tick rate).
#[derive(Debug, Clone, PartialEq)]
pub struct MoveSettings {
    /// Joint or Cartesian path.
    pub path: PathKind,
    /// Time profile.
    pub profile: Profile,
    /// Samples and duration of each move.
    pub timing: TimingRequest,
}

impl Default for MoveSettings {
    fn default() -> Self {
        MoveSettings {
            path: PathKind::Joint,
            profile: Profile::Quintic,
            timing: TimingRequest::default(),
        }
    }
}

/// What to serve, and where.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// Host to bind ([`DEFAULT_HOST`]).
    pub host: String,
    /// Port to bind ([`DEFAULT_PORT`]; 0 picks a free one).
    pub port: u16,
    /// A motion to play on a loop at real time; `None` holds [`LiveOptions::start`].
    pub motion: Option<Plan>,
    /// The pose held when no motion plays (default [`Kinematics::neutral`](rprkin_kin::Kinematics::neutral)).
    pub start: Option<Vec<f64>>,
    /// Samples streamed per second when no motion sets the rate (the plan's fps does).
    pub fps: f64,
    /// How `/tool_target` and `/joint_target` moves are planned.
    pub moves: MoveSettings,
    /// Also record everything sent into this MCAP file (committed on stop).
    pub record: Option<PathBuf>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            host: DEFAULT_HOST.into(),
            port: DEFAULT_PORT,
            motion: None,
            start: None,
            fps: DEFAULT_RATE,
            moves: MoveSettings::default(),
            record: None,
        }
    }
}

/// What the clients ask for, handled in order by the player thread.
enum Command {
    Set {
        client: AnyClient,
        params: Vec<Parameter>,
        responder: SetParametersResponder,
    },
    Target {
        client: Client,
        topic: String,
        encoding: String,
        payload: Vec<u8>,
    },
    Resend,
    Stop,
}

/// The state the callbacks read without waiting for the player.
struct Shared {
    /// The parameters' names, `joint.<joint name>` in joint order.
    names: Vec<String>,
    current: Mutex<Vec<f64>>,
}

impl Shared {
    /// The parameters of `arm`'s joints, standing at `q`.
    fn new(arm: &(impl rprkin_kin::Kinematics + ?Sized), q: Vec<f64>) -> Self {
        Shared {
            names: arm
                .joint_names()
                .iter()
                .map(|j| format!("{JOINT_PARAMETER_PREFIX}{j}"))
                .collect(),
            current: Mutex::new(q),
        }
    }

    fn current(&self) -> Vec<f64> {
        self.current
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    fn parameters(&self, q: &[f64], names: &[String]) -> Vec<Parameter> {
        self.names
            .iter()
            .zip(q)
            .filter(|(n, _)| names.is_empty() || names.contains(n))
            .map(|(n, v)| Parameter::float64(n.clone(), *v))
            .collect()
    }
}

/// The SDK's callbacks: they only queue commands (they must not block).
struct Handler {
    shared: Arc<Shared>,
    tx: Sender<Command>,
}

impl Handler {
    fn send(&self, c: Command) {
        // The player has stopped only when the server is stopping: nothing to do.
        let _ = self.tx.send(c);
    }
}

impl ParameterHandler for Handler {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        responder.respond(self.shared.parameters(&self.shared.current(), &names));
    }

    fn set(
        &self,
        client: AnyClient,
        params: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        self.send(Command::Set {
            client,
            params,
            responder,
        });
    }
}

impl ServerListener for Handler {
    fn on_message_data(&self, client: Client, channel: &ClientChannel, payload: &[u8]) {
        self.send(Command::Target {
            client,
            topic: channel.topic.clone(),
            encoding: channel.encoding.clone(),
            payload: payload.to_vec(),
        });
    }

    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if matches!(channel.topic(), "/scene" | "/tool_path") {
            self.send(Command::Resend);
        }
    }
}

/// A running live server; [`LiveServer::stop`] (or dropping it) shuts it
/// down and commits the recording.
pub struct LiveServer {
    url: String,
    port: u16,
    tx: Sender<Command>,
    player: Option<JoinHandle<()>>,
    server: Arc<Mutex<Option<WebSocketServerHandle>>>,
    recording: Option<(Recording, OutputWriter, BTreeMap<String, String>)>,
    robot: Robot,
    started_ns: u64,
    /// The context the channels and sinks live on (they hold it weakly).
    _context: Arc<Context>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("url", &self.url)
            .finish_non_exhaustive()
    }
}

impl LiveServer {
    /// Starts serving `robot`: binds the port, starts the recording (if
    /// any) and the player thread, and returns once clients can connect.
    ///
    /// # Errors
    /// [`AppError::Kin`] for a start pose or a motion sample outside the limits;
    /// [`AppError::InvalidOption`] for a bad rate; [`AppError::Io`] when the
    /// port cannot be bound or the recording cannot be created;
    /// [`AppError::InUse`] when another run writes into the recording's folder.
    pub fn start(robot: Robot, options: LiveOptions) -> Result<LiveServer> {
        let arm = robot.model();
        let rate = match &options.motion {
            Some(p) => p.fps,
            None => options.fps,
        };
        crate::plan::check_fps(rate)?;
        let start = match (&options.motion, &options.start) {
            (Some(p), _) => p.trajectory.q.first().cloned().unwrap_or_default(),
            (None, Some(q)) => q.clone(),
            (None, None) => arm.neutral(),
        };
        arm.validate(&start)?;
        if let Some(p) = &options.motion {
            rprkin_kin::validate_trajectory(arm, &p.trajectory)?;
        }
        let ctx = Context::new();
        let recording = match &options.record {
            Some(path) => {
                let (mut writer, name) = OutputWriter::for_file(path)?;
                let staged = writer.stage(&name, OutputKind::File)?;
                let (mut params, mode) = match &options.motion {
                    Some(p) => (
                        crate::record::metadata(&robot, p),
                        format!("live ({} loop)", p.motion.mode()),
                    ),
                    None => (crate::record::robot_metadata(&robot), "live".to_owned()),
                };
                params.insert("mode".into(), mode);
                Some((Recording::start(&ctx, &staged)?, writer, params))
            }
            None => None,
        };
        let channels = ArmChannels::new(&ctx);
        let shared = Arc::new(Shared::new(arm, start.clone()));
        let (tx, rx) = mpsc::channel();
        let handler = Arc::new(Handler {
            shared: Arc::clone(&shared),
            tx: tx.clone(),
        });
        let mut info = std::collections::HashMap::new();
        info.insert("arm".to_owned(), arm.name().to_owned());
        info.insert("joints".to_owned(), arm.joint_names().join(","));
        let handle = WebSocketServer::new()
            .name(format!("rprkin {}", arm.name()))
            .bind(options.host.clone(), options.port)
            .capabilities([Capability::ClientPublish])
            .supported_encodings(["json"])
            .server_info(info)
            .message_backlog_size(BACKLOG)
            .listener(Arc::clone(&handler) as Arc<dyn ServerListener>)
            .parameter_handler(handler as Arc<dyn ParameterHandler>)
            .context(&ctx)
            .start_blocking()
            .map_err(|e| {
                AppError::io(
                    Path::new(&format!("{}:{}", options.host, options.port)),
                    std::io::Error::other(e.to_string()),
                )
            })?;
        let port = handle.port();
        let url = format!("ws://{}:{port}", options.host);
        let server = Arc::new(Mutex::new(Some(handle)));
        let started_ns = now_ns();
        let motion = match &options.motion {
            Some(p) => Playing::Loop {
                trajectory: p.trajectory.clone(),
                started: Instant::now(),
            },
            None => Playing::Hold(start),
        };
        let player = Player {
            robot: robot.clone(),
            channels,
            shared,
            server: Arc::clone(&server),
            moves: options.moves.clone(),
            rate,
            motion,
        };
        let thread = std::thread::Builder::new()
            .name("rprkin-live".into())
            .spawn(move || player.run(&rx))
            .map_err(|e| AppError::io(Path::new("rprkin-live thread"), e))?;
        Ok(LiveServer {
            url,
            port,
            tx,
            player: Some(thread),
            server,
            recording,
            robot,
            started_ns,
            _context: ctx,
        })
    }

    /// The port the server listens on (the one picked, for port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `ws://HOST:PORT`, what Foxglove's "Open connection" takes.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Stops the player and the server, then closes and commits the
    /// recording; returns the recording's path, if any.
    ///
    /// # Errors
    /// [`AppError::Io`] or [`AppError::Mcap`] when the recording cannot be
    /// finished (nothing is committed then).
    pub fn stop(mut self) -> Result<Option<PathBuf>> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<Option<PathBuf>> {
        let _ = self.tx.send(Command::Stop);
        if let Some(t) = self.player.take() {
            let _ = t.join();
        }
        let handle = self
            .server
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Some(h) = handle {
            h.stop().wait_blocking();
        }
        match self.recording.take() {
            Some((rec, writer, params)) => {
                rec.finish(&self.robot, params, self.started_ns)?;
                Ok(writer.commit()?.into_iter().next())
            }
            None => Ok(None),
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Err(e) = self.shutdown() {
            eprintln!("rprkin live: {e}");
        }
    }
}

/// What the arm is doing.
enum Playing {
    /// Standing at a pose.
    Hold(Vec<f64>),
    /// A motion on a loop (the `animate` arguments).
    Loop {
        trajectory: Trajectory,
        started: Instant,
    },
    /// A commanded move, then a hold at its end.
    Move {
        trajectory: Trajectory,
        started: Instant,
    },
}

/// The sample of `tr` at `t` seconds: the last one at or before it.
fn sample_at(tr: &Trajectory, t: f64) -> Vec<f64> {
    let i = tr.t.partition_point(|ti| *ti <= t).saturating_sub(1);
    tr.q.get(i).or(tr.q.last()).cloned().unwrap_or_default()
}

impl Playing {
    /// The joints now, and whether a move has just ended.
    fn now(&mut self, at: Instant) -> (Vec<f64>, bool) {
        match self {
            Playing::Hold(q) => (q.clone(), false),
            Playing::Loop {
                trajectory,
                started,
            } => {
                let d = trajectory.t.last().copied().unwrap_or(0.0);
                let e = at.duration_since(*started).as_secs_f64();
                let t = if d > 0.0 { e % d } else { 0.0 };
                (sample_at(trajectory, t), false)
            }
            Playing::Move {
                trajectory,
                started,
            } => {
                let e = at.duration_since(*started).as_secs_f64();
                let q = sample_at(trajectory, e);
                if e >= trajectory.t.last().copied().unwrap_or(0.0) {
                    *self = Playing::Hold(q.clone());
                    (q, true)
                } else {
                    (q, false)
                }
            }
        }
    }
}

/// The thread that ticks the motion and handles the commands, in order.
struct Player {
    robot: Robot,
    channels: ArmChannels,
    shared: Arc<Shared>,
    server: Arc<Mutex<Option<WebSocketServerHandle>>>,
    moves: MoveSettings,
    rate: f64,
    motion: Playing,
}

impl Player {
    fn run(mut self, rx: &Receiver<Command>) {
        let period = Duration::from_secs_f64(1.0 / self.rate);
        self.resend();
        let mut next = Instant::now();
        loop {
            let wait = next.saturating_duration_since(Instant::now());
            match rx.recv_timeout(wait) {
                Ok(Command::Stop) | Err(RecvTimeoutError::Disconnected) => return,
                Ok(Command::Resend) => self.resend(),
                Ok(Command::Set {
                    client,
                    params,
                    responder,
                }) => self.set(&client, &params, responder),
                Ok(Command::Target {
                    client,
                    topic,
                    encoding,
                    payload,
                }) => self.target(&client, &topic, &encoding, &payload),
                Err(RecvTimeoutError::Timeout) => {
                    self.tick();
                    next += period;
                    let now = Instant::now();
                    if next < now {
                        // Behind (a slow machine): skip the missed ticks, keep the rate.
                        next = now + period;
                    }
                }
            }
        }
    }

    fn tick(&mut self) {
        let (q, arrived) = self.motion.now(Instant::now());
        self.channels.log_sample(self.robot.model(), &q, now_ns());
        *self
            .shared
            .current
            .lock()
            .unwrap_or_else(PoisonError::into_inner) = q.clone();
        if arrived {
            self.publish_parameters(&q);
        }
    }

    /// `/scene` and `/tool_path` again (for a client that just subscribed).
    fn resend(&self) {
        // The live scene is the arm alone: a commanded move leaves any programmed path behind.
        self.channels.log_scene(&self.robot, &[], now_ns());
        self.log_path();
    }

    /// The tool path of what the arm is doing on `/tool_path`: the motion's, or the held pose.
    fn log_path(&self) {
        let path = match &self.motion {
            Playing::Hold(q) => std::slice::from_ref(q),
            Playing::Loop { trajectory, .. } | Playing::Move { trajectory, .. } => {
                trajectory.q.as_slice()
            }
        };
        self.channels.log_path(self.robot.model(), path, now_ns());
    }

    fn publish_parameters(&self, q: &[f64]) {
        if let Some(h) = self
            .server
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
        {
            h.publish_parameter_values(self.shared.parameters(q, &[]));
        }
    }

    fn refuse(&self, client: &dyn Fn(Status), what: &str, e: AppError) {
        let message = e.in_degrees().to_string();
        eprintln!("rprkin live: refused {what}: {message}");
        client(Status::warning(message));
    }

    fn set(&mut self, client: &AnyClient, params: &[Parameter], responder: SetParametersResponder) {
        let current = self.shared.current();
        match self.joints_from(params, &current) {
            Ok(q) => {
                self.motion = Playing::Hold(q.clone());
                // Stream the new pose now, not at the next tick (this also makes it the current one).
                self.tick();
                let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
                responder.respond(self.shared.parameters(&q, &names));
                self.publish_parameters(&q);
                self.log_path();
            }
            Err(e) => {
                let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
                self.refuse(&|s| client.send_warning(s.message), "a parameter", e);
                // The client learns the values that still hold.
                let mut kept = self.shared.parameters(&current, &names);
                if kept.is_empty() {
                    kept = self.shared.parameters(&current, &[]);
                }
                responder.respond(kept);
            }
        }
    }

    /// The joint vector the parameters set, from `current`, validated.
    fn joints_from(&self, params: &[Parameter], current: &[f64]) -> Result<Vec<f64>> {
        let mut q = current.to_vec();
        for p in params {
            let joint = self
                .shared
                .names
                .iter()
                .position(|n| *n == p.name)
                .ok_or_else(|| {
                    AppError::Request(format!(
                        "unknown parameter \"{}\": the parameters are {}",
                        p.name,
                        rprkin_kin::name_list(self.shared.names.iter().map(String::as_str))
                    ))
                })?;
            q[joint] = match &p.value {
                Some(ParameterValue::Float64(v)) => *v,
                Some(ParameterValue::Integer(v)) => *v as f64,
                other => {
                    return Err(AppError::Request(format!(
                        "parameter \"{}\" must be a number (rad or m), got {}",
                        p.name,
                        match other {
                            None => "no value".to_owned(),
                            Some(v) => format!("{v:?}"),
                        }
                    )));
                }
            };
        }
        self.robot.model().validate(&q)?;
        Ok(q)
    }

    fn target(&mut self, client: &Client, topic: &str, encoding: &str, payload: &[u8]) {
        let planned = match topic {
            _ if encoding != "json" => Err(AppError::Request(format!(
                "{topic}: messages must be JSON (encoding \"json\"), got \"{encoding}\""
            ))),
            TOOL_TARGET_TOPIC => self.tool_move(payload),
            JOINT_TARGET_TOPIC => self.joint_move(payload),
            other => Err(AppError::Request(format!(
                "unknown topic \"{other}\": rprkin takes {TOOL_TARGET_TOPIC} and {JOINT_TARGET_TOPIC}"
            ))),
        };
        match planned {
            Ok(p) => {
                self.motion = Playing::Move {
                    trajectory: p.trajectory,
                    started: Instant::now(),
                };
                self.log_path();
                self.tick();
            }
            Err(e) => self.refuse(&|s| client.send_status(s), topic, e),
        }
    }

    fn request(&self, motion: Motion, seed: Option<Vec<f64>>) -> MotionRequest {
        MotionRequest {
            motion,
            path: self.moves.path,
            profile: self.moves.profile.clone(),
            timing: TimingRequest {
                fps: self.rate,
                ..self.moves.timing
            },
            seed,
        }
    }

    fn tool_move(&self, payload: &[u8]) -> Result<Plan> {
        let arm = self.robot.model();
        let q = self.shared.current();
        let fields = json_object(TOOL_TARGET_TOPIC, payload)?;
        let pitch_allowed = arm.has_tool_pitch();
        let keys: &[&str] = if pitch_allowed {
            &["x", "y", "z", "pitch"]
        } else {
            &["x", "y", "z"]
        };
        if let Some(k) = fields.keys().find(|k| !keys.contains(&k.as_str())) {
            return Err(AppError::Request(format!(
                "{TOOL_TARGET_TOPIC}: unknown field \"{k}\" (arm \"{}\" takes {})",
                arm.name(),
                rprkin_kin::name_list(keys.iter().copied())
            )));
        }
        let num = |k: &str| -> Result<Option<f64>> {
            match fields.get(k) {
                None => Ok(None),
                Some(v) => v.as_f64().map(Some).ok_or_else(|| {
                    AppError::Request(format!(
                        "{TOOL_TARGET_TOPIC}: \"{k}\" must be a number, got {v}"
                    ))
                }),
            }
        };
        let mut p = [0.0; 3];
        for (slot, k) in p.iter_mut().zip(["x", "y", "z"]) {
            *slot = num(k)?.ok_or_else(|| {
                AppError::Request(format!(
                    "{TOOL_TARGET_TOPIC} needs \"x\", \"y\" and \"z\" in metres: \"{k}\" is missing"
                ))
            })?;
        }
        let pitch = match (num("pitch")?, arm.tool_pitch(&q)) {
            (Some(v), _) => Some(v),
            (None, now) => now,
        };
        let from = arm.fk_point_unchecked(&q);
        match self.moves.path {
            PathKind::Joint => {
                let q1 = arm.ik_nearest(&IkTarget::point(Point3::from(p), pitch), &q)?;
                plan(
                    &self.robot,
                    &self.request(Motion::Forward { from: q, to: q1 }, None),
                )
            }
            PathKind::Cartesian => {
                let pitches = pitch.map(|p1| (arm.tool_pitch(&q).unwrap_or(p1), p1));
                plan(
                    &self.robot,
                    &self.request(
                        Motion::inverse([from.x, from.y, from.z], p, pitches),
                        Some(q),
                    ),
                )
            }
        }
    }

    fn joint_move(&self, payload: &[u8]) -> Result<Plan> {
        let q = self.shared.current();
        let fields = json_object(JOINT_TARGET_TOPIC, payload)?;
        if let Some(k) = fields.keys().find(|k| k.as_str() != "joints") {
            return Err(AppError::Request(format!(
                "{JOINT_TARGET_TOPIC}: unknown field \"{k}\" (it takes \"joints\")"
            )));
        }
        let bad = || {
            AppError::Request(format!(
                "{JOINT_TARGET_TOPIC} needs \"joints\": a list of {} numbers (rad or m)",
                q.len()
            ))
        };
        let to: Vec<f64> = fields
            .get("joints")
            .and_then(Value::as_array)
            .ok_or_else(bad)?
            .iter()
            .map(|v| v.as_f64().ok_or_else(bad))
            .collect::<Result<_>>()?;
        plan(
            &self.robot,
            &self.request(Motion::Forward { from: q, to }, None),
        )
    }
}

/// The payload as a JSON object.
fn json_object(topic: &str, payload: &[u8]) -> Result<serde_json::Map<String, Value>> {
    match serde_json::from_slice::<Value>(payload) {
        Ok(Value::Object(m)) => Ok(m),
        Ok(other) => Err(AppError::Request(format!(
            "{topic}: expected a JSON object, got {other}"
        ))),
        Err(e) => Err(AppError::Request(format!("{topic}: malformed JSON: {e}"))),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::robot::BuiltinArm;

    fn player(kind: BuiltinArm, q: Vec<f64>) -> Player {
        let robot = Robot::builtin(kind);
        let ctx = Context::new();
        Player {
            channels: ArmChannels::new(&ctx),
            shared: Arc::new(Shared::new(robot.model(), q.clone())),
            robot,
            server: Arc::new(Mutex::new(None)),
            moves: MoveSettings::default(),
            rate: 30.0,
            motion: Playing::Hold(q),
        }
    }

    #[test]
    fn parameters_set_joints_by_name_and_refuse_what_the_cli_refuses() {
        let p = player(BuiltinArm::Rpr, vec![0.0, 1.0, 0.0]);
        let q = p
            .joints_from(
                &[Parameter::float64("joint.theta_b", 0.5)],
                &[0.0, 1.0, 0.0],
            )
            .unwrap();
        assert_eq!(q, vec![0.0, 1.0, 0.5]);
        let e = p
            .joints_from(&[Parameter::float64("joint.theta_b", 7.0)], &q)
            .unwrap_err();
        assert!(
            e.in_degrees()
                .to_string()
                .contains("401.070° outside [-90.000°, 90.000°]")
        );
        let e = p
            .joints_from(&[Parameter::float64("joint.elbow", 0.1)], &q)
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("joint.theta_a, joint.s_a, joint.theta_b"),
            "{e}"
        );
        let e = p
            .joints_from(&[Parameter::string("joint.s_a", "far")], &q)
            .unwrap_err();
        assert!(e.to_string().contains("must be a number"), "{e}");
    }

    #[test]
    fn a_tool_target_ends_exactly_on_the_point_and_keeps_the_pitch_unless_given() {
        let q0 = vec![0.0, 0.3, -0.4, 0.2];
        let p = player(BuiltinArm::Arm4, q0.clone());
        let arm = p.robot.model();
        let target = arm.fk(&[0.5, 0.2, -0.3, 0.4]).unwrap();
        let body = format!(
            r#"{{"x": {}, "y": {}, "z": {}}}"#,
            target.x, target.y, target.z
        );
        let plan = p.tool_move(body.as_bytes()).unwrap();
        let end = plan.trajectory.q.last().unwrap();
        assert!((arm.fk(end).unwrap() - target).norm() < 1e-9);
        let pitch0 = arm.tool_pitch(&q0).unwrap();
        assert!((arm.tool_pitch(end).unwrap() - pitch0).abs() < 1e-9);
        assert_eq!(plan.trajectory.q.first().unwrap(), &q0);
        for (body, expected) in [
            (r#"{"x": 1}"#, "\"y\" is missing"),
            (r#"{"x": 1, "y": 0, "z": "up"}"#, "\"z\" must be a number"),
            (
                r#"{"x": 1, "y": 0, "z": 0, "roll": 0}"#,
                "unknown field \"roll\"",
            ),
            ("[1, 2, 3]", "expected a JSON object"),
            ("{", "malformed JSON"),
        ] {
            let e = p.tool_move(body.as_bytes()).unwrap_err().to_string();
            assert!(e.contains(expected), "{body}: {e}");
        }
        let e = p.joint_move(br#"{"joints": [0, 0, 0]}"#).unwrap_err();
        assert!(e.to_string().contains("has 3 values, expected 4"), "{e}");
    }

    #[test]
    fn playing_picks_the_sample_at_real_time_and_a_move_ends_in_a_hold() {
        let tr = Trajectory {
            t: vec![0.0, 0.5, 1.0],
            q: vec![vec![0.0], vec![1.0], vec![2.0]],
        };
        assert_eq!(sample_at(&tr, 0.49), vec![0.0]);
        assert_eq!(sample_at(&tr, 0.5), vec![1.0]);
        assert_eq!(sample_at(&tr, 7.0), vec![2.0]);
        let start = Instant::now();
        let mut m = Playing::Move {
            trajectory: tr.clone(),
            started: start,
        };
        assert_eq!(
            m.now(start + Duration::from_millis(600)),
            (vec![1.0], false)
        );
        assert_eq!(
            m.now(start + Duration::from_millis(1100)),
            (vec![2.0], true)
        );
        assert!(matches!(m, Playing::Hold(_)));
        let mut l = Playing::Loop {
            trajectory: tr,
            started: start,
        };
        assert_eq!(l.now(start + Duration::from_millis(1600)).0, vec![1.0]);
    }
}
