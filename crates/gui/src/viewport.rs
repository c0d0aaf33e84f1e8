//! The 3-D view: `rprkin-render` draws the scene on the window's own wgpu
//! device into a texture, which a paint callback copies into egui's own
//! render pass texel for texel (no copy through the CPU), with an orbit
//! camera driven by the mouse and egui writing the labels.
//!
//! Why a callback and not `painter.image`: egui's textured-quad shader
//! (sampler, vertex colour, blending) costs a CPU adapter about 25 ns a
//! pixel, some 17 ms a frame for the view at 1280 × 720 on llvmpipe, more
//! than drawing the scene itself; a `textureLoad` into an unblended
//! pipeline costs a fraction of that (README, Benchmarks: the window).

use eframe::egui;
use eframe::egui_wgpu;
use rprkin_app::scene::{View, ViewAngles};
use rprkin_kin::nalgebra::{Point3, Vector3};
use rprkin_render::wgpu;
use rprkin_render::{Camera, RenderOptions, Scene, TextureRenderer};

/// An orbit camera: a point looked at, a distance, and the eye's azimuth and elevation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The point looked at, metres.
    pub target: Point3<f64>,
    /// Eye–target distance, metres.
    pub distance: f64,
    /// Azimuth of the eye about z from +x, radians.
    pub azimuth: f64,
    /// Elevation of the eye, radians (within ±89°).
    pub elevation: f64,
    /// Vertical field of view, radians.
    pub fov_y: f64,
}

/// Largest elevation an orbit reaches (straight down has no "up").
const MAX_ELEVATION: f64 = 89.0 * std::f64::consts::PI / 180.0;

impl Orbit {
    /// The camera that frames `view` from `angles` for an image of `aspect`.
    pub fn fit(view: &View, angles: ViewAngles, aspect: f64) -> Self {
        let v = View {
            angles,
            zoom: 1.0,
            ..*view
        };
        let cam = v.camera(aspect);
        Orbit {
            target: cam.target,
            distance: (cam.eye - cam.target).norm(),
            azimuth: angles.azimuth,
            elevation: angles.elevation,
            fov_y: cam.fov_y,
        }
    }

    /// The renderer's camera.
    pub fn camera(&self) -> Camera {
        let (ca, sa) = (self.azimuth.cos(), self.azimuth.sin());
        let (ce, se) = (self.elevation.cos(), self.elevation.sin());
        let eye = self.target + self.distance * Vector3::new(ce * ca, ce * sa, se);
        let mut cam = Camera::look_at(eye, self.target);
        cam.fov_y = self.fov_y;
        cam
    }

    /// Turns the eye by `dx`, `dy` radians (azimuth, elevation).
    pub fn rotate(&mut self, dx: f64, dy: f64) {
        self.azimuth -= dx;
        self.elevation = (self.elevation + dy).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Moves the target across the view by `dx`, `dy` (fractions of the view's height).
    pub fn pan(&mut self, dx: f64, dy: f64) {
        let cam = self.camera();
        let forward = (cam.target - cam.eye).normalize();
        let right = forward.cross(&Vector3::z()).normalize();
        let up = right.cross(&forward);
        let span = 2.0 * self.distance * (0.5 * self.fov_y).tan();
        self.target += span * (-dx * right + dy * up);
    }

    /// Moves the eye toward the target by `factor` (> 1 nearer).
    pub fn zoom(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(1e-3, 1e4);
        }
    }
}

/// The view's renderer (its texture is what the paint callback copies) and the camera.
pub struct Viewport {
    gpu: Option<TextureRenderer>,
    /// The camera.
    pub orbit: Option<Orbit>,
    /// The preset last chosen (Fit keeps it).
    pub angles: ViewAngles,
    /// Why the view cannot be drawn, if it cannot.
    pub error: Option<String>,
    /// Frames drawn into the texture so far.
    pub drawn: u64,
}

impl Default for Viewport {
    fn default() -> Self {
        Viewport {
            gpu: None,
            orbit: None,
            angles: ViewAngles::ISO,
            error: None,
            drawn: 0,
        }
    }
}

impl Viewport {
    /// The adapter drawing the view, once it draws.
    pub fn adapter(&self) -> Option<String> {
        self.gpu.as_ref().map(|r| {
            let a = r.adapter();
            format!("{} ({})", a.name, a.backend)
        })
    }

    /// Frames the view again from the chosen angles.
    pub fn fit(&mut self) {
        self.orbit = None;
    }

    /// Chooses a preset and frames the view from it.
    pub fn look(&mut self, angles: ViewAngles) {
        self.angles = angles;
        self.orbit = None;
    }

    /// Takes all the room left in `ui`: mouse input moves the camera, the
    /// scene is drawn into the texture and shown, labels written on top.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        render_state: Option<&egui_wgpu::RenderState>,
        scene: Result<Scene, String>,
        view: &View,
    ) -> egui::Response {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let px = |v: f32| ((v * ppp).round() as u32).max(1);
        let (w, h) = (px(rect.width()), px(rect.height()));
        let aspect = f64::from(w) / f64::from(h);
        let orbit = self
            .orbit
            .get_or_insert_with(|| Orbit::fit(view, self.angles, aspect));
        steer(orbit, ui, &response, rect);
        let camera = orbit.camera();
        let painter = ui.painter_at(rect);
        let scene = match scene {
            Ok(s) => s,
            Err(e) => {
                self.error = Some(e);
                self.paint_error(&painter, rect);
                return response;
            }
        };
        match self.draw(render_state, &scene, &camera, (w, h)) {
            Ok(()) => {
                self.error = None;
                painter.add(egui_wgpu::Callback::new_paint_callback(rect, Blit));
                label(&painter, rect, &scene, &camera, (w, h), ppp);
            }
            Err(e) => {
                self.error = Some(e);
                self.paint_error(&painter, rect);
            }
        }
        response
    }

    /// The background and the message, where the view cannot be drawn (the
    /// drawn view covers its rect: no fill under it, which on a CPU adapter
    /// costs as much as the view itself).
    fn paint_error(&self, painter: &egui::Painter, rect: egui::Rect) {
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(245, 246, 249));
        if let Some(e) = &self.error {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                e,
                egui::FontId::proportional(14.0),
                egui::Color32::from_rgb(170, 30, 30),
            );
        }
    }

    /// Renders `scene` into the texture (made or resized to `size`) and
    /// points the [`Blit`] at it.
    fn draw(
        &mut self,
        render_state: Option<&egui_wgpu::RenderState>,
        scene: &Scene,
        camera: &Camera,
        (w, h): (u32, u32),
    ) -> Result<(), String> {
        let rs = render_state.ok_or_else(|| {
            "no 3-D view: the window has no wgpu device (run on the wgpu backend)".to_owned()
        })?;
        if self.gpu.is_none() {
            let opts = RenderOptions {
                width: w,
                height: h,
                ..RenderOptions::default()
            };
            let renderer = TextureRenderer::new(&rs.adapter, &rs.device, &rs.queue, opts)
                .map_err(|e| e.to_string())?;
            let blit = BlitResources::new(&rs.device, rs.target_format, renderer.view());
            rs.renderer.write().callback_resources.insert(blit);
            self.gpu = Some(renderer);
        }
        let Some(renderer) = &mut self.gpu else {
            return Err("the view's renderer is missing".into());
        };
        if renderer.size() != (w, h) {
            renderer.resize(w, h).map_err(|e| e.to_string())?;
            let mut egui_renderer = rs.renderer.write();
            if let Some(blit) = egui_renderer.callback_resources.get_mut::<BlitResources>() {
                blit.bind(&rs.device, renderer.view());
            }
        }
        renderer.render(scene, camera).map_err(|e| e.to_string())?;
        self.drawn += 1;
        Ok(())
    }
}

/// The pipeline that copies the view's texture into egui's render pass, and
/// its binding of the texture (kept in egui's callback resources).
struct BlitResources {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: wgpu::BindGroup,
}

/// A triangle over the callback's viewport; each fragment loads the texel
/// under it. The texture holds sRGB-encoded bytes (`Rgba8Unorm`): written as
/// they are to egui's usual non-sRGB target, decoded first for an sRGB one.
const BLIT_WGSL: &str = r"
@group(0) @binding(0) var view_texture: texture_2d<f32>;

struct Out {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: Out;
    out.position = vec4<f32>(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y, 0.0, 1.0);
    out.uv = uv;
    return out;
}

fn texel(uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(view_texture));
    let at = vec2<i32>(clamp(uv * size, vec2<f32>(0.0), size - vec2<f32>(1.0)));
    return vec4<f32>(textureLoad(view_texture, at, 0).rgb, 1.0);
}

@fragment
fn fs_gamma(in: Out) -> @location(0) vec4<f32> {
    return texel(in.uv);
}

@fragment
fn fs_linear(in: Out) -> @location(0) vec4<f32> {
    let c = texel(in.uv).rgb;
    let lower = c / 12.92;
    let higher = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return vec4<f32>(select(higher, lower, c < vec3<f32>(0.04045)), 1.0);
}
";

impl BlitResources {
    /// The pipeline for egui's pass on `target` (one sample, no depth: eframe's
    /// defaults, which the window keeps), bound to `view`.
    fn new(device: &wgpu::Device, target: wgpu::TextureFormat, view: &wgpu::TextureView) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rprkin view blit"),
            source: wgpu::ShaderSource::Wgsl(BLIT_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rprkin view blit"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rprkin view blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("rprkin view blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some(if target.is_srgb() {
                    "fs_linear"
                } else {
                    "fs_gamma"
                }),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        let bind_group = Self::bind_group(device, &layout, view);
        BlitResources {
            pipeline,
            layout,
            bind_group,
        }
    }

    fn bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        view: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rprkin view blit"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        })
    }

    /// Binds the (resized) texture behind `view`.
    fn bind(&mut self, device: &wgpu::Device, view: &wgpu::TextureView) {
        self.bind_group = Self::bind_group(device, &self.layout, view);
    }
}

/// The paint callback that draws the view: [`BlitResources`] into the rect egui gives it.
struct Blit;

impl egui_wgpu::CallbackTrait for Blit {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(blit) = resources.get::<BlitResources>() {
            render_pass.set_pipeline(&blit.pipeline);
            render_pass.set_bind_group(0, &blit.bind_group, &[]);
            render_pass.draw(0..3, 0..1);
        }
    }
}

/// Mouse: drag to orbit, right- or middle-drag (or shift-drag) to pan, scroll or pinch to zoom.
fn steer(orbit: &mut Orbit, ui: &egui::Ui, response: &egui::Response, rect: egui::Rect) {
    let d = response.drag_delta();
    if d != egui::Vec2::ZERO {
        let pan = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || ui.input(|i| i.modifiers.shift);
        let hgt = f64::from(rect.height().max(1.0));
        if pan {
            orbit.pan(f64::from(d.x) / hgt, f64::from(d.y) / hgt);
        } else {
            orbit.rotate(f64::from(d.x) * 0.01, f64::from(d.y) * 0.01);
        }
    }
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = f64::from(zoom) * (f64::from(scroll) * 0.002).exp();
        if factor != 1.0 {
            orbit.zoom(factor);
        }
    }
}

/// The axis labels, the markers' labels and the grid spacing, in egui's text.
fn label(
    painter: &egui::Painter,
    rect: egui::Rect,
    scene: &Scene,
    camera: &Camera,
    (w, h): (u32, u32),
    ppp: f32,
) {
    let font = egui::FontId::proportional(14.0);
    let ink = egui::Color32::from_rgb(20, 20, 30);
    for (p, text) in scene.text_anchors() {
        if let Some((x, y)) = camera.project(&p, w, h) {
            let at = rect.min + egui::vec2(x as f32 / ppp, y as f32 / ppp);
            if rect.contains(at) {
                painter.text(at, egui::Align2::CENTER_CENTER, text, font.clone(), ink);
            }
        }
    }
    if let Some(footer) = &scene.footer {
        painter.text(
            rect.left_bottom() + egui::vec2(6.0, -6.0),
            egui::Align2::LEFT_BOTTOM,
            footer,
            font,
            egui::Color32::from_rgb(60, 60, 70),
        );
    }
}
