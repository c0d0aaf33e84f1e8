//! Golden images: the RPR arm at two poses, the four-joint arm and the mesh
//! arm of `assets/mesh_arm` (STL, OBJ, cylinders, a sphere, a box, a bare link),
//! and a frame of an animation of each (camera fitted to the motion, tool path,
//! markers; triads on two of them), rendered on the
//! machine's adapter (Mesa's llvmpipe in CI) and compared with references made
//! on llvmpipe, with a per-channel tolerance and a maximum fraction of differing
//! pixels. On failure `target/golden/NAME-actual.png` and `NAME-diff.png` are
//! written; `RPRKIN_REGENERATE_GOLDEN=1` rewrites the references and
//! `tests/golden/ADAPTER.txt`, which records the adapter that made them.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::path::{Path, PathBuf};

use rprkin_app::scene::{Decorations, View, ViewAngles, animation_scenes, arm_scene};
use rprkin_app::{BuiltinArm, Motion, MotionRequest, Robot, plan};
use rprkin_render::{Image, PngCompression, RenderOptions, Renderer};

/// A channel may differ by this much (of 255) before the pixel counts as different.
const CHANNEL_TOLERANCE: u8 = 24;
/// At most this fraction of pixels may differ (edges and text rasterise differently across drivers).
const MAX_DIFFERING_FRACTION: f64 = 0.01;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn out_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/golden")
}

fn compare(name: &str, actual: &Image, renderer: &Renderer) {
    let reference = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("RPRKIN_REGENERATE_GOLDEN").is_some() {
        actual.save_png(&reference, PngCompression::High).unwrap();
        let a = renderer.adapter();
        std::fs::write(
            golden_dir().join("ADAPTER.txt"),
            format!(
                "References made on: {} ({} backend, {}, device type {})\n",
                a.name, a.backend, a.driver, a.device_type
            ),
        )
        .unwrap();
        return;
    }
    let expected = Image::load_png(&reference)
        .unwrap_or_else(|e| panic!("{e}: regenerate with RPRKIN_REGENERATE_GOLDEN=1"));
    assert_eq!(
        (actual.width, actual.height),
        (expected.width, expected.height),
        "{name}: size"
    );
    let mut diff = actual.clone();
    let mut differing = 0usize;
    for (i, (a, e)) in actual
        .rgba
        .chunks_exact(4)
        .zip(expected.rgba.chunks_exact(4))
        .enumerate()
    {
        let worst = (0..4).map(|k| a[k].abs_diff(e[k])).max().unwrap_or(0);
        let over = worst > CHANNEL_TOLERANCE;
        differing += usize::from(over);
        let v = if over {
            [255, 0, 255, 255]
        } else {
            [a[0] / 4 + 190, a[1] / 4 + 190, a[2] / 4 + 190, 255]
        };
        diff.rgba[i * 4..i * 4 + 4].copy_from_slice(&v);
    }
    let fraction = differing as f64 / (actual.width * actual.height) as f64;
    if fraction > MAX_DIFFERING_FRACTION {
        std::fs::create_dir_all(out_dir()).unwrap();
        let save = |suffix: &str, img: &Image| {
            let p: PathBuf = out_dir().join(format!("{name}-{suffix}.png"));
            img.save_png(&p, PngCompression::Fast).unwrap();
            p
        };
        let a = save("actual", actual);
        let d = save("diff", &diff);
        panic!(
            "{name}: {:.3} % of pixels differ by more than {CHANNEL_TOLERANCE}/255 (allowed {:.3} %) on {:?}; see {} and {}",
            fraction * 100.0,
            MAX_DIFFERING_FRACTION * 100.0,
            renderer.adapter(),
            a.display(),
            d.display()
        );
    }
}

fn render(renderer: &mut Renderer, robot: &Robot, q: &[f64], overlay: &str) -> Image {
    let view = robot.view();
    let scene = arm_scene(robot, q, &view, Some(overlay.to_owned())).unwrap();
    let o = renderer.options();
    renderer
        .render(
            &scene,
            &view.camera(f64::from(o.width) / f64::from(o.height)),
        )
        .unwrap()
}

#[test]
fn golden_images() {
    let mut renderer = Renderer::new(RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let rpr = Robot::builtin(BuiltinArm::Rpr);
    let arm4 = Robot::builtin(BuiltinArm::Arm4);
    let mesh_arm = Robot::from_urdf_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/mesh_arm/urdf/mesh_arm.urdf"),
        None,
    )
    .unwrap();
    // Every mesh is found (package://mesh_arm from the folders above the URDF) and read.
    assert!(
        mesh_arm.visuals().warnings.is_empty(),
        "{:?}",
        mesh_arm.visuals().warnings
    );
    assert_eq!(mesh_arm.visuals().parts.len(), 7);
    let cases: [(&str, &Robot, Vec<f64>, &str); 4] = [
        (
            "rpr_reach",
            &rpr,
            vec![0.6, 1.8, -0.4],
            "rpr  θA 34.4°  S_A 1.80 m  θB −22.9°",
        ),
        (
            "rpr_folded",
            &rpr,
            vec![-2.2, 0.6, 1.2],
            "rpr  θA −126.1°  S_A 0.60 m  θB 68.8°",
        ),
        (
            "arm4",
            &arm4,
            vec![0.5, 1.1, -0.7, 0.3],
            "arm4  t1 28.6°  t2 63.0°  t3 −40.1°  t4 17.2°",
        ),
        (
            "mesh_arm",
            &mesh_arm,
            vec![0.8, 0.9, -1.1, 0.6],
            "mesh_arm  base_yaw 45.8°  shoulder_pitch 51.6°  elbow_pitch −63.0°",
        ),
    ];
    for (name, arm, q, text) in cases {
        let img = render(&mut renderer, arm, &q, text);
        compare(name, &img, &renderer);
    }
    // Animation frames: the camera fitted to the motion, the tool path (travelled
    // part bright), the start and target markers labelled Ps and Pf, the grid
    // label; the four-joint arm from the front with link triads; and the mesh
    // arm through the README's motion, with triads, seen from 30° azimuth.
    let deg = |v: [f64; 4]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
    let mesh_motion = Motion::Forward {
        from: deg([0.0, 20.0, 30.0, 0.0]),
        to: deg([120.0, 60.0, -60.0, 40.0]),
    };
    let side: ViewAngles = "30,25".parse().unwrap();
    for (name, robot, motion, angles, triads, k) in [
        ("rpr_motion", &rpr, None, ViewAngles::ISO, false, 30),
        (
            "arm4_front_triads",
            &arm4,
            None,
            ViewAngles::FRONT,
            true,
            45,
        ),
        (
            "mesh_arm_motion",
            &mesh_arm,
            Some(mesh_motion),
            side,
            true,
            40,
        ),
    ] {
        let request = match motion {
            Some(m) => MotionRequest::new(m),
            None => MotionRequest::default_for(robot).unwrap(),
        };
        let p = plan(robot, &request).unwrap();
        let q = &p.trajectory.q;
        let view = View::around_motion(robot, q).looking(angles, 1.0).unwrap();
        let decorations = Decorations {
            triads,
            ..Decorations::default()
        };
        let scenes = animation_scenes(robot, q, Some(&p.motion), &view, &decorations).unwrap();
        let camera = view.motion_camera(robot, q, 640.0 / 480.0);
        let img = renderer.render(&scenes[k], &camera).unwrap();
        compare(name, &img, &renderer);
    }
    assert!(Path::new(&golden_dir().join("ADAPTER.txt")).is_file());
}
