//! The reachable workspace: sampled tool points, their bounds, the closed-form
//! envelope where the arm has one, and a picture of the point cloud.

use std::path::PathBuf;

use rprkin_kin::Kinematics;
use rprkin_kin::nalgebra::{Isometry3, Point3};
use rprkin_render::{PngCompression, Solid};
use serde::Serialize;

use crate::error::{AppError, Result};
use crate::robot::Robot;
use crate::scene::{arm_scene, open_view, sample_configurations};
use crate::writer::{OutputKind, OutputWriter};

/// Most random configurations a workspace run samples.
pub const MAX_WORKSPACE_SAMPLES: usize = 1_000_000;

/// An axis-aligned box of tool points, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
    /// Largest distance from the base's z axis.
    pub max_radius: f64,
}

/// What a workspace run found.
#[derive(Debug, Clone, Serialize)]
pub struct WorkspaceReport {
    /// Arm name.
    pub arm: String,
    /// Tool points sampled (limit corners included).
    pub samples: usize,
    /// Bounds of the sampled points.
    pub sampled: Bounds,
    /// The closed-form envelope, where the arm has one (the RPR arm:
    /// z ∈ [l1 − l2, l1 + l2], radius ≤ s_max + l2).
    pub closed_form: Option<Bounds>,
    /// The picture written, if any.
    pub image: Option<PathBuf>,
}

/// Every combination of lower and upper limits (for up to 10 joints), then `n` spread samples.
fn configurations(arm: &(impl Kinematics + ?Sized), n: usize) -> Vec<Vec<f64>> {
    let joints = arm.joints();
    let mut out = Vec::new();
    if joints.len() <= 10 {
        for mask in 0..(1usize << joints.len()) {
            out.push(
                joints
                    .iter()
                    .enumerate()
                    .map(|(i, j)| {
                        let (lo, hi) = j.sampling_range();
                        if mask & (1 << i) == 0 { lo } else { hi }
                    })
                    .collect(),
            );
        }
    }
    out.extend(sample_configurations(arm, n));
    out
}

fn bounds(points: &[Point3<f64>]) -> Bounds {
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    let mut max_radius: f64 = 0.0;
    for p in points {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
        max_radius = max_radius.max(p.x.hypot(p.y));
    }
    Bounds {
        min,
        max,
        max_radius,
    }
}

/// Samples the workspace with `samples` spread configurations (plus the limit
/// corners) and, with `image` = (path, size), renders the point cloud there.
///
/// # Errors
/// [`AppError::InvalidOption`] for a sample count outside 1 to
/// [`MAX_WORKSPACE_SAMPLES`]; [`AppError::Render`]; [`AppError::Io`].
pub fn workspace(
    robot: &Robot,
    samples: usize,
    image: Option<(PathBuf, (u32, u32))>,
) -> Result<WorkspaceReport> {
    if !(1..=MAX_WORKSPACE_SAMPLES).contains(&samples) {
        return Err(AppError::option(
            "samples",
            samples,
            format!("must be 1 to {MAX_WORKSPACE_SAMPLES}"),
        ));
    }
    let arm = robot.model();
    let points: Vec<Point3<f64>> = configurations(arm, samples)
        .iter()
        .map(|q| arm.fk_point_unchecked(q))
        .collect();
    let sampled = bounds(&points);
    let closed_form = arm.workspace_envelope().map(|e| Bounds {
        min: e.min.into(),
        max: e.max.into(),
        max_radius: e.max_radius,
    });
    if let Some((path, _)) = &image {
        crate::plot::require_png(path, "out", "the workspace picture")?;
    }
    let image = match image {
        Some((path, size)) => Some(render_cloud(robot, &points, &sampled, path, size)?),
        None => None,
    };
    Ok(WorkspaceReport {
        arm: arm.name().into(),
        samples: points.len(),
        sampled,
        closed_form,
        image,
    })
}

/// The arm at mid-limits among its sampled tool points, coloured by height, into a PNG at `path`.
fn render_cloud(
    robot: &Robot,
    points: &[Point3<f64>],
    b: &Bounds,
    path: PathBuf,
    size: (u32, u32),
) -> Result<PathBuf> {
    let arm = robot.model();
    let (mut renderer, view, camera) = open_view(robot, size)?;
    let text = format!(
        "workspace of {}: {} points, z [{:.3}, {:.3}] m, r <= {:.3} m",
        arm.name(),
        points.len(),
        b.min[2],
        b.max[2],
        b.max_radius
    );
    let mut scene = arm_scene(robot, &arm.mid_configuration(), &view, Some(text))?;
    let dot = (view.max.x - view.min.x) / 200.0;
    let (zlo, zhi) = (b.min[2], b.max[2].max(b.min[2] + 1e-9));
    scene.solids.extend(points.iter().map(|p| {
        let t = ((p.z - zlo) / (zhi - zlo)) as f32;
        Solid::cuboid(
            Isometry3::translation(p.x, p.y, p.z),
            [dot; 3],
            [0.15 + 0.8 * t, 0.35, 0.95 - 0.8 * t, 1.0],
        )
    }));
    let img = renderer.render(&scene, &camera)?;
    let (mut writer, name) = OutputWriter::for_file(&path)?;
    img.save_png(writer.stage(&name, OutputKind::File)?, PngCompression::Fast)?;
    Ok(writer.commit()?.swap_remove(0))
}
