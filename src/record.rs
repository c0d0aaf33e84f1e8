//! MCAP recordings that Foxglove plays as a moving 3-D arm, without ROS.
//!
//! Written with the `mcap` crate; the message types and their protobuf
//! schemas come from Foxglove's own SDK crate (`foxglove::messages`).
//! Channels:
//!
//! | topic | message | what |
//! | --- | --- | --- |
//! | `/tf` | `foxglove.FrameTransforms` | every link frame in its parent link (the first in `world`), at every sample |
//! | `/scene` | `foxglove.SceneUpdate` | one entity per link with its cubes, frame-locked, sent once |
//! | `/tool_pose` | `foxglove.PoseInFrame` | the tool pose in `world`, at every sample |
//! | `/tool_path` | `foxglove.PosesInFrame` | the whole tool path, sent once |
//! | `/joint_states` | `foxglove.JointStates` | joint positions, at every sample |
//!
//! The arm's URDF is attached as `NAME.urdf`; its parameters are a metadata record `rprkin`.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use foxglove::Encode;
use foxglove::messages::{
    Color, CubePrimitive, FrameTransform, FrameTransforms, JointState, JointStates, Pose,
    PoseInFrame, PosesInFrame, Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
};
use rprkin_kin::nalgebra::Isometry3;
use rprkin_kin::{Arm, Kinematics, Trajectory};

use crate::AppError;

/// The root frame of every recording.
pub const WORLD_FRAME: &str = "world";

fn timestamp(t: f64) -> Timestamp {
    let ns = (t * 1e9).round() as u64;
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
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

struct Recorder<W: std::io::Write + std::io::Seek> {
    writer: mcap::Writer<W>,
    sequence: u32,
}

impl<W: std::io::Write + std::io::Seek> Recorder<W> {
    fn channel<M: Encode>(&mut self, topic: &str) -> Result<u16, AppError> {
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

    fn write<M: Encode>(&mut self, channel: u16, t: f64, msg: &M) -> Result<(), AppError> {
        let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        msg.encode(&mut buf)
            .map_err(|e| AppError::Mcap(e.to_string()))?;
        let time = (t * 1e9).round() as u64;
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

fn mcap_err(e: mcap::McapError) -> AppError {
    AppError::Mcap(e.to_string())
}

/// Writes the recording of `traj` on `arm` to `path` (through a temporary file
/// beside it, renamed only when complete). `urdf` is attached; `params` become
/// the `rprkin` metadata record.
///
/// # Errors
/// [`AppError::Io`] or [`AppError::Mcap`]; no partial file is left.
pub fn write_mcap(
    path: &Path,
    arm: &Arm,
    urdf: &str,
    traj: &Trajectory,
    params: &BTreeMap<String, String>,
) -> Result<(), AppError> {
    let tmp = crate::temp_beside(path);
    let result = write_to(&tmp, arm, urdf, traj, params)
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| AppError::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes the recording to `tmp` without renaming it (for callers that commit several outputs together).
pub(crate) fn write_to(
    tmp: &Path,
    arm: &Arm,
    urdf: &str,
    traj: &Trajectory,
    params: &BTreeMap<String, String>,
) -> Result<(), AppError> {
    let file = std::fs::File::create(tmp).map_err(|e| AppError::io(tmp, e))?;
    let writer = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mcap_err)?;
    let mut rec = Recorder {
        writer,
        sequence: 0,
    };
    let tf = rec.channel::<FrameTransforms>("/tf")?;
    let scene = rec.channel::<SceneUpdate>("/scene")?;
    let tool = rec.channel::<PoseInFrame>("/tool_pose")?;
    let path_ch = rec.channel::<PosesInFrame>("/tool_path")?;
    let joints = rec.channel::<JointStates>("/joint_states")?;

    let links = arm.link_names();
    let t0 = traj.t.first().copied().unwrap_or(0.0);
    // Geometry once, locked to the link frames.
    let entities = links
        .iter()
        .enumerate()
        .map(|(i, name)| SceneEntity {
            timestamp: Some(timestamp(t0)),
            frame_id: name.clone(),
            id: name.clone(),
            frame_locked: true,
            cubes: arm
                .link_boxes()
                .iter()
                .filter(|b| b.link == i)
                .map(|b| CubePrimitive {
                    pose: Some(pose(&b.origin)),
                    size: Some(Vector3 {
                        x: b.size[0],
                        y: b.size[1],
                        z: b.size[2],
                    }),
                    color: Some(Color {
                        r: b.rgba[0],
                        g: b.rgba[1],
                        b: b.rgba[2],
                        a: b.rgba[3],
                    }),
                })
                .collect(),
            ..SceneEntity::default()
        })
        .collect();
    rec.write(
        scene,
        t0,
        &SceneUpdate {
            deletions: vec![],
            entities,
        },
    )?;
    let path_poses: Vec<Pose> = traj
        .q
        .iter()
        .map(|q| pose(&arm.fk_pose_unchecked(q)))
        .collect();
    rec.write(
        path_ch,
        t0,
        &PosesInFrame {
            timestamp: Some(timestamp(t0)),
            frame_id: WORLD_FRAME.into(),
            poses: path_poses,
        },
    )?;

    for (t, q) in traj.t.iter().zip(&traj.q) {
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
                    timestamp: Some(timestamp(*t)),
                    parent_frame_id: parent,
                    child_frame_id: links[i].clone(),
                    translation: p.position,
                    rotation: p.orientation,
                }
            })
            .collect();
        rec.write(tf, *t, &FrameTransforms { transforms })?;
        rec.write(
            tool,
            *t,
            &PoseInFrame {
                timestamp: Some(timestamp(*t)),
                frame_id: WORLD_FRAME.into(),
                pose: Some(pose(&arm.fk_pose_unchecked(q))),
            },
        )?;
        let js = arm
            .joints()
            .iter()
            .zip(q)
            .map(|(j, v)| JointState {
                name: j.name.clone(),
                position: Some(*v),
                ..JointState::default()
            })
            .collect();
        rec.write(
            joints,
            *t,
            &JointStates {
                timestamp: Some(timestamp(*t)),
                joints: js,
            },
        )?;
    }
    rec.writer
        .attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: format!("{}.urdf", arm.name()),
            media_type: "application/xml".into(),
            data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
        })
        .map_err(mcap_err)?;
    rec.writer
        .write_metadata(&mcap::records::Metadata {
            name: "rprkin".into(),
            metadata: params.clone(),
        })
        .map_err(mcap_err)?;
    rec.writer.finish().map_err(mcap_err)?;
    Ok(())
}
