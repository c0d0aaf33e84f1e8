//! MCAP recordings that Foxglove plays as a moving 3-D arm, without ROS.
//!
//! Written with the `mcap` crate; the message types and their protobuf
//! schemas come from Foxglove's own SDK crate (`foxglove::messages`).
//! Channels:
//!
//! | topic | message | what |
//! | --- | --- | --- |
//! | `/tf` | `foxglove.FrameTransforms` | every link frame in its parent link (the first in `world`), at every sample |
//! | `/scene` | `foxglove.SceneUpdate` | one entity per link with its visuals (cubes, cylinders, spheres, meshes as triangle lists), frame-locked, sent once |
//! | `/tool_pose` | `foxglove.PoseInFrame` | the tool pose in `world`, at every sample |
//! | `/tool_path` | `foxglove.PosesInFrame` | the whole tool path, sent once |
//! | `/joint_states` | `foxglove.JointStates` | joint positions, at every sample |
//!
//! The arm's URDF is attached as `NAME.urdf`; its parameters
//! ([`metadata`]) are a metadata record `rprkin`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, JointState,
    JointStates, LinePrimitive, Point3, Pose, PoseInFrame, PosesInFrame, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, Timestamp, TriangleListPrimitive, Vector3, line_primitive,
};
use foxglove::{Channel, Context, McapWriterHandle};
use rprkin_kin::Kinematics;
use rprkin_kin::nalgebra::Isometry3;

use crate::error::{AppError, Result};
use crate::plan::Plan;
use crate::robot::Robot;
use crate::visuals::PartShape;

/// The root frame of every recording.
pub const WORLD_FRAME: &str = "world";

/// Nanoseconds since the Unix epoch of the moment `t` seconds into a recording that starts at `start_ns`.
fn nanos(start_ns: u64, t: f64) -> u64 {
    start_ns.saturating_add((t * 1e9).round() as u64)
}

fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Now, in nanoseconds since the Unix epoch (a recording's default start).
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.coords;
    Pose {
        position: Some(Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        }),
        orientation: Some(Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }),
    }
}

/// The arm's part of a recording's `rprkin` metadata record: arm, joints,
/// the arm's dimensions (`NAME_UNIT`) and every joint's limits
/// (`limit.JOINT` = `lower upper unit`).
pub fn robot_metadata(robot: &Robot) -> BTreeMap<String, String> {
    let arm = robot.model();
    let mut params = BTreeMap::new();
    params.insert("arm".into(), arm.name().to_owned());
    params.insert("joints".into(), arm.joint_names().join(","));
    for p in arm.parameters() {
        params.insert(format!("{}_{}", p.name, p.unit), p.value.to_string());
    }
    for j in arm.joints() {
        params.insert(
            format!("limit.{}", j.name),
            format!("{} {} {}", j.limits.lower, j.limits.upper, j.kind.unit()),
        );
    }
    params
}

/// The parameters of a run, as the recording's `rprkin` metadata record:
/// [`robot_metadata`] and the profile, path, mode, samples, duration and frame rate.
pub fn metadata(robot: &Robot, plan: &Plan) -> BTreeMap<String, String> {
    let mut params = robot_metadata(robot);
    let mut put = |k: &str, v: String| {
        params.insert(k.to_owned(), v);
    };
    put("profile", plan.profile.name().into());
    put("path", plan.path.name().into());
    put("mode", plan.motion.mode().into());
    put("samples", plan.trajectory.len().to_string());
    put("duration_s", plan.duration().to_string());
    put("fps", plan.fps.to_string());
    params
}

/// The channels of a recording and of the live server, each with its
/// schema, on one [`foxglove::Context`]: every sink on that context (an MCAP
/// file, the WebSocket server) receives the same messages, built here once.
pub struct ArmChannels {
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    tool: Channel<PoseInFrame>,
    path: Channel<PosesInFrame>,
    joints: Channel<JointStates>,
}

impl ArmChannels {
    /// The five channels (`/tf`, `/scene`, `/tool_pose`, `/tool_path`,
    /// `/joint_states`) on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> Self {
        ArmChannels {
            tf: ctx.channel_builder("/tf").build(),
            scene: ctx.channel_builder("/scene").build(),
            tool: ctx.channel_builder("/tool_pose").build(),
            path: ctx.channel_builder("/tool_path").build(),
            joints: ctx.channel_builder("/joint_states").build(),
        }
    }

    /// The robot's geometry on `/scene`, and the programmed path (entity
    /// `program_path`, a line in the world frame) where there is one, at
    /// `ns` (nanoseconds since the Unix epoch).
    pub fn log_scene(
        &self,
        robot: &Robot,
        program_path: &[rprkin_kin::nalgebra::Point3<f64>],
        ns: u64,
    ) {
        let mut update = scene_update(robot, ns);
        if program_path.len() >= 2 {
            update.entities.push(SceneEntity {
                timestamp: Some(timestamp(ns)),
                frame_id: WORLD_FRAME.into(),
                id: PROGRAM_PATH_ENTITY.into(),
                lines: vec![LinePrimitive {
                    r#type: line_primitive::Type::LineStrip as i32,
                    pose: Some(pose(&rprkin_kin::nalgebra::Isometry3::identity())),
                    thickness: PROGRAM_PATH_THICKNESS,
                    scale_invariant: true,
                    points: program_path
                        .iter()
                        .map(|p| Point3 {
                            x: p.x,
                            y: p.y,
                            z: p.z,
                        })
                        .collect(),
                    color: Some(color(PROGRAM_PATH_COLOR)),
                    colors: vec![],
                    indices: vec![],
                }],
                ..SceneEntity::default()
            });
        }
        self.scene.log_with_time(&update, ns);
    }

    /// The tool poses of the joint vectors `qs` on `/tool_path`, at `ns`.
    pub fn log_path(&self, arm: &(impl Kinematics + ?Sized), qs: &[Vec<f64>], ns: u64) {
        let msg = PosesInFrame {
            timestamp: Some(timestamp(ns)),
            frame_id: WORLD_FRAME.into(),
            poses: qs.iter().map(|q| pose(&arm.fk_pose_unchecked(q))).collect(),
        };
        self.path.log_with_time(&msg, ns);
    }

    /// One sample, joint vector `q` at `ns`: the link frames on `/tf`, the
    /// tool pose on `/tool_pose` and the joints on `/joint_states`.
    pub fn log_sample(&self, arm: &(impl Kinematics + ?Sized), q: &[f64], ns: u64) {
        self.tf.log_with_time(&frame_transforms(arm, q, ns), ns);
        let tool = PoseInFrame {
            timestamp: Some(timestamp(ns)),
            frame_id: WORLD_FRAME.into(),
            pose: Some(pose(&arm.fk_pose_unchecked(q))),
        };
        self.tool.log_with_time(&tool, ns);
        self.joints.log_with_time(&joint_states(arm, q, ns), ns);
    }
}

/// A writer that remembers its first error: the SDK's sinks report a failed
/// write only to their log, so the recorder checks this before committing.
pub(crate) struct Checked<W> {
    inner: W,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl<W> Checked<W> {
    pub(crate) fn new(inner: W) -> (Self, Arc<Mutex<Option<std::io::Error>>>) {
        let error = Arc::new(Mutex::new(None));
        (
            Checked {
                inner,
                error: Arc::clone(&error),
            },
            error,
        )
    }

    fn note<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r
            && let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(std::io::Error::new(e.kind(), e.to_string()));
        }
        r
    }
}

impl<W: Write> Write for Checked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.note(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.note(r)
    }
}

impl<W: Seek> Seek for Checked<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.note(r)
    }
}

/// An MCAP file on `ctx`: every message logged on the context's channels
/// from now until [`Recording::finish`] goes into it.
pub struct Recording {
    path: PathBuf,
    handle: McapWriterHandle<Checked<BufWriter<File>>>,
    error: Arc<Mutex<Option<std::io::Error>>>,
}

impl Recording {
    /// Starts recording into the new file `path` (an MCAP without
    /// compression, as the `mcap` crate writes it).
    ///
    /// # Errors
    /// [`AppError::Io`] when the file cannot be created, [`AppError::Mcap`]
    /// when the writer cannot start.
    pub fn start(ctx: &Arc<Context>, path: &Path) -> Result<Recording> {
        let file = File::create(path).map_err(|e| AppError::io(path, e))?;
        let (writer, error) = Checked::new(BufWriter::new(file));
        let options = foxglove::McapWriteOptions::new()
            .compression(None)
            .profile("");
        let handle = ctx
            .mcap_writer_with_options(options)
            .create(writer)
            .map_err(fox_err)?;
        Ok(Recording {
            path: path.to_owned(),
            handle,
            error,
        })
    }

    /// Attaches `robot`'s URDF as `NAME.urdf` and writes the `rprkin`
    /// metadata record `params`, then closes the file.
    ///
    /// # Errors
    /// [`AppError::Io`] naming the file for any failed write (a full disk),
    /// [`AppError::Mcap`] for the writer's own errors.
    pub fn finish(self, robot: &Robot, params: BTreeMap<String, String>, at_ns: u64) -> Result<()> {
        let urdf = robot.urdf().unwrap_or_default();
        self.handle
            .attach(&foxglove::McapAttachment {
                log_time: at_ns,
                create_time: at_ns,
                name: format!("{}.urdf", robot.model().name()),
                media_type: "application/xml".into(),
                data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
            })
            .map_err(fox_err)?;
        self.handle
            .write_metadata("rprkin", params)
            .map_err(fox_err)?;
        let closed = self.handle.close();
        let first = self.error.lock().ok().and_then(|mut e| e.take());
        if let Some(e) = first {
            return Err(AppError::io(&self.path, e));
        }
        let mut writer = closed.map_err(fox_err)?;
        writer
            .flush()
            .and_then(|()| writer.inner.get_ref().sync_all())
            .map_err(|e| AppError::io(&self.path, e))
    }
}

fn fox_err(e: foxglove::FoxgloveError) -> AppError {
    AppError::Mcap(e.to_string())
}

/// The colour of the bars drawn for links without a visual.
const BAR_COLOR: [f32; 4] = [0.55, 0.58, 0.64, 1.0];
/// The `/scene` entity that draws a G-code program's path.
pub const PROGRAM_PATH_ENTITY: &str = "program_path";
/// Its colour (magenta, apart from the arm's) and width in pixels.
const PROGRAM_PATH_COLOR: [f32; 4] = [0.85, 0.1, 0.6, 1.0];
const PROGRAM_PATH_THICKNESS: f64 = 2.0;

fn color(c: [f32; 4]) -> Color {
    Color {
        r: f64::from(c[0]),
        g: f64::from(c[1]),
        b: f64::from(c[2]),
        a: f64::from(c[3]),
    }
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// The robot's geometry, one frame-locked entity per link with its visuals:
/// boxes as cubes, cylinders and spheres as themselves, meshes as indexed
/// triangle lists (scaled into metres), and a bar (a cube) to the next link
/// frame for a link without a visual, as the pictures draw it.
fn scene_update(robot: &Robot, t0: u64) -> SceneUpdate {
    let visuals = robot.visuals();
    let bars = crate::scene::link_bars(robot, &robot.view());
    let entities = robot
        .model()
        .link_names()
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut e = SceneEntity {
                timestamp: Some(timestamp(t0)),
                frame_id: name.clone(),
                id: name.clone(),
                frame_locked: true,
                ..SceneEntity::default()
            };
            for (_, at, size) in bars.iter().filter(|(link, ..)| *link == i) {
                e.cubes.push(CubePrimitive {
                    pose: Some(pose(at)),
                    size: Some(vector(*size)),
                    color: Some(color(BAR_COLOR)),
                });
            }
            for p in visuals.parts.iter().filter(|p| p.link == i) {
                let at = Some(pose(&p.origin));
                match &p.shape {
                    PartShape::Box(size) => e.cubes.push(CubePrimitive {
                        pose: at,
                        size: Some(vector(*size)),
                        color: Some(color(p.rgba)),
                    }),
                    PartShape::Cylinder { radius, length } => {
                        e.cylinders.push(CylinderPrimitive {
                            pose: at,
                            size: Some(vector([2.0 * radius, 2.0 * radius, *length])),
                            bottom_scale: 1.0,
                            top_scale: 1.0,
                            color: Some(color(p.rgba)),
                        });
                    }
                    PartShape::Sphere(r) => e.spheres.push(SpherePrimitive {
                        pose: at,
                        size: Some(vector([2.0 * r; 3])),
                        color: Some(color(p.rgba)),
                    }),
                    PartShape::Mesh { mesh, scale } => e.triangles.push(TriangleListPrimitive {
                        pose: at,
                        points: mesh
                            .vertices
                            .iter()
                            .map(|v| Point3 {
                                x: f64::from(v[0]) * scale[0],
                                y: f64::from(v[1]) * scale[1],
                                z: f64::from(v[2]) * scale[2],
                            })
                            .collect(),
                        color: Some(color(p.rgba)),
                        colors: vec![],
                        indices: mesh.faces.iter().flatten().copied().collect(),
                    }),
                }
            }
            e
        })
        .collect();
    SceneUpdate {
        deletions: vec![],
        entities,
    }
}

/// Every link frame in its parent link's frame (the first in [`WORLD_FRAME`]).
fn frame_transforms(arm: &(impl Kinematics + ?Sized), q: &[f64], t: u64) -> FrameTransforms {
    let links = arm.link_names();
    let frames = arm.fk_frames_unchecked(q);
    let transforms = frames
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let (parent, local) = if i == 0 {
                (WORLD_FRAME.to_owned(), *f)
            } else {
                (links[i - 1].clone(), frames[i - 1].inv_mul(f))
            };
            let p = pose(&local);
            FrameTransform {
                timestamp: Some(timestamp(t)),
                parent_frame_id: parent,
                child_frame_id: links[i].clone(),
                translation: p.position,
                rotation: p.orientation,
            }
        })
        .collect();
    FrameTransforms { transforms }
}

fn joint_states(arm: &(impl Kinematics + ?Sized), q: &[f64], t: u64) -> JointStates {
    JointStates {
        timestamp: Some(timestamp(t)),
        joints: arm
            .joints()
            .iter()
            .zip(q)
            .map(|(j, v)| JointState {
                name: j.name.clone(),
                position: Some(*v),
                ..JointState::default()
            })
            .collect(),
    }
}

/// Writes the recording of `plan` on `robot` to `path` (a new file; commit it
/// with the [`OutputWriter`](crate::OutputWriter)); its clock starts at
/// `start_ns`, nanoseconds since the Unix epoch ([`now_ns`] for a live run).
/// The messages go through [`ArmChannels`] on a context of its own, the
/// code path the live server logs through.
///
/// # Errors
/// [`AppError::Io`] or [`AppError::Mcap`].
pub fn write_mcap(path: &Path, robot: &Robot, plan: &Plan, start_ns: u64) -> Result<()> {
    let ctx = Context::new();
    let recording = Recording::start(&ctx, path)?;
    let channels = ArmChannels::new(&ctx);
    let arm = robot.model();
    let traj = &plan.trajectory;
    let t0 = nanos(start_ns, traj.t.first().copied().unwrap_or(0.0));
    channels.log_scene(robot, &plan.program_path, t0);
    channels.log_path(arm, &traj.q, t0);
    for (t, q) in traj.t.iter().zip(&traj.q) {
        channels.log_sample(arm, q, nanos(start_ns, *t));
    }
    recording.finish(robot, metadata(robot, plan), start_ns)
}
