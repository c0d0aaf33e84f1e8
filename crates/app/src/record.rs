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
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use foxglove::Encode;
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, JointState,
    JointStates, Point3, Pose, PoseInFrame, PosesInFrame, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, TriangleListPrimitive, Vector3,
};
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

fn mcap_err(e: mcap::McapError) -> AppError {
    AppError::Mcap(e.to_string())
}

/// The parameters of a run, as the recording's `rprkin` metadata record:
/// arm, joints, profile, path, mode, samples, duration, frame rate, the arm's
/// dimensions (`NAME_UNIT`) and every joint's limits (`limit.JOINT` = `lower upper unit`).
pub fn metadata(robot: &Robot, plan: &Plan) -> BTreeMap<String, String> {
    let arm = robot.model();
    let mut params = BTreeMap::new();
    let mut put = |k: String, v: String| {
        params.insert(k, v);
    };
    put("arm".into(), arm.name().to_owned());
    put("joints".into(), arm.joint_names().join(","));
    put("profile".into(), plan.profile.name().into());
    put("path".into(), plan.path.name().into());
    put("mode".into(), plan.motion.mode().into());
    put("samples".into(), plan.trajectory.len().to_string());
    put("duration_s".into(), plan.duration().to_string());
    put("fps".into(), plan.fps.to_string());
    for p in arm.parameters() {
        put(format!("{}_{}", p.name, p.unit), p.value.to_string());
    }
    for j in arm.joints() {
        put(
            format!("limit.{}", j.name),
            format!("{} {} {}", j.limits.lower, j.limits.upper, j.kind.unit()),
        );
    }
    params
}

/// The channels of a recording, each with its schema.
struct Channels {
    tf: u16,
    scene: u16,
    tool: u16,
    path: u16,
    joints: u16,
}

struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    sequence: u32,
    start_ns: u64,
}

impl<W: Write + Seek> Recorder<W> {
    fn channel<M: Encode>(&mut self, topic: &str) -> Result<u16> {
        let schema =
            M::get_schema().ok_or_else(|| AppError::Mcap(format!("no schema for {topic}")))?;
        let id = self
            .writer
            .add_schema(&schema.name, &schema.encoding, &schema.data)
            .map_err(mcap_err)?;
        self.writer
            .add_channel(id, topic, &M::get_message_encoding(), &BTreeMap::new())
            .map_err(mcap_err)
    }

    fn channels(&mut self) -> Result<Channels> {
        Ok(Channels {
            tf: self.channel::<FrameTransforms>("/tf")?,
            scene: self.channel::<SceneUpdate>("/scene")?,
            tool: self.channel::<PoseInFrame>("/tool_pose")?,
            path: self.channel::<PosesInFrame>("/tool_path")?,
            joints: self.channel::<JointStates>("/joint_states")?,
        })
    }

    fn write<M: Encode>(&mut self, channel: u16, t: f64, msg: &M) -> Result<()> {
        let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        msg.encode(&mut buf)
            .map_err(|e| AppError::Mcap(e.to_string()))?;
        let time = nanos(self.start_ns, t);
        self.sequence += 1;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: self.sequence,
                    log_time: time,
                    publish_time: time,
                },
                &buf,
            )
            .map_err(mcap_err)
    }
}

/// The colour of the bars drawn for links without a visual.
const BAR_COLOR: [f32; 4] = [0.55, 0.58, 0.64, 1.0];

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
///
/// # Errors
/// [`AppError::Io`] or [`AppError::Mcap`].
pub fn write_mcap(path: &Path, robot: &Robot, plan: &Plan, start_ns: u64) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| AppError::io(path, e))?;
    let writer = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mcap_err)?;
    let mut rec = Recorder {
        writer,
        sequence: 0,
        start_ns,
    };
    let ch = rec.channels()?;
    let arm = robot.model();
    let traj = &plan.trajectory;
    let t0 = traj.t.first().copied().unwrap_or(0.0);
    rec.write(ch.scene, t0, &scene_update(robot, nanos(start_ns, t0)))?;
    let path_msg = PosesInFrame {
        timestamp: Some(timestamp(nanos(start_ns, t0))),
        frame_id: WORLD_FRAME.into(),
        poses: traj
            .q
            .iter()
            .map(|q| pose(&arm.fk_pose_unchecked(q)))
            .collect(),
    };
    rec.write(ch.path, t0, &path_msg)?;
    for (t, q) in traj.t.iter().zip(&traj.q) {
        let ns = nanos(start_ns, *t);
        rec.write(ch.tf, *t, &frame_transforms(arm, q, ns))?;
        let tool = PoseInFrame {
            timestamp: Some(timestamp(ns)),
            frame_id: WORLD_FRAME.into(),
            pose: Some(pose(&arm.fk_pose_unchecked(q))),
        };
        rec.write(ch.tool, *t, &tool)?;
        rec.write(ch.joints, *t, &joint_states(arm, q, ns))?;
    }
    let urdf = robot.urdf().unwrap_or_default();
    rec.writer
        .attach(&mcap::Attachment {
            log_time: start_ns,
            create_time: start_ns,
            name: format!("{}.urdf", arm.name()),
            media_type: "application/xml".into(),
            data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
        })
        .map_err(mcap_err)?;
    rec.writer
        .write_metadata(&mcap::records::Metadata {
            name: "rprkin".into(),
            metadata: metadata(robot, plan),
        })
        .map_err(mcap_err)?;
    rec.writer.finish().map_err(mcap_err)?;
    Ok(())
}
