//! The renderer on the machine's adapter (Mesa's llvmpipe/lavapipe in CI): readback
//! at sizes that need row padding, bad input, atomic sequences.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use nalgebra::{Isometry3, Point3};
use rprkin_render::{Camera, RenderError, RenderOptions, Renderer, Scene, SequenceOptions, Solid};

fn renderer(width: u32, height: u32) -> Renderer {
    Renderer::new(RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    })
    .unwrap_or_else(|e| panic!("no renderer on this machine: {e}"))
}

/// A camera looking down −y at the x–z plane; a wide box fills the left half of the view.
fn half_scene() -> (Scene, Camera) {
    let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
    let scene = Scene {
        solids: vec![Solid::cuboid(
            Isometry3::translation(-50.0, 0.0, 0.0),
            [100.0, 0.1, 100.0],
            [1.0, 0.0, 0.0, 1.0],
        )],
        ..Scene::default()
    };
    (scene, cam)
}

#[test]
fn readback_is_right_at_sizes_that_need_padding() {
    for (w, h) in [(333, 250), (1, 1), (640, 480), (65, 3)] {
        let mut r = renderer(w, h);
        let (scene, cam) = half_scene();
        let img = r.render(&scene, &cam).unwrap();
        assert_eq!(
            (img.width, img.height, img.rgba.len()),
            (w, h, (w * h * 4) as usize)
        );
        if w < 4 {
            continue;
        }
        // Every row shows the same split: box on the left, background on the right.
        let background = img.pixel(w - 1, 0);
        for y in 0..h {
            let left = img.pixel(1, y);
            let right = img.pixel(w - 2, y);
            assert!(left[0] > 100 && left[1] < 80, "row {y}: left {left:?}");
            assert_eq!(right, background, "row {y}");
            assert_eq!(left[3], 255);
        }
        // The split sits at the middle column in every row (sheared rows would move it).
        let edge = |y: u32| (0..w).find(|&x| img.pixel(x, y) == background).unwrap();
        let e0 = edge(0);
        assert!(
            (i64::from(e0) - i64::from(w / 2)).abs() <= 1,
            "edge at {e0} of {w}"
        );
        for y in 1..h {
            assert_eq!(edge(y), e0, "row {y}");
        }
    }
}

#[test]
fn one_pixel_image_is_the_background() {
    let mut r = renderer(1, 1);
    let img = r
        .render(
            &Scene::default(),
            &Camera::look_at(Point3::new(1.0, 1.0, 1.0), Point3::origin()),
        )
        .unwrap();
    let bg = RenderOptions::default().background;
    let want = [
        (bg[0] * 255.0).round() as i32,
        (bg[1] * 255.0).round() as i32,
        (bg[2] * 255.0).round() as i32,
    ];
    let got = img.pixel(0, 0);
    for k in 0..3 {
        assert!(
            (i32::from(got[k]) - want[k]).abs() <= 1,
            "{got:?} vs {want:?}"
        );
    }
}

#[test]
fn bad_sizes_are_errors_not_panics() {
    for (w, h) in [(0, 10), (10, 0), (100_000, 10)] {
        let e = Renderer::new(RenderOptions {
            width: w,
            height: h,
            ..Default::default()
        })
        .err()
        .unwrap();
        assert!(matches!(e, RenderError::InvalidSize { .. }), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("image size {w} × {h} px is invalid")),
            "{e}"
        );
    }
    // Refused before anything is allocated: no adapter is even asked.
    let e = Renderer::new(RenderOptions {
        width: 16_384,
        height: 16_384,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(matches!(e, RenderError::TooManyPixels { .. }), "{e}");
    let e = Renderer::new(RenderOptions {
        msaa: 3,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert_eq!(e.to_string(), "invalid scene: msaa = 3, allowed: 1 or 4");
}

#[test]
fn nan_poses_are_errors() {
    let mut r = renderer(64, 48);
    let (mut scene, cam) = half_scene();
    scene.solids[0].pose.translation.vector.x = f64::NAN;
    let e = r.render(&scene, &cam).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid scene: solid 0 pose = NaN, allowed: finite numbers"
    );
    let bad_cam = Camera::look_at(Point3::origin(), Point3::origin());
    assert!(matches!(
        r.render(&Scene::default(), &bad_cam),
        Err(RenderError::InvalidScene { .. })
    ));
}

#[test]
fn sequences_are_written_whole_with_a_gif() {
    let dir = tempfile::tempdir().unwrap();
    let frames_dir = dir.path().join("out/frames");
    let gif = dir.path().join("out/anim.gif");
    let mut r = renderer(96, 64);
    let (scene, cam) = half_scene();
    let scenes: Vec<Scene> = (0..5)
        .map(|i| {
            let mut s = scene.clone();
            s.solids[0].pose.translation.vector.z = f64::from(i);
            s.overlay = Some(format!("frame {}/5", i + 1));
            s
        })
        .collect();
    let opts = SequenceOptions {
        gif: Some(gif.clone()),
        fps: 10.0,
        ..SequenceOptions::new(&frames_dir)
    };
    let mut seen = Vec::new();
    let out = r
        .render_sequence(&scenes, &cam, &opts, |n| {
            seen.push(n);
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(seen, vec![1, 2, 3, 4, 5]);
    assert_eq!(out.frames.len(), 5);
    for f in &out.frames {
        let img = rprkin_render::Image::load_png(f).unwrap();
        assert_eq!((img.width, img.height), (96, 64));
    }
    assert!(frames_dir.join("frame_0004.png").is_file());
    // Nothing but the finished outputs is left beside them.
    let mut names: Vec<_> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, vec!["anim.gif", "frames"]);
    // The GIF has five frames of the right size and delay: the first whole,
    // the others the part that changed, inside the screen.
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (96, 64));
    let mut count = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 10);
        if count == 0 {
            assert_eq!(
                (frame.left, frame.top, frame.width, frame.height),
                (0, 0, 96, 64)
            );
        } else {
            assert_eq!(frame.dispose, gif::DisposalMethod::Keep);
            assert!(frame.left + frame.width <= 96 && frame.top + frame.height <= 64);
        }
        count += 1;
    }
    assert_eq!(count, 5);
}

/// Scenes with a small cube moving across the view, each with its own overlay.
fn moving_scenes(n: usize) -> (Vec<Scene>, Camera) {
    let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
    let scenes = (0..n)
        .map(|i| Scene {
            solids: vec![Solid::cuboid(
                Isometry3::translation(-2.0 + 0.8 * i as f64, 0.0, 0.0),
                [0.6; 3],
                [0.2, 0.4, 0.9, 1.0],
            )],
            overlay: Some(format!("frame {}", i + 1)),
            ..Scene::default()
        })
        .collect();
    (scenes, cam)
}

#[test]
fn each_frame_of_a_sequence_is_its_own_scene_drawn_alone() {
    // The sequence draws a frame while it reads the one before; each file
    // must still hold its own scene, exactly as a lone render draws it.
    let dir = tempfile::tempdir().unwrap();
    let mut r = renderer(80, 60);
    let (scenes, cam) = moving_scenes(6);
    let out = r
        .render_sequence(&scenes, &cam, &SequenceOptions::new(dir.path()), |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
    let alone: Vec<_> = scenes.iter().map(|s| r.render(s, &cam).unwrap()).collect();
    for (k, file) in out.frames.iter().enumerate() {
        let written = rprkin_render::Image::load_png(file).unwrap();
        assert!(
            written.rgba == alone[k].rgba,
            "frame {k} differs from its scene"
        );
        if k > 0 {
            assert!(
                alone[k].rgba != alone[k - 1].rgba,
                "frames {k} and before are the same"
            );
        }
    }
}

#[test]
fn with_a_gif_each_scene_is_made_and_drawn_once_and_each_frame_is_its_own() {
    // The GIF's palette learns from the first, middle and last frames, drawn
    // before the others: they are written as drawn then, not made again.
    let dir = tempfile::tempdir().unwrap();
    let mut r = renderer(80, 60);
    let (scenes, cam) = moving_scenes(7);
    let mut made = [0; 7];
    let opts = SequenceOptions {
        gif: Some(dir.path().join("anim.gif")),
        ..SequenceOptions::new(dir.path().join("frames"))
    };
    let mut seen = Vec::new();
    let out = r
        .render_sequence_from(
            7,
            |k| {
                made[k] += 1;
                Ok(scenes[k].clone())
            },
            &cam,
            &opts,
            |n| {
                seen.push(n);
                std::ops::ControlFlow::Continue(())
            },
        )
        .unwrap();
    assert_eq!(made, [1; 7]);
    assert_eq!(seen, (1..=7).collect::<Vec<_>>());
    for (k, file) in out.frames.iter().enumerate() {
        let written = rprkin_render::Image::load_png(file).unwrap();
        assert!(
            written.rgba == r.render(&scenes[k], &cam).unwrap().rgba,
            "frame {k} differs from its scene"
        );
    }
}

#[test]
fn a_scene_that_fails_midway_still_lets_the_frames_before_it_be_written() {
    // On one device one frame is in flight when the fifth scene fails, on
    // two devices two: each is still read and written.
    for devices in [1, 2] {
        let dir = tempfile::tempdir().unwrap();
        let mut r = renderer(40, 30);
        let (scenes, cam) = moving_scenes(8);
        let opts = SequenceOptions {
            devices,
            ..SequenceOptions::new(dir.path())
        };
        let mut seen = Vec::new();
        let e = r
            .render_sequence_from(
                8,
                |k| {
                    if k == 4 {
                        Err(RenderError::Cancelled)
                    } else {
                        Ok(scenes[k].clone())
                    }
                },
                &cam,
                &opts,
                |n| {
                    seen.push(n);
                    std::ops::ControlFlow::Continue(())
                },
            )
            .unwrap_err();
        assert!(matches!(e, RenderError::Cancelled), "{e}");
        assert_eq!(r.devices(), devices);
        assert_eq!(seen, [1, 2, 3, 4], "{devices} devices");
        let mut names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "frame_0000.png",
                "frame_0001.png",
                "frame_0002.png",
                "frame_0003.png"
            ],
            "{devices} devices"
        );
        for (k, name) in names.iter().enumerate() {
            let written = rprkin_render::Image::load_png(dir.path().join(name)).unwrap();
            assert!(
                written.rgba == r.render(&scenes[k], &cam).unwrap().rgba,
                "{name}, {devices} devices"
            );
        }
    }
}

#[test]
fn a_second_device_opens_by_itself_only_on_a_cpu_adapter_through_vulkan_for_long_sequences() {
    let dir = tempfile::tempdir().unwrap();
    let (scenes, cam) = moving_scenes(rprkin_render::SECOND_DEVICE_FRAMES);
    let mut r = renderer(40, 30);
    let adapter = r.adapter().clone();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let short = SequenceOptions::new(dir.path().join("short"));
    r.render_sequence(
        &scenes[..rprkin_render::SECOND_DEVICE_FRAMES - 1],
        &cam,
        &short,
        |_| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    assert_eq!(r.devices(), 1, "{adapter:?}");
    let one = SequenceOptions {
        devices: 1,
        ..SequenceOptions::new(dir.path().join("one"))
    };
    r.render_sequence(&scenes, &cam, &one, |_| std::ops::ControlFlow::Continue(()))
        .unwrap();
    assert_eq!(r.devices(), 1, "{adapter:?}");
    let long = SequenceOptions::new(dir.path().join("long"));
    r.render_sequence(
        &scenes,
        &cam,
        &long,
        |_| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    let lavapipe = adapter.device_type == "Cpu" && adapter.backend == "Vulkan";
    assert_eq!(
        r.devices(),
        if lavapipe && cores >= 2 { 2 } else { 1 },
        "{adapter:?}, {cores} cores"
    );
    let three = SequenceOptions {
        devices: 3,
        ..SequenceOptions::new(dir.path().join("three"))
    };
    let e = r
        .render_sequence(&scenes, &cam, &three, |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap_err();
    assert!(
        matches!(&e, RenderError::InvalidScene { what, value, .. } if what == "devices" && *value == 3.0),
        "{e}"
    );
    assert!(e.to_string().contains("1 or 2"), "{e}");
    assert!(!dir.path().join("three").exists());
}

#[test]
fn a_failing_sequence_leaves_the_earlier_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let frames_dir = dir.path().join("frames");
    let mut r = renderer(32, 24);
    let (scene, cam) = half_scene();
    r.render_sequence(
        &[scene.clone(), scene.clone()],
        &cam,
        &SequenceOptions::new(&frames_dir),
        |_| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    let before: Vec<_> = std::fs::read_dir(&frames_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(before.len(), 2);

    // A NaN in the third scene is found before anything is written.
    let mut bad = scene.clone();
    bad.solids[0].size[1] = f64::NAN;
    let e = r
        .render_sequence(
            &[scene.clone(), scene.clone(), bad],
            &cam,
            &SequenceOptions::new(&frames_dir),
            |_| std::ops::ControlFlow::Continue(()),
        )
        .unwrap_err();
    assert!(matches!(e, RenderError::InvalidScene { .. }), "{e}");
    // An unwritable place: a folder under a file.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let e = r
        .render_sequence(
            std::slice::from_ref(&scene),
            &cam,
            &SequenceOptions::new(blocker.join("frames")),
            |_| std::ops::ControlFlow::Continue(()),
        )
        .unwrap_err();
    assert!(matches!(e, RenderError::Io { .. }), "{e}");

    let after: Vec<_> = std::fs::read_dir(&frames_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(before, after);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// Looking down −y: a solid of size 2 at the origin seen by a camera 10 m away.
fn one_solid(shape: rprkin_render::SolidShape) -> Scene {
    Scene {
        solids: vec![Solid {
            shape,
            pose: Isometry3::identity(),
            size: [2.0, 2.0, 2.0],
            color: [0.0, 0.0, 1.0, 1.0],
        }],
        ..Scene::default()
    }
}

#[test]
fn spheres_cylinders_and_meshes_are_drawn_as_themselves() {
    use rprkin_render::{SolidShape, TriMesh};
    use std::sync::Arc;
    let mut r = renderer(200, 200);
    let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
    // The background is light grey, the solid blue (no red at all).
    let red =
        |img: &rprkin_render::Image, x: u32, y: u32| img.rgba[4 * (y * img.width + x) as usize];
    let bg = |img: &rprkin_render::Image, x: u32, y: u32| red(img, x, y) > 200;
    let covered = |img: &rprkin_render::Image, x: u32, y: u32| red(img, x, y) < 100;
    // The silhouette of a 2 m solid spans about 2 / (2·10·tan 20°) = 27 % of the view.
    let (c, corner) = (100, 100 - 24);
    let cube = r.render(&one_solid(SolidShape::Box), &cam).unwrap();
    assert!(covered(&cube, c, c) && covered(&cube, corner, corner));
    let sphere = r.render(&one_solid(SolidShape::Sphere), &cam).unwrap();
    assert!(covered(&sphere, c, c) && bg(&sphere, corner, corner));
    // A cylinder about z seen from the side is a rectangle: its corners are covered too.
    let cyl = r.render(&one_solid(SolidShape::Cylinder), &cam).unwrap();
    assert!(covered(&cyl, c, c) && covered(&cyl, corner, corner));
    assert_ne!(cyl.rgba, cube.rgba, "a cylinder is shaded unlike a box");
    // A mesh: one triangle in the x–z plane, lower-left half of a 2 m square.
    let tri = TriMesh::new(
        &[[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [-1.0, 0.0, 1.0]],
        None,
        &[[0, 1, 2]],
        None,
    )
    .unwrap();
    let mut scene = one_solid(SolidShape::Mesh(Arc::new(tri)));
    scene.solids[0].size = [1.0; 3];
    let img = r.render(&scene, &cam).unwrap();
    assert!(covered(&img, corner, 200 - corner), "lower left is covered");
    assert!(bg(&img, 200 - corner, corner), "upper right is empty");
    // The same mesh again is drawn from the uploaded copy, with the same pixels.
    assert_eq!(r.render(&scene, &cam).unwrap().rgba, img.rgba);
    // A mesh with a bad index is refused when it is made.
    assert!(TriMesh::new(&[[0.0; 3]], None, &[[0, 1, 2]], None).is_err());
}

/// One sample a pixel draws a slanted edge in the box's and the background's
/// colours only; four samples blend the pixels the edge crosses.
#[test]
fn one_sample_has_hard_edges_and_four_blend_them() {
    let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
    let scene = Scene {
        solids: vec![Solid::cuboid(
            Isometry3::rotation(nalgebra::Vector3::y() * 0.3),
            [2.0, 0.1, 2.0],
            [1.0, 0.0, 0.0, 1.0],
        )],
        ..Scene::default()
    };
    let colours = |msaa: u32| {
        let mut r = Renderer::new(RenderOptions {
            width: 96,
            height: 96,
            msaa,
            ..RenderOptions::default()
        })
        .unwrap_or_else(|e| panic!("no renderer on this machine: {e}"));
        assert_eq!(r.samples(), msaa, "the adapter lacks {msaa}× MSAA");
        let img = r.render(&scene, &cam).unwrap();
        let mut seen: Vec<[u8; 4]> = (0..96 * 96).map(|i| img.pixel(i % 96, i / 96)).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len()
    };
    // The box's face (lit evenly: one colour) and the background.
    assert_eq!(colours(1), 2);
    assert!(colours(4) > 2);
}

/// The light a frame's lines take from its background (linear light, summed
/// over the pixels and the three channels): a line's width times its length.
fn line_ink(msaa: u32, scene: &Scene, cam: &Camera) -> f64 {
    let (w, h) = (200u32, 150u32);
    let mut r = Renderer::new(RenderOptions {
        width: w,
        height: h,
        msaa,
        ..RenderOptions::default()
    })
    .unwrap_or_else(|e| panic!("no renderer on this machine: {e}"));
    let img = r.render(scene, cam).unwrap();
    let linear = |v: u8| {
        let c = f64::from(v) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let background = img.pixel(0, 0);
    (0..w * h)
        .map(|i| {
            let p = img.pixel(i % w, i / w);
            (0..3)
                .map(|c| linear(background[c]) - linear(p[c]))
                .sum::<f64>()
        })
        .sum()
}

/// The floor grid alone, seen by `cam`: the light its lines take at 4
/// samples a pixel over that at 1, which must be within 10 % of 1.
fn assert_grid_lines_take_the_same_light(cam: &Camera) {
    let scene = Scene {
        grid: Some(rprkin_render::Grid::default()),
        ..Scene::default()
    };
    let one = line_ink(1, &scene, cam);
    let four = line_ink(4, &scene, cam);
    assert!(one > 10.0, "the grid is in view: {one}");
    let ratio = four / one;
    assert!(
        (0.9..1.1).contains(&ratio),
        "4 samples / 1 sample: {ratio} ({four} / {one})"
    );
}

#[test]
fn four_samples_keep_the_lines_one_pixel_wide() {
    // Seen from above at a slant (lines at many angles): 4 samples a pixel (a
    // frame drawn twice as large, its lines as quads two of its pixels wide)
    // take as much light as the hard one-pixel lines of one sample. Lines
    // one pixel wide in the larger frame would take half.
    assert_grid_lines_take_the_same_light(&Camera::look_at(
        Point3::new(1.0, -2.5, 6.0),
        Point3::new(0.2, 0.3, 0.0),
    ));
}

#[test]
fn a_line_through_the_near_plane_is_drawn_up_to_it() {
    // The camera stands inside the grid: lines run from behind it to far
    // ahead; the parts in front are drawn as at one sample, nothing else
    // (uncut, the quads took 1.2 times the light).
    assert_grid_lines_take_the_same_light(&Camera::look_at(
        Point3::new(0.1, 0.2, 0.4),
        Point3::new(2.0, 2.5, 0.0),
    ));
}

/// Set in the child process that
/// [`with_no_vulkan_driver_the_renderer_takes_gl`] starts.
const NO_VULKAN_CHILD: &str = "RPRKIN_TEST_NO_VULKAN_CHILD";

/// A machine with no Vulkan driver (the loader pointed at none) still gets
/// an adapter, through GL, and draws: on a machine with no GPU device the
/// renderer asks Vulkan alone first and must fall back to every backend
/// when that finds nothing. Run in a child process, since the Vulkan loader
/// reads its environment once per process.
#[test]
fn with_no_vulkan_driver_the_renderer_takes_gl() {
    if std::env::var_os(NO_VULKAN_CHILD).is_some() {
        let mut r = renderer(64, 48);
        let (scene, cam) = half_scene();
        let img = r.render(&scene, &cam).unwrap();
        assert!(img.pixel(1, 24)[0] > 100, "the box is drawn");
        println!("backend: {}", r.adapter().backend);
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "with_no_vulkan_driver_the_renderer_takes_gl",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(NO_VULKAN_CHILD, "1")
        .env_remove("WGPU_BACKEND")
        .env("VK_DRIVER_FILES", "/nonexistent/rprkin-no-driver.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/rprkin-no-driver.json")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("backend: Gl"), "{stdout}");
}
