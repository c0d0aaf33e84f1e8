//! Off-screen rendering of posed solids with wgpu: lit boxes, cylinders,
//! spheres and triangle meshes, a floor grid, labelled world axes and a line
//! of text, into PNG frames and animated GIFs, with no window and no display server.
//!
//! It knows nothing of joints: give it solids (shape, pose, size, colour) and a
//! camera. It works on Mesa's CPU drivers (llvmpipe through EGL/GL, lavapipe
//! through Vulkan) and on real GPUs; `WGPU_BACKEND=vulkan|gl` picks a backend.
//! Every wgpu call lives in one private module.
//!
//! ```no_run
//! use nalgebra::{Isometry3, Point3};
//! use rprkin_render::{Camera, RenderOptions, Renderer, Scene, Solid};
//!
//! let mut renderer = Renderer::new(RenderOptions::default())?;
//! let scene = Scene {
//!     solids: vec![Solid::cuboid(Isometry3::translation(0.0, 0.0, 0.75), [0.1, 0.1, 1.5], [0.2, 0.45, 0.8, 1.0])],
//!     grid: Some(Default::default()),
//!     axes: Some(Default::default()),
//!     overlay: Some("frame 1/1".into()),
//!     ..Scene::default()
//! };
//! let camera = Camera::look_at(Point3::new(4.0, -3.0, 2.5), Point3::new(0.0, 0.0, 0.75));
//! let image = renderer.render(&scene, &camera)?;
//! image.save_png("frame.png", Default::default())?;
//! # Ok::<(), rprkin_render::RenderError>(())
//! ```
#![warn(missing_docs)]

mod error;
mod gpu;
mod image;
mod lzw;
mod memory;
mod mesh;
mod scene;
mod sequence;
mod text;
mod video;

pub use error::{RenderError, Result};
pub use gpu::AdapterSummary;
pub use image::{Image, PngCompression};
pub use scene::{Axes, Camera, Grid, Rgba, Scene, Solid, SolidShape, TriMesh};
pub use sequence::{SECOND_DEVICE_FRAMES, SequenceOptions, SequenceOutput};
pub use video::{VideoFormat, VideoOptions, check_ffmpeg};

use nalgebra::Vector3;

/// The wgpu this crate draws with (for [`TextureRenderer`]'s device and views).
pub use wgpu;

/// The font the frames' text is drawn with (DejaVu Sans Mono, bundled; its
/// licence is `crates/render/assets/DejaVu-LICENSE.txt`), for other pictures
/// that should match.
pub const FONT: &[u8] = text::FONT_TTF;

/// Largest image side accepted before asking the adapter (which may allow less), pixels.
pub const MAX_SIDE: u32 = 16_384;

/// Most pixels an image may have: 8192 × 4096 (33.5 million). With 4× MSAA
/// the colour, depth and readback targets of such an image take about 1.2 GB,
/// so larger ones are refused before anything is allocated.
pub const MAX_PIXELS: u64 = 8192 * 4096;

/// The MSAA sample counts a renderer takes ([`RenderOptions::msaa`]).
pub const MSAA_SAMPLES: [u32; 2] = [1, 4];

/// Image size, anti-aliasing and lighting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Width, pixels. Default 640.
    pub width: u32,
    /// Height, pixels. Default 480.
    pub height: u32,
    /// Samples a pixel: 4 (default) or 1. A [`Renderer`] draws 4 as a frame
    /// twice the width and height, one sample a pixel, whose 2 × 2 blocks
    /// are averaged in linear light on the CPU (frames up to 2.1 million
    /// pixels; larger ones, and a [`TextureRenderer`], take the adapter's
    /// 4× MSAA, or 1 sample where it lacks that).
    pub msaa: u32,
    /// Background, sRGB. Default a light grey.
    pub background: Rgba,
    /// Direction the light travels, world frame. Default from above, front left.
    pub light_dir: [f64; 3],
    /// Ambient fraction of the light, 0–1. Default 0.35.
    pub ambient: f32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 480,
            msaa: 4,
            background: [0.96, 0.965, 0.975, 1.0],
            light_dir: [-0.35, -0.55, -1.0],
            ambient: 0.35,
        }
    }
}

impl RenderOptions {
    fn validate(&self) -> Result<Vector3<f64>> {
        if self.width == 0 || self.height == 0 || self.width > MAX_SIDE || self.height > MAX_SIDE {
            return Err(RenderError::InvalidSize {
                width: self.width,
                height: self.height,
                max: MAX_SIDE,
            });
        }
        if u64::from(self.width) * u64::from(self.height) > MAX_PIXELS {
            return Err(RenderError::TooManyPixels {
                width: self.width,
                height: self.height,
                max_pixels: MAX_PIXELS,
            });
        }
        let bad = |what: &str, value: f64, allowed: &'static str| RenderError::InvalidScene {
            what: what.into(),
            value,
            allowed,
        };
        if !MSAA_SAMPLES.contains(&self.msaa) {
            return Err(bad("msaa", f64::from(self.msaa), "1 or 4"));
        }
        if !(0.0..=1.0).contains(&self.ambient) {
            return Err(bad("ambient", f64::from(self.ambient), "a value in [0, 1]"));
        }
        for c in self.background {
            if !(0.0..=1.0).contains(&c) {
                return Err(bad("background", f64::from(c), "values in [0, 1]"));
            }
        }
        let l = Vector3::from(self.light_dir);
        if !(l.iter().all(|v| v.is_finite()) && l.norm() > 1e-9) {
            return Err(bad("light_dir", l.norm(), "a finite, non-zero direction"));
        }
        Ok(l.normalize())
    }
}

/// An off-screen renderer for one image size.
pub struct Renderer {
    gpu: gpu::Gpu,
    /// A second device on the same adapter, drawing every other frame of a
    /// sequence (see [`SequenceOptions::devices`]); opened by the first
    /// sequence that wants it and kept.
    second: Option<gpu::Gpu>,
    opts: RenderOptions,
    light: Vector3<f64>,
    scratch: Vec<u8>,
}

impl Renderer {
    /// Opens a GPU adapter (honouring `WGPU_BACKEND`) and prepares targets for the given size.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] with the backends tried and the remedy;
    /// [`RenderError::InvalidSize`] for a zero or too large size;
    /// [`RenderError::InvalidScene`] for bad options;
    /// [`RenderError::OutOfMemory`] when the machine (or `ulimit -v`, or the
    /// cgroup) has less memory left than the targets need; [`RenderError::Device`].
    pub fn new(opts: RenderOptions) -> Result<Self> {
        let light = opts.validate()?;
        let needed = memory::renderer_bytes(opts.width, opts.height, opts.msaa);
        if let Some(available) = memory::available_bytes()
            && needed > available
        {
            return Err(RenderError::OutOfMemory {
                width: opts.width,
                height: opts.height,
                needed,
                available,
            });
        }
        let gpu = gpu::Gpu::new(opts.width, opts.height, opts.msaa)?;
        // The device and its targets are made (the driver's libraries and
        // threads take address space the first estimate could not see): the
        // frames still to be allocated on the CPU must fit what is left.
        let working = memory::working_bytes(opts.width, opts.height);
        if let Some(available) = memory::available_bytes()
            && working > available
        {
            return Err(RenderError::OutOfMemory {
                width: opts.width,
                height: opts.height,
                needed: working,
                available,
            });
        }
        Ok(Renderer {
            gpu,
            second: None,
            opts,
            light,
            scratch: Vec::new(),
        })
    }

    /// The adapter and driver in use.
    pub fn adapter(&self) -> &AdapterSummary {
        self.gpu.summary()
    }

    /// Samples a pixel in use (4, or 1 where the adapter can take neither
    /// the supersampled frame nor 4× MSAA).
    pub fn samples(&self) -> u32 {
        self.gpu.samples()
    }

    /// Devices open for drawing: 1, or 2 once a sequence has opened a second
    /// ([`SequenceOptions::devices`]).
    pub fn devices(&self) -> usize {
        1 + usize::from(self.second.is_some())
    }

    /// The options this renderer was made with.
    pub fn options(&self) -> &RenderOptions {
        &self.opts
    }

    /// Renders one frame, text included.
    ///
    /// # Errors
    /// [`RenderError::InvalidScene`] for NaN poses, non-positive sizes, bad
    /// colours or a bad camera; [`RenderError::Device`].
    pub fn render(&mut self, scene: &Scene, camera: &Camera) -> Result<Image> {
        let mut img = self.render_raw(scene, camera)?;
        annotate(&mut img, scene, camera);
        Ok(img)
    }

    /// Renders the 3-D part of a frame (no text).
    fn render_raw(&mut self, scene: &Scene, camera: &Camera) -> Result<Image> {
        let frame = self.submit_raw(scene, camera)?;
        self.read_raw(frame)
    }

    /// Checks `scene` and `camera`, then draws the 3-D part of a frame and
    /// submits it; [`read_raw`](Renderer::read_raw) waits for it. The frame
    /// before may still be drawing (at most [`gpu::READBACK_SLOTS`] in flight).
    fn submit_raw(&mut self, scene: &Scene, camera: &Camera) -> Result<Submitted> {
        self.submit_raw_on(false, scene, camera)
    }

    /// As [`submit_raw`](Renderer::submit_raw), on the second device when
    /// `second` and one is open.
    fn submit_raw_on(&mut self, second: bool, scene: &Scene, camera: &Camera) -> Result<Submitted> {
        let (w, h) = (self.opts.width, self.opts.height);
        let frame = Frame::new(&self.opts, &self.light, scene, camera, (w, h), false)?;
        let (gpu, on_second) = match (&mut self.second, second) {
            (Some(gpu), true) => (gpu, true),
            _ => (&mut self.gpu, false),
        };
        let frame = frame.submit(gpu)?;
        Ok(Submitted { frame, on_second })
    }

    /// Waits for a frame from [`submit_raw`](Renderer::submit_raw) and reads it back.
    fn read_raw(&mut self, submitted: Submitted) -> Result<Image> {
        let gpu = match (&self.second, submitted.on_second) {
            (Some(gpu), true) => gpu,
            _ => &self.gpu,
        };
        gpu.read(submitted.frame, &mut self.scratch)?;
        Ok(Image {
            width: self.opts.width,
            height: self.opts.height,
            rgba: std::mem::take(&mut self.scratch),
        })
    }
}

/// Draws a small scene of the kinds every frame has (a built-in solid, the
/// grid and axes' lines) on `gpu` and waits for it, so that the driver
/// builds its shader variants for them now: lavapipe builds them at a
/// device's first draw (on the 2.0 GHz Xeon a device's first frame took
/// 97–117 ms, the next ones about 10, with Mesa's shader cache warm). A
/// second device does this on its own thread while the first draws the GIF
/// palette's frames, not in the sequence's first frames. What it drew is
/// not read back.
pub(crate) fn warm_up(
    gpu: &mut gpu::Gpu,
    opts: &RenderOptions,
    light: &Vector3<f64>,
) -> Result<()> {
    let scene = Scene {
        solids: vec![Solid::in_frame(
            &nalgebra::Isometry3::identity(),
            [0.0, 0.0, 0.5],
            [0.5, 0.5, 1.0],
            [0.6, 0.6, 0.6, 1.0],
        )],
        grid: Some(Grid::default()),
        axes: Some(Axes::default()),
        ..Scene::default()
    };
    let (w, h) = (opts.width, opts.height);
    let camera = Camera::framing(
        nalgebra::Point3::new(-1.0, -1.0, 0.0),
        nalgebra::Point3::new(1.0, 1.0, 1.0),
        f64::from(w) / f64::from(h),
        -0.55,
        0.45,
    );
    let frame = Frame::new(opts, light, &scene, &camera, (w, h), false)?;
    let drawn = frame.submit(gpu)?;
    gpu.wait(drawn)
}

/// A frame submitted to one of a renderer's devices, not read back yet.
#[must_use = "a submitted frame is read with `Renderer::read_raw`"]
struct Submitted {
    frame: gpu::InFlight,
    on_second: bool,
}

/// What one frame uploads: uniforms, instance batches, line vertices and the clear colour.
struct Frame<'a> {
    globals: gpu::Globals,
    batches: mesh::Batches<'a>,
    lines: Vec<mesh::LineVertex>,
    background: [f64; 4],
}

impl<'a> Frame<'a> {
    /// Checks the scene and camera and prepares the frame for an image of
    /// `(w, h)` pixels; `encode`: a unorm target, whose shaders write sRGB-encoded
    /// colour (so the clear colour is given encoded too).
    fn new(
        opts: &RenderOptions,
        light: &Vector3<f64>,
        scene: &'a Scene,
        camera: &Camera,
        (w, h): (u32, u32),
        encode: bool,
    ) -> Result<Self> {
        scene.validate()?;
        camera.validate()?;
        let vp = camera.view_proj(f64::from(w) / f64::from(h));
        let mut view_proj = [[0.0f32; 4]; 4];
        for (c, col) in view_proj.iter_mut().enumerate() {
            for (r, v) in col.iter_mut().enumerate() {
                *v = vp[(r, c)] as f32;
            }
        }
        let globals = gpu::Globals {
            view_proj,
            light_dir: [light.x as f32, light.y as f32, light.z as f32, 0.0],
            ambient: [opts.ambient, 0.0, 0.0, 0.0],
        };
        let lines = scene
            .grid
            .as_ref()
            .map(mesh::grid_lines)
            .unwrap_or_default();
        let bg = opts.background;
        // The clear colour is written as given: linear for an sRGB target, encoded for a unorm one.
        let channel = |c: f32| f64::from(if encode { c } else { mesh::srgb_to_linear(c) });
        let background = [
            channel(bg[0]),
            channel(bg[1]),
            channel(bg[2]),
            f64::from(bg[3]),
        ];
        Ok(Frame {
            globals,
            batches: mesh::batches(scene, &mesh::Footprint::new(camera, h)),
            lines,
            background,
        })
    }

    /// Draws the frame on `gpu` and copies it into a readback slot
    /// ([`gpu::Gpu::submit`]).
    fn submit(&self, gpu: &mut gpu::Gpu) -> Result<gpu::InFlight> {
        gpu.submit(&self.globals, &self.batches, &self.lines, self.background)
    }
}

/// Renders scenes into a texture on a device someone else opened — a
/// window's — for them to show: nothing is read back to the CPU.
///
/// The texture is [`TextureRenderer::view`], `Rgba8Unorm` holding
/// sRGB-encoded pixels (what `egui_wgpu::Renderer::register_native_texture`
/// takes; the shaders encode, so it works on GL too). Anti-aliased edges are
/// resolved in encoded space, so they differ slightly from a PNG frame's. Text is not drawn: [`Scene::text_anchors`] gives the labels and
/// their points for the caller to write with its own fonts.
pub struct TextureRenderer {
    gpu: gpu::Gpu,
    opts: RenderOptions,
    light: Vector3<f64>,
}

impl TextureRenderer {
    /// Pipelines and a `width` × `height` target (from `opts`) on `device`.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for a zero or too large size;
    /// [`RenderError::InvalidScene`] for bad options.
    pub fn new(
        adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        opts: RenderOptions,
    ) -> Result<Self> {
        let light = opts.validate()?;
        let gpu = gpu::Gpu::on_device(
            adapter,
            device.clone(),
            queue.clone(),
            (opts.width, opts.height),
            opts.msaa,
        )?;
        Ok(TextureRenderer { gpu, opts, light })
    }

    /// Renders `scene` (no text) into the texture and submits the work to the queue.
    ///
    /// # Errors
    /// [`RenderError::InvalidScene`] for NaN poses, non-positive sizes, bad
    /// colours or a bad camera.
    pub fn render(&mut self, scene: &Scene, camera: &Camera) -> Result<()> {
        let size = (self.opts.width, self.opts.height);
        let encode = self.gpu.encodes_in_shader();
        let frame = Frame::new(&self.opts, &self.light, scene, camera, size, encode)?;
        self.gpu.render_to_texture(
            &frame.globals,
            &frame.batches,
            &frame.lines,
            frame.background,
        );
        Ok(())
    }

    /// New targets for `width` × `height`; the old view is then stale and
    /// whoever shows it must take [`TextureRenderer::view`] again.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for a zero or too large size.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(RenderError::InvalidSize {
                width,
                height,
                max: MAX_SIDE,
            });
        }
        self.gpu.resize(width, height)?;
        self.opts.width = width;
        self.opts.height = height;
        Ok(())
    }

    /// The texture's size, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.opts.width, self.opts.height)
    }

    /// The rendered image: `Rgba8Unorm`, sRGB-encoded pixels.
    pub fn view(&self) -> &wgpu::TextureView {
        self.gpu.shown_view()
    }

    /// The adapter and driver in use.
    pub fn adapter(&self) -> &AdapterSummary {
        self.gpu.summary()
    }

    /// MSAA samples in use.
    pub fn samples(&self) -> u32 {
        self.gpu.samples()
    }
}

/// `line` split at its double spaces into lines no wider than `max` (a
/// piece wider than `max` on its own stays whole).
fn wrap(text: &text::Text, line: &str, px: f32, max: f32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for piece in line.split("  ").filter(|p| !p.is_empty()) {
        match lines.last_mut() {
            Some(last) if text.width(&format!("{last}  {piece}"), px) <= max => {
                last.push_str("  ");
                last.push_str(piece);
            }
            _ => lines.push(piece.to_owned()),
        }
    }
    lines
}

/// Draws the labels, the axis labels, the overlay lines and the footer onto a rendered frame.
fn annotate(img: &mut Image, scene: &Scene, camera: &Camera) {
    let Some(text) = text::Text::shared() else {
        return;
    };
    let px = text::size_for_width(img.width);
    let centred = |img: &mut Image, p: &nalgebra::Point3<f64>, s: &str| {
        if let Some((x, y)) = camera.project(p, img.width, img.height) {
            let w = text.width(s, px);
            let h = text.line_height(px);
            text.draw(
                img,
                x as f32 - 0.5 * w,
                y as f32 - 0.5 * h,
                s,
                px,
                [20, 20, 30],
            );
        }
    };
    if let Some(axes) = &scene.axes {
        for (label, p) in mesh::axis_label_points(axes) {
            centred(img, &p, &label.to_string());
        }
    }
    for (p, s) in &scene.labels {
        centred(img, p, s);
    }
    let pad = (0.4 * px).round();
    let h = text.line_height(px);
    if let Some(line) = &scene.overlay {
        let lines = wrap(text, line, px, img.width as f32 - 8.0 - 2.0 * pad);
        let w = lines.iter().map(|l| text.width(l, px)).fold(0.0, f32::max);
        img.fill_rect(
            4,
            4,
            (w + 2.0 * pad) as i64,
            (h * lines.len() as f32 + pad) as i64,
            [255, 255, 255],
            200,
        );
        for (k, l) in lines.iter().enumerate() {
            text.draw(
                img,
                4.0 + pad,
                4.0 + 0.5 * pad + h * k as f32,
                l,
                px,
                [15, 15, 25],
            );
        }
    }
    if let Some(footer) = &scene.footer {
        let y = img.height as f32 - 4.0 - h - 0.5 * pad;
        text.draw(img, 4.0 + pad, y, footer, px, [60, 60, 70]);
    }
}

/// A fixed pseudo-random byte sequence for tests: the top bits of Knuth's
/// MMIX linear congruential generator from `seed`.
#[cfg(test)]
pub(crate) fn test_bytes(seed: u64) -> impl FnMut() -> u8 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as u8
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // tests fail loudly

    use super::*;
    use nalgebra::{Isometry3, Point3};

    /// A box seen from in front, at `x` metres across.
    fn one_box(x: f64) -> (Scene, Camera) {
        let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
        let scene = Scene {
            solids: vec![Solid::cuboid(
                Isometry3::translation(x, 0.0, 0.0),
                [2.0, 1.0, 2.0],
                [0.8, 0.3, 0.1, 1.0],
            )],
            ..Scene::default()
        };
        (scene, cam)
    }

    /// How many pixels differ between two frames of the same size.
    fn differing(a: &Image, b: &Image) -> usize {
        a.rgba
            .chunks_exact(4)
            .zip(b.rgba.chunks_exact(4))
            .filter(|(p, q)| p != q)
            .count()
    }

    /// A 96 × 64 renderer, and whether its frames start from cleared
    /// copies (on a CPU adapter through Vulkan).
    fn small() -> (Renderer, bool) {
        let r = Renderer::new(RenderOptions {
            width: 96,
            height: 64,
            ..RenderOptions::default()
        })
        .unwrap();
        let a = r.adapter();
        let copies = a.device_type == "Cpu" && a.backend == "Vulkan";
        assert_eq!(r.gpu.starts_from_blank(), copies, "{a:?}");
        (r, copies)
    }

    #[test]
    fn frames_started_from_cleared_copies_are_the_frames_a_clear_gives() {
        let (mut r, copies) = small();
        let (here, cam) = one_box(-1.0);
        let (there, _) = one_box(1.5);
        let first = r.render_raw(&here, &cam).unwrap();
        let other = r.render_raw(&there, &cam).unwrap();
        assert!(differing(&first, &other) > 100);
        // Nothing of the frame before is left in the targets.
        assert_eq!(differing(&r.render_raw(&here, &cam).unwrap(), &first), 0);
        r.gpu.set_clear_by_copy(false).unwrap();
        assert!(!r.gpu.starts_from_blank());
        assert_eq!(differing(&r.render_raw(&here, &cam).unwrap(), &first), 0);
        // A new background is cleared into the copies before it is used.
        r.gpu.set_clear_by_copy(copies).unwrap();
        r.render_raw(&there, &cam).unwrap();
        r.opts.background = [0.2, 0.3, 0.4, 1.0];
        let dark = r.render_raw(&here, &cam).unwrap();
        assert!(differing(&dark, &first) > 1000);
        r.gpu.set_clear_by_copy(false).unwrap();
        assert_eq!(differing(&r.render_raw(&here, &cam).unwrap(), &dark), 0);
    }

    #[test]
    fn lines_drawn_on_the_copies_for_a_still_camera_give_the_frames_drawn_in_full() {
        let (mut r, copies) = small();
        let (mut here, _) = one_box(-1.0);
        here.grid = Some(Grid::default());
        let (mut there, _) = one_box(1.5);
        there.grid = Some(Grid::default());
        let bare = one_box(-1.0).0;
        let cam = Camera::look_at(Point3::new(4.0, -8.0, 3.0), Point3::origin());
        let moved = Camera::look_at(Point3::new(-4.0, -8.0, 3.0), Point3::origin());
        let dark = [0.2, 0.3, 0.4, 1.0];
        let light = RenderOptions::default().background;
        // (scene, camera, background, lines on the copies after it): the
        // camera still, moved, back and still, no grid, another background.
        let steps = [
            (&here, &cam, light, false),
            (&there, &cam, light, true),
            (&here, &cam, light, true),
            (&there, &moved, light, false),
            (&here, &cam, light, false),
            (&here, &moved, light, false),
            (&there, &moved, light, true),
            (&bare, &moved, light, false),
            (&bare, &moved, light, false),
            (&here, &moved, dark, false),
            (&there, &moved, dark, true),
            (&here, &moved, light, true),
            (&here, &moved, light, true),
        ];
        let mut frames = Vec::new();
        for (i, (scene, camera, background, lines)) in steps.iter().enumerate() {
            r.opts.background = *background;
            frames.push(r.render_raw(scene, camera).unwrap());
            assert_eq!(r.gpu.blank_holds_lines(), copies && *lines, "step {i}");
        }
        // The grid shows, and the box moves over it.
        assert!(differing(&frames[7], &frames[5]) > 200);
        assert!(differing(&frames[0], &frames[1]) > 100);
        r.gpu.set_clear_by_copy(false).unwrap();
        for (i, (scene, camera, background, _)) in steps.iter().enumerate() {
            r.opts.background = *background;
            let full = r.render_raw(scene, camera).unwrap();
            assert_eq!(differing(&full, &frames[i]), 0, "step {i}");
        }
    }
}
