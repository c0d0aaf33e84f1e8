//! `rprkin workspace`: sample the reachable workspace, print its bounds, render the point cloud.

use rprkin_kin::nalgebra::{Isometry3, Point3};
use rprkin_kin::{Arm, Kinematics};
use rprkin_render::{BoxInstance, PngCompression, RenderOptions, Renderer};
use serde::Serialize;

use super::{WorkspaceArgs, print_json};
use crate::AppError;
use crate::scene::{View, arm_scene, sample_configurations};

#[derive(Serialize)]
struct Bounds {
    min: [f64; 3],
    max: [f64; 3],
    max_radius: f64,
}

#[derive(Serialize)]
struct Report {
    arm: String,
    samples: usize,
    sampled: Bounds,
    /// The RPR arm's closed-form envelope: z ∈ [l1 − l2, l1 + l2], r ≤ s_max + l2.
    closed_form: Option<Bounds>,
    image: Option<String>,
}

/// Every combination of lower and upper limits (for up to 10 joints), then `n` spread samples.
fn configurations(arm: &Arm, n: usize) -> Vec<Vec<f64>> {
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

pub(super) fn run(a: &WorkspaceArgs, json: bool) -> Result<(), AppError> {
    if !(1..=1_000_000).contains(&a.samples) {
        return Err(AppError::Usage(format!(
            "--samples {} must be 1 to 1000000",
            a.samples
        )));
    }
    let loaded = a.arm.load()?;
    let arm = &loaded.arm;
    let points: Vec<Point3<f64>> = configurations(arm, a.samples)
        .iter()
        .map(|q| arm.fk_point_unchecked(q))
        .collect();
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    let mut max_radius: f64 = 0.0;
    for p in &points {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
        max_radius = max_radius.max(p.x.hypot(p.y));
    }
    let closed_form = match arm {
        Arm::Rpr(r) => {
            let d = r.dimensions();
            let reach = d.s_max + d.l2;
            Some(Bounds {
                min: [-reach, -reach, d.l1 - d.l2],
                max: [reach, reach, d.l1 + d.l2],
                max_radius: reach,
            })
        }
        _ => None,
    };
    let image = if a.no_render {
        None
    } else {
        let (w, h) = a.size;
        let mut renderer = Renderer::new(RenderOptions {
            width: w,
            height: h,
            ..RenderOptions::default()
        })?;
        let view = View::for_arm(arm);
        let mid = arm.mid_configuration();
        let text = format!(
            "workspace of {}: {} points, z [{:.3}, {:.3}] m, r <= {:.3} m",
            arm.name(),
            points.len(),
            min[2],
            max[2],
            max_radius
        );
        let mut scene = arm_scene(arm, &mid, &view, Some(text))?;
        let dot = (view.max.x - view.min.x) / 200.0;
        let (zlo, zhi) = (min[2], max[2].max(min[2] + 1e-9));
        scene.boxes.extend(points.iter().map(|p| {
            let t = ((p.z - zlo) / (zhi - zlo)) as f32;
            BoxInstance {
                pose: Isometry3::translation(p.x, p.y, p.z),
                size: [dot; 3],
                color: [0.15 + 0.8 * t, 0.35, 0.95 - 0.8 * t, 1.0],
            }
        }));
        let img = renderer.render(&scene, &view.camera(f64::from(w) / f64::from(h)))?;
        if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| AppError::io(dir, e))?;
        }
        img.save_png(&a.out, PngCompression::Fast)?;
        Some(a.out.display().to_string())
    };
    let report = Report {
        arm: arm.name().into(),
        samples: points.len(),
        sampled: Bounds {
            min,
            max,
            max_radius,
        },
        closed_form,
        image,
    };
    if json {
        return print_json(&report);
    }
    let b = &report.sampled;
    println!("{}: {} sampled tool points", report.arm, report.samples);
    println!(
        "  x [{:.6}, {:.6}] m, y [{:.6}, {:.6}] m, z [{:.6}, {:.6}] m, radius <= {:.6} m",
        b.min[0], b.max[0], b.min[1], b.max[1], b.min[2], b.max[2], b.max_radius
    );
    if let Some(c) = &report.closed_form {
        println!(
            "  closed-form envelope: z [{:.6}, {:.6}] m, radius <= {:.6} m",
            c.min[2], c.max[2], c.max_radius
        );
    }
    if let Some(i) = &report.image {
        println!("wrote {i}");
    }
    Ok(())
}
