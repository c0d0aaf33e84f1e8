//! Renders one test scene to the PNG path given (default `smoke.png`) and prints the adapter.
use nalgebra::{Isometry3, Vector3};
use rprkin_render::{Camera, RenderOptions, Renderer, Scene, Solid};

fn main() -> Result<(), rprkin_render::RenderError> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "smoke.png".into());
    let mut r = Renderer::new(RenderOptions::default())?;
    println!("{:?}, {} samples", r.adapter(), r.samples());
    let turn = Isometry3::rotation(Vector3::z() * 0.6);
    let scene = Scene {
        solids: vec![
            Solid::in_frame(
                &turn,
                [0.0, 0.0, 0.75],
                [0.1, 0.1, 1.5],
                [0.2, 0.45, 0.8, 1.0],
            ),
            Solid::in_frame(
                &(turn * Isometry3::translation(1.2, 0.0, 1.5)),
                [-1.25, 0.0, 0.0],
                [2.5, 0.1, 0.1],
                [0.95, 0.55, 0.15, 1.0],
            ),
            Solid::in_frame(
                &(turn
                    * Isometry3::translation(1.2, 0.0, 1.5)
                    * Isometry3::rotation(Vector3::y() * 0.4)),
                [0.25, 0.0, 0.0],
                [0.5, 0.1, 0.1],
                [0.25, 0.7, 0.35, 1.0],
            ),
        ],
        grid: Some(Default::default()),
        axes: Some(Default::default()),
        overlay: Some(
            "frame 12/60  θA 45.0°  S_A 1.20 m  θB −10.0°  C (1.02, 1.02, 1.58) m".into(),
        ),
        ..Scene::default()
    };
    let t = std::time::Instant::now();
    let cam = match std::env::var("SMOKE_CAM").as_deref() {
        Ok("side") => Camera::look_at(
            nalgebra::Point3::new(0.5, -8.0, 1.5),
            nalgebra::Point3::new(0.5, 0.0, 1.0),
        ),
        _ => Camera::framing(
            nalgebra::Point3::new(-3.0, -3.0, 0.0),
            nalgebra::Point3::new(3.0, 3.0, 3.0),
            640.0 / 480.0,
            -0.55,
            0.45,
        ),
    };
    let img = r.render(&scene, &cam)?;
    println!("first frame {:?}", t.elapsed());
    img.save_png(&path, Default::default())?;
    Ok(())
}
