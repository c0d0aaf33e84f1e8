//! `rprkin fk | ik | validate | urdf | workspace`: one result, printed as text or JSON.

use std::fmt::Write as _;

use rprkin_app::workspace::workspace as sample_workspace;
use rprkin_app::{OutputKind, OutputWriter, Robot};
use rprkin_kin::IkTarget;
use rprkin_kin::nalgebra::{Point3, UnitQuaternion};
use serde::Serialize;

use super::animate::fmt_q;
use super::args::{IkArgs, JointsArgs, UrdfArgs, WorkspaceArgs, point};
use super::{CliError, emit, emit_json};

fn quat(r: &UnitQuaternion<f64>) -> [f64; 4] {
    [r.coords.x, r.coords.y, r.coords.z, r.coords.w]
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

pub(super) fn fk(a: &JointsArgs, json: bool) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    let arm = robot.model();
    let q = a.arm.joints_si(arm, &a.joints, "--joints")?;
    let pose = arm.fk_pose(&q)?;
    let frames = arm.fk_frames(&q)?;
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
        return emit_json(&out);
    }
    let mut s = format!("{}: q = {}\n", out.arm, fmt_q(arm, &q));
    let _ = writeln!(s, "tool point ({:.6}, {:.6}, {:.6}) m", t.x, t.y, t.z);
    let (r, p, y) = pose.rotation.euler_angles();
    let _ = writeln!(
        s,
        "tool orientation rpy ({:.4}°, {:.4}°, {:.4}°)",
        r.to_degrees(),
        p.to_degrees(),
        y.to_degrees()
    );
    for f in &out.frames {
        let _ = writeln!(
            s,
            "  {:<12} ({:.6}, {:.6}, {:.6}) m",
            f.link, f.position[0], f.position[1], f.position[2]
        );
    }
    emit(&s)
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

pub(super) fn ik(a: &IkArgs, json: bool) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    let arm = robot.model();
    let target = Point3::from(point(&a.point, "--point")?);
    let pitch = a.pitch.map(|p| a.arm.angle_si(p));
    if arm.has_tool_pitch() && pitch.is_none() {
        return Err(CliError::Usage(format!(
            "the IK of arm \"{}\" needs --pitch (degrees, the tool pitch t2+t3+t4)",
            arm.name()
        )));
    }
    let current = match &a.current {
        Some(c) => a.arm.joints_si(arm, c, "--current")?,
        None => arm.mid_configuration(),
    };
    let set = arm.ik_solutions(&IkTarget::point(target, pitch), &current)?;
    let out = IkOut {
        arm: arm.name().into(),
        target: [target.x, target.y, target.z],
        pitch,
        nearest: set.nearest,
        free_joint: set.free_joint,
        solutions: set.solutions,
    };
    if json {
        return emit_json(&out);
    }
    let mut s = format!(
        "{}: {} solution(s) for ({:.4}, {:.4}, {:.4}) m{}\n",
        out.arm,
        out.solutions.len(),
        target.x,
        target.y,
        target.z,
        pitch
            .map(|p| format!(", pitch {:.3}°", p.to_degrees()))
            .unwrap_or_default()
    );
    for (i, q) in out.solutions.iter().enumerate() {
        let mark = if i == out.nearest { '*' } else { ' ' };
        let _ = writeln!(s, "  {mark} {}", fmt_q(arm, q));
    }
    if let Some(j) = out.free_joint {
        let _ = writeln!(
            s,
            "joint {} is free on this target (kept at its current value)",
            arm.joints()[j].name
        );
    }
    if !set.closed_form {
        s.push_str("(numeric IK: the solution nearest --current)\n");
    }
    emit(&s)
}

pub(super) fn validate(a: &JointsArgs, json: bool) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    let arm = robot.model();
    let q = a.arm.joints_si(arm, &a.joints, "--joints")?;
    if let Err(e) = arm.validate(&q) {
        let e = CliError::from(e);
        let e = if a.arm.radians { e } else { e.in_degrees() };
        if json {
            let mut v = serde_json::json!({ "arm": arm.name(), "q": q, "valid": false });
            if let (Some(obj), Some(err)) = (v.as_object_mut(), e.to_json().get("error")) {
                obj.insert("error".into(), err.clone());
            }
            emit_json(&v)?;
            return Err(CliError::Reported(e.exit_code()));
        }
        return Err(e);
    }
    if json {
        return emit_json(&serde_json::json!({ "arm": arm.name(), "q": q, "valid": true }));
    }
    emit(&format!("{}: valid: {}\n", arm.name(), fmt_q(arm, &q)))
}

pub(super) fn urdf(a: &UrdfArgs, json: bool) -> Result<(), CliError> {
    let robot = Robot::builtin(a.arm);
    let text = robot.urdf().unwrap_or_default();
    match &a.out {
        Some(path) => {
            let (mut writer, name) = OutputWriter::for_file(path)?;
            let staged = writer.stage(&name, OutputKind::File)?;
            std::fs::write(&staged, text).map_err(|e| rprkin_app::AppError::Io {
                path: path.clone(),
                source: e,
            })?;
            writer.commit()?;
            if json {
                emit_json(&serde_json::json!({ "arm": robot.name(), "file": path }))
            } else {
                emit(&format!("wrote {}\n", path.display()))
            }
        }
        None if json => emit_json(&serde_json::json!({ "arm": robot.name(), "urdf": text })),
        None => emit(text),
    }
}

pub(super) fn workspace(a: &WorkspaceArgs, json: bool) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    let image = (!a.no_render).then(|| (a.out.clone(), a.size));
    let samples = usize::try_from(a.samples).map_err(|_| {
        CliError::Usage(format!(
            "--samples {} must be a whole number from 1 to {}",
            a.samples,
            rprkin_app::workspace::MAX_WORKSPACE_SAMPLES
        ))
    })?;
    let report = sample_workspace(&robot, samples, image)?;
    if report.image.is_some() {
        super::animate::warn(&robot.visuals().warnings);
    }
    if json {
        return emit_json(&report);
    }
    let b = &report.sampled;
    let mut s = format!("{}: {} sampled tool points\n", report.arm, report.samples);
    let _ = writeln!(
        s,
        "  x [{:.6}, {:.6}] m, y [{:.6}, {:.6}] m, z [{:.6}, {:.6}] m, radius <= {:.6} m",
        b.min[0], b.max[0], b.min[1], b.max[1], b.min[2], b.max[2], b.max_radius
    );
    if let Some(c) = &report.closed_form {
        let _ = writeln!(
            s,
            "  closed-form envelope: z [{:.6}, {:.6}] m, radius <= {:.6} m",
            c.min[2], c.max[2], c.max_radius
        );
    }
    if let Some(i) = &report.image {
        let _ = writeln!(s, "wrote {}", i.display());
    }
    emit(&s)
}
