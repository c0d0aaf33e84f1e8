//! The animation job: endpoints, trajectory, validation, then frames, GIF and MCAP, all or nothing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{
    Arm, Arm4, Kinematics, Profile, Rpr, SerialChain, Timing, Trajectory, cartesian_trajectory,
    joint_trajectory, trapezoid_duration, validate_trajectory,
};
use rprkin_render::{RenderOptions, Renderer, SequenceOptions};
use serde::Serialize;

use crate::AppError;
use crate::scene::{View, arm_scene};

/// An arm and the URDF text that describes it (exported, or the file it came from).
#[derive(Debug, Clone)]
pub struct LoadedArm {
    /// The arm.
    pub arm: Arm,
    /// Its URDF.
    pub urdf: String,
}

/// The built-in arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum ArmKind {
    /// The three-joint RPR arm.
    Rpr,
    /// The four-joint arm.
    Arm4,
}

/// Loads a built-in arm or a URDF file (`tip` picks the tip link).
///
/// # Errors
/// [`AppError::Kin`] for a bad URDF (file, line and cause).
pub fn load_arm(
    kind: Option<ArmKind>,
    urdf: Option<&Path>,
    tip: Option<&str>,
) -> Result<LoadedArm, AppError> {
    match (kind, urdf) {
        (_, Some(path)) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                AppError::Kin(rprkin_kin::KinError::Urdf {
                    source_name: path.display().to_string(),
                    line: None,
                    message: format!("cannot read the file: {e}"),
                })
            })?;
            let chain = SerialChain::from_urdf_file(path, tip)?;
            Ok(LoadedArm {
                arm: Arm::Chain(chain),
                urdf: text,
            })
        }
        (Some(ArmKind::Arm4), None) => {
            let a = Arm4::default();
            Ok(LoadedArm {
                urdf: a.to_urdf(),
                arm: Arm::Arm4(a),
            })
        }
        (Some(ArmKind::Rpr) | None, None) => {
            let a = Rpr::default();
            Ok(LoadedArm {
                urdf: a.to_urdf(),
                arm: Arm::Rpr(a),
            })
        }
    }
}

/// Forward mode (joint vectors, SI units) or inverse mode (tool points, metres; pitch in radians for the four-joint arm).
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
        /// Start and final tool pitch, radians (four-joint arm only).
        pitch: Option<(f64, f64)>,
    },
}

/// Joint-space or Cartesian (straight tool line) motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PathKind {
    /// Interpolate joint values.
    Joint,
    /// Move the tool point on a straight line, IK at every sample.
    Cartesian,
}

/// What to animate and where to write it.
#[derive(Debug, Clone)]
pub struct AnimateRequest {
    /// The arm.
    pub arm: LoadedArm,
    /// The motion's ends.
    pub motion: Motion,
    /// Joint or Cartesian path.
    pub path: PathKind,
    /// Time profile.
    pub profile: Profile,
    /// Samples (frames) and duration; `None`: 60 frames at `fps`, or for the
    /// trapezoidal profile the shortest synchronised time at `fps`.
    pub timing: Option<Timing>,
    /// Frames per second of the GIF.
    pub fps: f64,
    /// Image size, pixels.
    pub size: (u32, u32),
    /// Output folder.
    pub out: PathBuf,
    /// Write PNG frames and the GIF (they need a GPU adapter).
    pub render: bool,
    /// Write the GIF.
    pub gif: bool,
    /// Write the MCAP recording.
    pub mcap: bool,
}

/// What an animation run did.
#[derive(Debug, Clone, Serialize)]
pub struct AnimateReport {
    /// Arm name.
    pub arm: String,
    /// Motion, as given (SI units).
    pub motion: Motion,
    /// Path kind.
    pub path: PathKind,
    /// Profile name.
    pub profile: &'static str,
    /// Samples.
    pub samples: usize,
    /// Duration, seconds.
    pub duration_s: f64,
    /// Joint vector at the start and at the end.
    pub q_start: Vec<f64>,
    /// See `q_start`.
    pub q_end: Vec<f64>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Adapter that rendered, if any.
    pub adapter: Option<String>,
    /// Wall time of the run, seconds.
    pub wall_s: f64,
}

/// The trajectory of a request: endpoints solved and validated, every sample validated.
///
/// # Errors
/// [`AppError::Kin`] naming the bad endpoint or the first bad sample.
pub fn plan(req: &AnimateRequest) -> Result<Trajectory, AppError> {
    let arm = &req.arm.arm;
    let (q0, q1, p, pitch) = match &req.motion {
        Motion::Forward { from, to } => {
            arm.validate(from)?;
            arm.validate(to)?;
            let pitch = arm
                .takes_pitch()
                .then(|| (from[1] + from[2] + from[3], to[1] + to[2] + to[3]));
            (
                from.clone(),
                to.clone(),
                (arm.fk(from)?, arm.fk(to)?),
                pitch,
            )
        }
        Motion::Inverse { from, to, pitch } => {
            let (ps, pf) = (Point3::from(*from), Point3::from(*to));
            let q0 = arm.ik_point(&ps, pitch.map(|p| p.0), &arm.mid_configuration())?;
            let q1 = arm.ik_point(&pf, pitch.map(|p| p.1), &q0)?;
            (q0, q1, (ps, pf), *pitch)
        }
    };
    let timing = match (req.timing, &req.profile) {
        (Some(t), _) => t,
        (
            None,
            Profile::Trapezoidal {
                max_velocity,
                max_acceleration,
            },
        ) => {
            let d = trapezoid_duration(arm, &q0, &q1, max_velocity, max_acceleration)?
                .max(1.0 / req.fps);
            Timing {
                samples: (d * req.fps - 1e-9).ceil() as usize + 1,
                duration: d,
            }
        }
        (None, _) => Timing {
            samples: 60,
            duration: 59.0 / req.fps,
        },
    };
    let traj = match req.path {
        PathKind::Joint => joint_trajectory(arm, &q0, &q1, &req.profile, timing)?,
        PathKind::Cartesian => {
            cartesian_trajectory(arm, &p.0, &p.1, pitch, &q0, &req.profile, timing)?
        }
    };
    validate_trajectory(arm, &traj)?;
    Ok(traj)
}

/// One line of frame text: frame number, joint values (degrees for revolute joints), tool point.
pub fn overlay(arm: &Arm, k: usize, n: usize, q: &[f64]) -> String {
    let mut s = format!("frame {}/{n}", k + 1);
    for (j, v) in arm.joints().iter().zip(q) {
        let name = match j.name.as_str() {
            "theta_a" => "θA",
            "theta_b" => "θB",
            "s_a" => "S_A",
            other => other,
        };
        if j.kind == rprkin_kin::JointKind::Prismatic {
            s.push_str(&format!("  {name} {v:.2} m"));
        } else {
            s.push_str(&format!("  {name} {:.1}°", v.to_degrees()).replace('-', "−"));
        }
    }
    let c = arm.fk_point_unchecked(q);
    s.push_str(&format!("  C ({:.2}, {:.2}, {:.2}) m", c.x, c.y, c.z).replace('-', "−"));
    s
}

/// Runs the job: plans and validates first, then writes every output through
/// temporary names and renames them only when all succeeded, so a failed run
/// leaves an earlier `out/` as it was. `progress(done, total)` follows the frames.
///
/// # Errors
/// [`AppError::Kin`] for invalid input (nothing written), [`AppError::Render`],
/// [`AppError::Io`], [`AppError::Mcap`].
pub fn animate(
    req: &AnimateRequest,
    progress: impl FnMut(usize, usize),
) -> Result<AnimateReport, AppError> {
    let started = Instant::now();
    let traj = plan(req)?;
    let created_out = !req.out.exists();
    std::fs::create_dir_all(&req.out).map_err(|e| AppError::io(&req.out, e))?;
    let result = write_outputs(req, &traj, started, progress);
    if result.is_err() && created_out {
        // Leave no empty folder behind either (remove_dir fails, harmlessly, if anything is in it).
        let _ = std::fs::remove_dir(&req.out);
    }
    result
}

/// Writes the outputs of a planned run: the MCAP aside first, then the frames and GIF (which rename themselves into place), then the MCAP's rename.
fn write_outputs(
    req: &AnimateRequest,
    traj: &Trajectory,
    started: Instant,
    mut progress: impl FnMut(usize, usize),
) -> Result<AnimateReport, AppError> {
    let arm = &req.arm.arm;
    let name = sanitize(arm.name());
    let mut files = Vec::new();
    let mut adapter = None;

    let mcap_path = req.out.join(format!("{name}.mcap"));
    let mcap_tmp = crate::temp_beside(&mcap_path);
    if req.mcap {
        let mut params = BTreeMap::new();
        params.insert("arm".into(), arm.name().to_owned());
        params.insert("joints".into(), arm.joint_names().join(","));
        params.insert("profile".into(), req.profile.name().into());
        params.insert("samples".into(), traj.len().to_string());
        params.insert(
            "duration_s".into(),
            traj.t.last().copied().unwrap_or(0.0).to_string(),
        );
        match arm {
            Arm::Rpr(a) => {
                let d = a.dimensions();
                params.insert("l1_m".into(), d.l1.to_string());
                params.insert("l2_m".into(), d.l2.to_string());
                params.insert("s_max_m".into(), d.s_max.to_string());
            }
            Arm::Arm4(a) => {
                let d = a.dimensions();
                for (k, v) in [
                    ("d1_m", d.d1),
                    ("l1_m", d.l1),
                    ("l2_m", d.l2),
                    ("l3_m", d.l3),
                    ("l4_m", d.l4),
                ] {
                    params.insert(k.into(), v.to_string());
                }
            }
            Arm::Chain(_) => {}
        }
        for j in arm.joints() {
            params.insert(
                format!("limit.{}", j.name),
                format!("{} {} {}", j.limits.lower, j.limits.upper, j.kind.unit()),
            );
        }
        if let Err(e) = crate::record::write_to(&mcap_tmp, arm, &req.arm.urdf, traj, &params) {
            let _ = std::fs::remove_file(&mcap_tmp);
            return Err(e);
        }
    }
    let rendered = if req.render {
        (|| -> Result<_, AppError> {
            let (w, h) = req.size;
            let mut renderer = Renderer::new(RenderOptions {
                width: w,
                height: h,
                ..RenderOptions::default()
            })?;
            adapter = Some(renderer.adapter().name.clone());
            let view = View::for_arm(arm);
            let n = traj.len();
            let scenes = traj
                .q
                .iter()
                .enumerate()
                .map(|(k, q)| arm_scene(arm, q, &view, Some(overlay(arm, k, n, q))))
                .collect::<Result<Vec<_>, _>>()?;
            let opts = SequenceOptions {
                gif: req.gif.then(|| req.out.join(format!("{name}.gif"))),
                fps: req.fps,
                ..SequenceOptions::new(req.out.join("frames"))
            };
            let out = renderer.render_sequence(
                &scenes,
                &view.camera(f64::from(w) / f64::from(h)),
                &opts,
                |k| progress(k, n),
            )?;
            Ok(out)
        })()
    } else {
        Ok(rprkin_render::SequenceOutput {
            frames: vec![],
            gif: None,
        })
    };
    let rendered = match rendered {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_file(&mcap_tmp);
            return Err(e);
        }
    };
    if !rendered.frames.is_empty() {
        files.push(req.out.join("frames"));
    }
    files.extend(rendered.gif);
    if req.mcap {
        std::fs::rename(&mcap_tmp, &mcap_path).map_err(|e| AppError::io(&mcap_path, e))?;
        files.push(mcap_path);
    }
    Ok(AnimateReport {
        arm: arm.name().to_owned(),
        motion: req.motion.clone(),
        path: req.path,
        profile: req.profile.name(),
        samples: traj.len(),
        duration_s: traj.t.last().copied().unwrap_or(0.0),
        q_start: traj.q.first().cloned().unwrap_or_default(),
        q_end: traj.q.last().cloned().unwrap_or_default(),
        files,
        adapter,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// A file-name-safe version of an arm name.
fn sanitize(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "arm".into() } else { s }
}
