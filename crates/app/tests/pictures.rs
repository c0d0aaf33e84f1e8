//! The pictures as a user looks at them: the camera fits the motion (the arm
//! fills at least half the frame's width or height and never leaves it), and
//! the GIF shows the PNG frames' colours (mean channel error ≤ 3, the
//! background exact).

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::path::PathBuf;

use rprkin_app::scene::{Decorations, View, ViewAngles, animation_scenes};
use rprkin_app::{BuiltinArm, Motion, MotionRequest, OutputRequest, Outputs, Robot, animate, plan};
use rprkin_render::{Image, RenderOptions, Renderer};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The arm's pixel bounding box (everything that is not background) in the
/// first, middle and last frames of `motion`, drawn without grid, axes, text
/// or path, with the camera `animate` uses.
fn arm_boxes(robot: &Robot, motion: Motion) -> Vec<(u32, u32, u32, u32)> {
    let p = plan(robot, &MotionRequest::new(motion)).unwrap();
    let q = &p.trajectory.q;
    let view = View::around_motion(robot, q)
        .looking(ViewAngles::ISO, 1.0)
        .unwrap();
    let bare = Decorations {
        path: false,
        markers: false,
        triads: false,
        grid_label: false,
    };
    let scenes = animation_scenes(robot, q, None, &view, &bare).unwrap();
    let mut r = Renderer::new(RenderOptions::default()).unwrap();
    let camera = view.motion_camera(robot, q, 640.0 / 480.0);
    [0, q.len() / 2, q.len() - 1]
        .iter()
        .map(|&k| {
            let mut s = scenes[k].clone();
            s.grid = None;
            s.axes = None;
            s.overlay = None;
            let img = r.render(&s, &camera).unwrap();
            bounding_box(&img)
        })
        .collect()
}

fn bounding_box(img: &Image) -> (u32, u32, u32, u32) {
    let bg = &img.rgba[..3].to_vec();
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for y in 0..img.height {
        for x in 0..img.width {
            let i = 4 * (y * img.width + x) as usize;
            if img.rgba[i..i + 3] != bg[..] {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    (x0, y0, x1, y1)
}

#[test]
fn the_camera_fits_the_motion_and_the_arm_fills_the_frame() {
    let mesh_arm =
        Robot::from_urdf_file(&root().join("assets/mesh_arm/urdf/mesh_arm.urdf"), None).unwrap();
    let iiwa =
        Robot::from_urdf_file(&root().join("crates/kin/tests/data/iiwa14.urdf"), None).unwrap();
    let deg = |v: &[f64]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
    let cases = [
        ("rpr default", Robot::builtin(BuiltinArm::Rpr), None),
        ("arm4 default", Robot::builtin(BuiltinArm::Arm4), None),
        (
            "arm4 README",
            Robot::builtin(BuiltinArm::Arm4),
            Some(Motion::inverse(
                [0.35, 0.0, 0.25],
                [0.1, 0.3, 0.35],
                Some((0.0, 20f64.to_radians())),
            )),
        ),
        (
            "iiwa README",
            iiwa,
            Some(Motion::Forward {
                from: deg(&[0.0, 20.0, 0.0, -90.0, 0.0, 60.0, 0.0]),
                to: deg(&[40.0, 40.0, 10.0, -70.0, 5.0, 60.0, -20.0]),
            }),
        ),
        (
            "mesh arm README",
            mesh_arm,
            Some(Motion::Forward {
                from: deg(&[0.0, 20.0, 30.0, 0.0]),
                to: deg(&[120.0, 60.0, -60.0, 40.0]),
            }),
        ),
    ];
    for (name, robot, motion) in cases {
        let motion = motion.unwrap_or_else(|| robot.default_motion().unwrap().clone());
        for (frame, (x0, y0, x1, y1)) in ["first", "middle", "last"]
            .iter()
            .zip(arm_boxes(&robot, motion))
        {
            let (w, h) = (f64::from(x1 - x0 + 1), f64::from(y1 - y0 + 1));
            let fill = (w / 640.0).max(h / 480.0);
            assert!(
                fill >= 0.5,
                "{name}, {frame} frame: the arm spans only {w} × {h} px of 640 × 480"
            );
            assert!(
                x0 > 0 && y0 > 0 && x1 < 639 && y1 < 479,
                "{name}, {frame} frame: the arm touches the edge"
            );
        }
    }
}

#[test]
fn the_gif_shows_the_frames_colours_and_the_exact_background() {
    let dir = tempfile::tempdir().unwrap();
    let robot = Robot::builtin(BuiltinArm::Rpr);
    let mut out = OutputRequest::new(dir.path());
    out.outputs = Outputs {
        frames: true,
        gif: true,
        mcap: false,
        plot: true,
        video: None,
    };
    let req = MotionRequest::default_for(&robot).unwrap();
    animate(&robot, &req, &out, |_, _| {}).unwrap();
    let file = std::fs::File::open(dir.path().join("rpr.gif")).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(file).unwrap();
    let (w, h) = (usize::from(dec.width()), usize::from(dec.height()));
    assert_eq!((w, h), (640, 480));
    // What a viewer shows: each frame drawn over the ones before (frames
    // after the first hold only what changed, the rest transparent).
    let mut screen = vec![0u8; 4 * w * h];
    let mut k = 0;
    let mut worst: f64 = 0.0;
    let mut partial = 0;
    while let Some(frame) = dec.read_next_frame().unwrap() {
        let (left, top) = (usize::from(frame.left), usize::from(frame.top));
        let fw = usize::from(frame.width);
        if k == 0 {
            assert_eq!((fw, usize::from(frame.height)), (w, h));
        }
        partial += usize::from(fw * usize::from(frame.height) < w * h);
        for (i, px) in frame.buffer.chunks_exact(4).enumerate() {
            if px[3] != 0 {
                let at = 4 * ((top + i / fw) * w + left + i % fw);
                screen[at..at + 4].copy_from_slice(px);
            }
        }
        let png = Image::load_png(dir.path().join(format!("rpr_frames/frame_{k:04}.png"))).unwrap();
        assert_eq!(screen.len(), png.rgba.len());
        let mut err = 0u64;
        for (g, p) in screen.chunks_exact(4).zip(png.rgba.chunks_exact(4)) {
            err += (0..3).map(|i| u64::from(g[i].abs_diff(p[i]))).sum::<u64>();
        }
        worst = worst.max(err as f64 / (3.0 * (png.rgba.len() / 4) as f64));
        // The top-right corner is background in every frame, and stays it exactly.
        let i = 4 * (png.width as usize - 1);
        assert_eq!(screen[i..i + 3], png.rgba[i..i + 3]);
        k += 1;
    }
    assert_eq!(k, 60);
    // Frames after the first are the part that changed.
    assert!(partial >= 50, "{partial} of 59 frames were partial");
    assert!(
        worst <= 3.0,
        "mean channel error {worst:.2} in the worst frame"
    );
}
