//! Frames per second of the RPR scene at 640 × 480 with 4 samples a pixel
//! (`cargo bench --bench render_fps`): (a) render + readback, (b) end to end
//! into PNG files on disk, (c) the same with the GIF.

use std::time::Instant;

use rprkin_app::scene::arm_scene;
use rprkin_app::{BuiltinArm, Robot};
use rprkin_render::{RenderOptions, Renderer, Scene, SequenceOptions};

const FRAMES: usize = 300;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let robot = Robot::builtin(BuiltinArm::Rpr);
    let view = robot.view();
    let scenes: Vec<Scene> = (0..FRAMES)
        .map(|i| {
            let t = i as f64 / (FRAMES - 1) as f64;
            let q = [-1.0 + 2.5 * t, 0.5 + 1.5 * t, -0.6 + 1.4 * t];
            let text = format!(
                "frame {}/{FRAMES}  θA {:.1}°  S_A {:.2} m  θB {:.1}°",
                i + 1,
                q[0].to_degrees(),
                q[1],
                q[2].to_degrees()
            );
            arm_scene(&robot, &q, &view, Some(text)).expect("in-limit pose")
        })
        .collect();
    let mut r = Renderer::new(RenderOptions::default()).expect("renderer");
    let camera = view.camera(640.0 / 480.0);
    println!("adapter: {:?}, {} samples", r.adapter(), r.samples());
    // Warm up: shader compilation and first allocations.
    let _ = r.render(&scenes[0], &camera).expect("render");

    let t = Instant::now();
    for s in &scenes {
        std::hint::black_box(r.render(s, &camera).expect("render"));
    }
    let a = FRAMES as f64 / t.elapsed().as_secs_f64();
    println!("(a) render + readback + text: {a:.0} frames/s");

    let dir = std::env::temp_dir().join(format!("rprkin-bench-{}", std::process::id()));
    let opts = SequenceOptions::new(dir.join("frames"));
    let t = Instant::now();
    r.render_sequence(&scenes, &camera, &opts, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .expect("sequence");
    let b = FRAMES as f64 / t.elapsed().as_secs_f64();
    println!("(b) end to end into PNG files: {b:.0} frames/s");

    let opts = SequenceOptions {
        gif: Some(dir.join("anim.gif")),
        ..opts
    };
    let t = Instant::now();
    r.render_sequence(&scenes, &camera, &opts, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .expect("sequence");
    let c = FRAMES as f64 / t.elapsed().as_secs_f64();
    println!("(c) end to end into PNG files and a GIF: {c:.0} frames/s");
    let _ = std::fs::remove_dir_all(&dir);
}
