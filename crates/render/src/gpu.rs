//! Every wgpu call of the crate: device set-up, pipelines, one frame's render and readback.

use std::sync::mpsc;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt as _;

use crate::error::{RenderError, Result};
use std::sync::Arc;

use crate::mesh::{Batches, Geometry, Instance, LineVertex, Vertex, builtins, mesh_vertices};
use crate::scene::TriMesh;

/// The colour format of frames read back: sRGB, so the bytes are PNG-ready.
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The colour format of a texture shown by a window (egui samples
/// `Rgba8Unorm` holding sRGB-encoded bytes): the shaders encode themselves
/// (the shader's `encode_srgb` override), since re-viewing an sRGB texture as unorm
/// needs view formats, which GL lacks.
const SHOWN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

const SHADER: &str = r#"
struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: direction the light travels (world, unit); w unused.
    light_dir: vec4<f32>,
    // x: ambient fraction; y, z: a target pixel's width and height in
    // normalised device coordinates (2 / width, 2 / height); w: the width of
    // the wide lines in target pixels.
    ambient: vec4<f32>,
};
@group(0) @binding(0) var<uniform> g: Globals;

// True when the target is unorm and the shaders write sRGB-encoded colour
// (a window's texture). A pipeline constant, not a uniform, so that the
// driver drops the encoding from the pipelines that do not need it: on
// llvmpipe its `pow` was most of the shaders' compile time.
override encode_srgb: bool = false;

// 0-1 linear to 0-1 sRGB where the target does not encode.
fn out_color(c: vec4<f32>) -> vec4<f32> {
    if (!encode_srgb) {
        return c;
    }
    let lo = c.rgb * 12.92;
    let hi = 1.055 * pow(c.rgb, vec3<f32>(1.0 / 2.4)) - 0.055;
    return vec4<f32>(select(hi, lo, c.rgb <= vec3<f32>(0.0031308)), c.a);
}

struct BoxOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) lit: f32,
};

@vertex
fn vs_box(
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
    @location(7) lit: f32,
) -> BoxOut {
    let model = mat4x4<f32>(m0, m1, m2, m3);
    var out: BoxOut;
    out.clip = g.view_proj * model * vec4<f32>(pos, 1.0);
    // model = pose · diag(scale): normals transform by pose · diag(1/scale), which is
    // model · diag(1/scale²), the squared scales being the columns' squared lengths.
    let s2 = vec3<f32>(dot(m0.xyz, m0.xyz), dot(m1.xyz, m1.xyz), dot(m2.xyz, m2.xyz));
    out.normal = normalize((model * vec4<f32>(normal / s2, 0.0)).xyz);
    out.color = color;
    out.lit = lit;
    return out;
}

@fragment
fn fs_box(in: BoxOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Two-sided: a back face seen (an open or inside-out mesh) is lit as its front.
    let n = select(-normalize(in.normal), normalize(in.normal), front);
    let diffuse = max(dot(n, -g.light_dir.xyz), 0.0);
    let shade = g.ambient.x + (1.0 - g.ambient.x) * diffuse;
    let k = mix(1.0, shade, in.lit);
    return out_color(vec4<f32>(in.color.rgb * k, 1.0));
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(@location(0) pos: vec3<f32>, @location(1) color: vec4<f32>) -> LineOut {
    var out: LineOut;
    out.clip = g.view_proj * vec4<f32>(pos, 1.0);
    out.color = color;
    return out;
}

// A line segment as a quad `g.ambient.w` target pixels wide (two triangles,
// vertices 0-5 of an instance holding the segment's two ends), for frames
// drawn at twice the size with one sample a pixel: a 1-pixel line there
// would be half as wide as in the frame. The segment is first cut where it
// crosses the near plane (clip z = 0), as the rasteriser clips a line.
@vertex
fn vs_wide_line(
    @builtin(vertex_index) i: u32,
    @location(0) p0: vec3<f32>,
    @location(1) c0: vec4<f32>,
    @location(2) p1: vec3<f32>,
    @location(3) c1: vec4<f32>,
) -> LineOut {
    var a = g.view_proj * vec4<f32>(p0, 1.0);
    var b = g.view_proj * vec4<f32>(p1, 1.0);
    if (a.z < 0.0 && b.z >= 0.0) {
        a = mix(a, b, a.z / (a.z - b.z));
    } else if (b.z < 0.0 && a.z >= 0.0) {
        b = mix(b, a, b.z / (b.z - a.z));
    }
    // Corners (end, side): (0, -), (0, +), (1, -); (1, -), (0, +), (1, +).
    let far_end = i == 2u || i == 3u || i == 5u;
    let side = select(-1.0, 1.0, i == 1u || i == 4u || i == 5u);
    let px = g.ambient.yz;
    // The segment's direction in pixels, and its normal.
    let d = (b.xy / b.w - a.xy / a.w) / px;
    let len = length(d);
    var n = vec2<f32>(0.0, 1.0);
    if (len > 0.0) {
        n = vec2<f32>(-d.y, d.x) / len;
    }
    let offset = n * side * 0.5 * g.ambient.w * px;
    let c = select(a, b, far_end);
    var out: LineOut;
    out.clip = vec4<f32>(c.xy + offset * c.w, c.z, c.w);
    out.color = select(c0, c1, far_end);
    // Both ends behind the near plane: a degenerate quad, nothing drawn.
    if (a.z < 0.0 && b.z < 0.0) {
        out.clip = vec4<f32>(0.0, 0.0, -1.0, 1.0);
    }
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return out_color(in.color);
}
"#;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct Globals {
    pub view_proj: [[f32; 4]; 4],
    pub light_dir: [f32; 4],
    pub ambient: [f32; 4],
}

/// Which adapter and driver rendered: recorded next to golden images.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// Adapter name (for example `llvmpipe (LLVM 15.0.6, 256 bits)`).
    pub name: String,
    /// Backend (`Vulkan`, `Gl`, …).
    pub backend: String,
    /// Driver name and version, as the driver reports them.
    pub driver: String,
    /// Device type (`Cpu`, `DiscreteGpu`, …).
    pub device_type: String,
}

/// Bytes per row of a readback buffer: `width × 4` rounded up to wgpu's copy alignment.
pub(crate) fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// How a renderer reading its frames back anti-aliases them (a shown
/// texture always takes the driver's MSAA).
///
/// At 4 samples a pixel it draws the frame at twice the width and height
/// with one sample a pixel and averages each 2 × 2 block on the CPU
/// ([`downsample`]), in linear light, as an sRGB MSAA resolve does. On
/// llvmpipe that is cheaper than 4× MSAA: its resolve, clears and
/// per-sample work at 4 samples cost more than shading four times as many
/// pixels with one sample each (measured: `docs/benchmarks-history.md`, fourth
/// session).
/// The samples sit on an ordered 2 × 2 grid rather than MSAA's rotated one.
pub(crate) const SUPERSAMPLE: u32 = 2;

/// The largest frame, in pixels, drawn supersampled (1920 × 1080 and
/// below): beyond it 4× MSAA, whose targets take less memory (22 frames'
/// worth against 35 with the cleared copies a CPU adapter starts from,
/// [`crate::memory::renderer_bytes`]; at 2048 × 2048 the
/// larger frame did not fit a 1.5 GB `ulimit -v` on lavapipe, where MSAA did).
const SUPERSAMPLED_PIXELS: u64 = 1 << 21;

/// Whether a renderer reading its frames back draws `samples` a pixel as a
/// supersampled frame (where the adapter's largest texture also takes it).
pub(crate) fn supersamples(width: u32, height: u32, samples: u32) -> bool {
    samples == SUPERSAMPLE * SUPERSAMPLE
        && u64::from(width) * u64::from(height) <= SUPERSAMPLED_PIXELS
}

/// Buckets of [`SrgbTables::first`] over the linear range 0–1: narrower than
/// the closest two of [`SrgbTables::upper`]'s boundaries (their gap is
/// smallest at black, 1 / (255 · 12.92) ≈ 3.0e-4 against 1 / 4096 ≈ 2.4e-4),
/// so no bucket holds two.
const ENCODE_BUCKETS: usize = 4096;

/// What [`downsample`] looks up: each sRGB byte's linear value, and the
/// linear value at which the encoding reaches each byte's upper half.
struct SrgbTables {
    decode: [f32; 256],
    /// `upper[v]`: the linear value whose encoding is `v + 0.5` (of 255):
    /// a mean `m` encodes, rounded to nearest, to the count of `upper` ≤ `m`.
    upper: [f32; 255],
    /// `first[k]`: the count of `upper` ≤ `k / ENCODE_BUCKETS`, where
    /// [`SrgbTables::encode`] starts counting.
    first: [u8; ENCODE_BUCKETS + 1],
}

impl SrgbTables {
    /// The sRGB byte of linear value `m` (0–1), rounded to nearest: the count
    /// of `upper` ≤ `m`, found from `m`'s bucket. `m · ENCODE_BUCKETS` is
    /// exact in `f32` (a power of two), so the bucket's start `k / 4096` is
    /// ≤ `m`, and at most one boundary lies between the two (the bucket is
    /// narrower than any gap): it is the one after the bucket start's count.
    fn encode(&self, m: f32) -> u8 {
        let k = ((m * ENCODE_BUCKETS as f32) as usize).min(ENCODE_BUCKETS);
        let first = self.first[k];
        let above = self.upper.get(usize::from(first)).is_some_and(|&u| u <= m);
        first + u8::from(above)
    }
}

fn srgb_tables() -> &'static SrgbTables {
    static TABLES: std::sync::OnceLock<SrgbTables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let mut decode = [0f32; 256];
        for (v, d) in decode.iter_mut().enumerate() {
            *d = crate::mesh::srgb_to_linear(v as f32 / 255.0);
        }
        let mut upper = [0f32; 255];
        for (v, u) in upper.iter_mut().enumerate() {
            *u = crate::mesh::srgb_to_linear((v as f32 + 0.5) / 255.0);
        }
        let mut first = [0u8; ENCODE_BUCKETS + 1];
        for (k, f) in first.iter_mut().enumerate() {
            let start = k as f32 / ENCODE_BUCKETS as f32;
            *f = upper.partition_point(|&u| u <= start) as u8;
        }
        SrgbTables {
            decode,
            upper,
            first,
        }
    })
}

/// Averages each 2 × 2 block of padded sRGB RGBA rows (`2·width` × `2·height`)
/// into tight sRGB RGBA rows of `width` × `height`: a block of four equal
/// pixels keeps its bytes; another is averaged in linear light and encoded
/// again, rounded to nearest (alpha, linear, averaged as it is).
pub(crate) fn downsample(padded: &[u8], width: u32, height: u32, out: &mut Vec<u8>) {
    let t = srgb_tables();
    let w = width as usize;
    let stride = padded_bytes_per_row(width * SUPERSAMPLE) as usize;
    out.clear();
    out.resize(w * height as usize * 4, 0);
    for (r, dst) in out.chunks_exact_mut(w * 4).enumerate() {
        // Two pixels side by side, as one word: a block is two equal words of two equal pixels.
        let (top, _) = padded[2 * r * stride..][..w * 8].as_chunks::<8>();
        let (bottom, _) = padded[(2 * r + 1) * stride..][..w * 8].as_chunks::<8>();
        let (dst, _) = dst.as_chunks_mut::<4>();
        for ((d, a), b) in dst.iter_mut().zip(top).zip(bottom) {
            let (upper_pair, lower_pair) = (u64::from_le_bytes(*a), u64::from_le_bytes(*b));
            if upper_pair == lower_pair && upper_pair as u32 == (upper_pair >> 32) as u32 {
                *d = (upper_pair as u32).to_le_bytes();
                continue;
            }
            let bytes = [&a[..4], &a[4..], &b[..4], &b[4..]];
            for c in 0..3 {
                let sum: f32 = bytes.iter().map(|p| t.decode[usize::from(p[c])]).sum();
                d[c] = t.encode(sum * 0.25);
            }
            let alpha: u32 = bytes.iter().map(|p| u32::from(p[3])).sum();
            d[3] = ((alpha + 2) / 4) as u8;
        }
    }
}

/// Copies the image rows out of a padded readback into a tight RGBA buffer.
pub(crate) fn unpad_rows(padded: &[u8], width: u32, height: u32, out: &mut Vec<u8>) {
    let row = (width * 4) as usize;
    let stride = padded_bytes_per_row(width) as usize;
    out.clear();
    out.reserve(row * height as usize);
    for r in 0..height as usize {
        out.extend_from_slice(&padded[r * stride..r * stride + row]);
    }
}

/// The device, its pipelines and the render targets of one image size.
pub(crate) struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    summary: AdapterSummary,
    /// The frames' size (the targets are [`Gpu::scale`] times it).
    width: u32,
    height: u32,
    /// The targets' samples a pixel.
    samples: u32,
    /// [`SUPERSAMPLE`] where frames are drawn larger and averaged on the CPU, else 1.
    scale: u32,
    msaa_view: Option<wgpu::TextureView>,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
    /// Whether frames start from a [`Blank`] copy rather than a clear (see [`clears_by_copy`]).
    clear_by_copy: bool,
    /// Whether the adapter is a CPU one through Vulkan (lavapipe): what
    /// [`clears_by_copy`] decided when the device was opened.
    cpu_vulkan: bool,
    /// Frames submitted for reading back (for tests: which device drew).
    #[cfg(test)]
    pub(crate) submitted: usize,
    /// The cleared targets each frame is copied from, where it does.
    blank: Option<Blank>,
    /// [`COLOR_FORMAT`] for frames read back, [`SHOWN_FORMAT`] for a shown texture.
    color_format: wgpu::TextureFormat,
    /// Where frames are copied to be read back, [`READBACK_SLOTS`] of them
    /// taken in turn (none for a renderer that only shows its texture).
    readback: Vec<wgpu::Buffer>,
    /// The slot the next frame read back is copied to.
    next_slot: usize,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Lit solids, both faces drawn (mesh files).
    box_pipeline: wgpu::RenderPipeline,
    /// Lit solids, back faces culled (the built-in shapes: closed, convex and
    /// wound outwards, so what is culled was hidden behind their front faces).
    culled_box_pipeline: wgpu::RenderPipeline,
    /// The lines: the driver's 1-pixel lines, or quads [`SUPERSAMPLE`]
    /// target pixels wide (`vs_wide_line`) where frames are supersampled.
    line_pipeline: wgpu::RenderPipeline,
    /// The unit cube, cylinder and sphere (see `mesh::Geometry::Builtin`).
    builtin: Vec<(wgpu::Buffer, u32)>,
    /// Scene meshes uploaded so far, each kept alive by its `Arc`.
    meshes: Vec<(Arc<TriMesh>, wgpu::Buffer, u32)>,
    instances: wgpu::Buffer,
    lines: wgpu::Buffer,
}

/// A vertex buffer (writable from the queue) for `count` items of `T`.
fn vertex_buffer<T>(device: &wgpu::Device, label: &str, count: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: (count * std::mem::size_of::<T>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A vertex buffer holding `vertices` (a solid's triangle list).
fn geometry_buffer(device: &wgpu::Device, label: &str, vertices: &[Vertex]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(vertices),
        usage: wgpu::BufferUsages::VERTEX,
    })
}

/// Meshes kept uploaded before the least recently added ones are dropped.
const MESH_CACHE: usize = 512;

/// Items of `T` that `buffer` holds.
fn capacity<T>(buffer: &wgpu::Buffer) -> usize {
    buffer.size() as usize / std::mem::size_of::<T>()
}

fn remedy() -> &'static str {
    "install Mesa's software drivers (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libegl-mesa0 libgl1-mesa-dri`), or pick a backend with WGPU_BACKEND=vulkan|gl"
}

/// What one render pipeline differs in: its shader entry points, vertex buffers and primitives.
struct PipelineSpec<'a> {
    label: &'static str,
    vertex_entry: &'static str,
    fragment_entry: &'static str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    primitive: wgpu::PrimitiveState,
}

/// What every pipeline shares: the shader, layout, depth test, MSAA and colour target.
struct PipelineBase<'a> {
    device: &'a wgpu::Device,
    shader: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    samples: u32,
    color_format: wgpu::TextureFormat,
}

impl PipelineBase<'_> {
    /// The shader's `encode_srgb` for this colour format.
    fn compilation(&self) -> wgpu::PipelineCompilationOptions<'static> {
        const ENCODE: [(&str, f64); 1] = [("encode_srgb", 1.0)];
        const KEEP: [(&str, f64); 1] = [("encode_srgb", 0.0)];
        wgpu::PipelineCompilationOptions {
            constants: if self.color_format == SHOWN_FORMAT {
                &ENCODE
            } else {
                &KEEP
            },
            ..Default::default()
        }
    }

    fn build(&self, spec: &PipelineSpec<'_>) -> wgpu::RenderPipeline {
        let target = [Some(wgpu::ColorTargetState {
            format: self.color_format,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(spec.label),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.shader,
                    entry_point: Some(spec.vertex_entry),
                    compilation_options: self.compilation(),
                    buffers: spec.buffers,
                },
                primitive: spec.primitive,
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: self.samples,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.shader,
                    entry_point: Some(spec.fragment_entry),
                    compilation_options: self.compilation(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
    }
}

/// Readback buffers of a renderer that reads its frames back: one frame is
/// drawn while the one before it is read (see [`Gpu::submit`]).
pub(crate) const READBACK_SLOTS: usize = 2;

/// A frame submitted and copied into a readback slot, not read yet.
#[must_use = "a submitted frame is read with `Gpu::read`"]
pub(crate) struct InFlight {
    slot: usize,
    submission: wgpu::SubmissionIndex,
}

/// The render targets of one image size: MSAA colour (when multisampled), resolved colour, depth, readback.
struct Targets {
    msaa_view: Option<wgpu::TextureView>,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
    readback: Vec<wgpu::Buffer>,
    blank: Option<Blank>,
}

/// A cleared colour and depth target of the frame's size, copied into the
/// targets at the start of each frame instead of clearing them (see
/// [`clears_by_copy`]), and the background it was cleared to (none yet).
///
/// Where two frames in a row draw the same lines with the same uniforms (a
/// camera that stays where it is, as through a whole sequence), the lines
/// are drawn into the blank too, and the frames after it draw only their
/// solids: on lavapipe the grid's 26 long thin quads cost about as much as
/// the copy (on the 2.0 GHz Xeon 9.9–10.7 ms a frame with them, 7.4–7.8
/// without; `docs/benchmarks-history.md`, twelfth session). The frame is
/// the same, bit for bit: the lines are drawn first either way, onto the
/// same cleared targets, and a copy keeps every bit of colour and depth.
struct Blank {
    colour: wgpu::Texture,
    depth: wgpu::Texture,
    holds: Option<[f64; 4]>,
    /// The lines drawn on the blank: [`lines_key`] of them (empty: none).
    lines: Vec<u8>,
    /// [`lines_key`] of the frame before's lines.
    before: Vec<u8>,
}

/// What decides a frame's lines: its uniforms and its line vertices, as
/// bytes (empty for no lines). Two frames with the same key draw the same lines.
fn lines_key(key: &mut Vec<u8>, globals: &Globals, lines: &[LineVertex]) {
    key.clear();
    if !lines.is_empty() {
        key.extend_from_slice(bytemuck::bytes_of(globals));
        key.extend_from_slice(bytemuck::cast_slice(lines));
    }
}

/// Whether `key` is [`lines_key`] of these uniforms and lines.
fn is_lines_key(key: &[u8], globals: &Globals, lines: &[LineVertex]) -> bool {
    if lines.is_empty() {
        return key.is_empty();
    }
    let (g, l) = key.split_at(key.len().min(std::mem::size_of::<Globals>()));
    g == bytemuck::bytes_of(globals) && l == bytemuck::cast_slice::<_, u8>(lines)
}

/// Whether frames on `adapter` should start from a copy of cleared targets
/// rather than from a clear: on a CPU adapter through Vulkan (lavapipe). Its
/// rasteriser clears each 64-pixel row of each tile with its own `rep stos`,
/// whose start-up cost dominates on some CPUs: on the 2-core 2.0 GHz Xeon
/// clearing a 1280 × 960 colour and depth target took 6.0–6.5 ms of CPU a
/// frame, copying both from cleared textures 2.9–3.1 ms
/// (`docs/benchmarks-history.md`, eighth session). The copy gives the same
/// bits as the clear it was made by. On a GPU a clear is nearly free and a
/// copy is not, and wgpu's GL backend copies depth textures in ways that
/// vary by driver, so both keep the clear.
fn clears_by_copy(adapter: &wgpu::Adapter) -> bool {
    let info = adapter.get_info();
    info.device_type == wgpu::DeviceType::Cpu && info.backend == wgpu::Backend::Vulkan
}

/// What a render pass does with its targets first: clears them to a
/// background and the far plane, or loads what is there (a frame copied
/// from a [`Blank`]).
#[derive(Clone, Copy)]
enum Start {
    Clear([f64; 4]),
    Load,
}

/// A render pass on `view` (resolved into `resolve_target`) and `depth`,
/// started as `start`; the depth is kept after it only with `keep_depth`
/// (a [`Blank`]'s: a frame's is not read after its pass).
fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &'static str,
    (view, resolve_target, depth): (
        &wgpu::TextureView,
        Option<&wgpu::TextureView>,
        &wgpu::TextureView,
    ),
    start: Start,
    keep_depth: bool,
) -> wgpu::RenderPass<'e> {
    let (colour_load, depth_load) = match start {
        Start::Clear([r, g, b, a]) => (
            wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
            wgpu::LoadOp::Clear(1.0),
        ),
        Start::Load => (wgpu::LoadOp::Load, wgpu::LoadOp::Load),
    };
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations {
                load: colour_load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: depth_load,
                store: if keep_depth {
                    wgpu::StoreOp::Store
                } else {
                    wgpu::StoreOp::Discard
                },
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

impl Targets {
    /// Targets for frames read back (`readback`, [`COLOR_FORMAT`]) or shown
    /// in place ([`SHOWN_FORMAT`], sampled by the window).
    /// With `blank` (and one sample a pixel), also a [`Blank`] to start frames from.
    fn new(
        device: &wgpu::Device,
        (width, height): (u32, u32),
        samples: u32,
        readback: bool,
        blank: bool,
    ) -> Self {
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let (format, use_colour) = if readback {
            (COLOR_FORMAT, wgpu::TextureUsages::COPY_SRC)
        } else {
            (SHOWN_FORMAT, wgpu::TextureUsages::TEXTURE_BINDING)
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        // Copies cannot write multisampled textures.
        let blank = blank && samples == 1;
        let (copy_src, copy_dst) = if blank {
            (wgpu::TextureUsages::COPY_SRC, wgpu::TextureUsages::COPY_DST)
        } else {
            (wgpu::TextureUsages::empty(), wgpu::TextureUsages::empty())
        };
        let msaa_view = (samples > 1).then(|| {
            texture("msaa colour", format, samples, attachment).create_view(&Default::default())
        });
        let resolve = texture("colour", format, 1, attachment | use_colour | copy_dst);
        let resolve_view = resolve.create_view(&Default::default());
        let depth = texture("depth", DEPTH_FORMAT, samples, attachment | copy_dst);
        let depth_view = depth.create_view(&Default::default());
        let blank = blank.then(|| Blank {
            colour: texture("blank colour", format, 1, attachment | copy_src),
            depth: texture("blank depth", DEPTH_FORMAT, 1, attachment | copy_src),
            holds: None,
            lines: Vec::new(),
            before: Vec::new(),
        });
        let slots = if readback { READBACK_SLOTS } else { 0 };
        let readback = (0..slots)
            .map(|_| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: u64::from(padded_bytes_per_row(width)) * u64::from(height),
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                })
            })
            .collect();
        Targets {
            msaa_view,
            resolve,
            resolve_view,
            depth,
            depth_view,
            readback,
            blank,
        }
    }
}

/// Finds an adapter, honouring `WGPU_BACKEND`.
///
/// Every backend is asked, so that a machine whose only GPU driver is GL
/// gets that GPU. But on a Linux machine with no GPU device node
/// ([`gpu_device_present`]) only Mesa's CPU drivers can answer, and lavapipe
/// (Vulkan) ranks above llvmpipe through GL: there, with no `WGPU_BACKEND`,
/// Vulkan is asked alone first, which spares starting the GL backend's EGL
/// and llvmpipe only to rank them second (15–55 ms on the 2.0 GHz Xeon,
/// `docs/benchmarks-history.md`). If Vulkan has no adapter there, every
/// backend is asked, as elsewhere.
fn open_adapter() -> Result<(wgpu::Adapter, AdapterSummary)> {
    if wgpu::Backends::from_env().is_none() && !gpu_device_present() {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = wgpu::Backends::VULKAN;
        if let Ok(adapter) = request_adapter(desc) {
            return Ok(summarised(adapter));
        }
    }
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends = desc.backends;
    request_adapter(desc)
        .map(summarised)
        .map_err(|e| RenderError::NoAdapter {
            backends: format!("{backends:?}"),
            cause: e.to_string(),
            remedy: remedy(),
        })
}

fn request_adapter(
    desc: wgpu::InstanceDescriptor,
) -> std::result::Result<wgpu::Adapter, wgpu::RequestAdapterError> {
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
}

/// Whether this machine shows a GPU to programs: a DRM device (`/dev/dri`),
/// NVIDIA's driver (`/dev/nvidiactl`, `/dev/nvidia0`) or WSL's GPU
/// (`/dev/dxg`). Every GPU driver on Linux, Vulkan or GL, opens one of
/// them. Elsewhere than Linux: always, so every backend is asked.
fn gpu_device_present() -> bool {
    if !cfg!(target_os = "linux") {
        return true;
    }
    let dri = std::fs::read_dir("/dev/dri").is_ok_and(|mut d| d.next().is_some());
    dri || ["/dev/nvidiactl", "/dev/nvidia0", "/dev/dxg"]
        .iter()
        .any(|p| std::path::Path::new(p).exists())
}

/// An adapter with its [`summarise`]d name, backend, driver and type.
fn summarised(adapter: wgpu::Adapter) -> (wgpu::Adapter, AdapterSummary) {
    let summary = summarise(&adapter);
    (adapter, summary)
}

/// The adapter's name, backend, driver and type.
fn summarise(adapter: &wgpu::Adapter) -> AdapterSummary {
    let info = adapter.get_info();
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_owned(),
        device_type: format!("{:?}", info.device_type),
    }
}

/// An error unless `width` × `height` fits the adapter's largest texture.
fn check_size(adapter: &wgpu::Adapter, width: u32, height: u32) -> Result<()> {
    let max = adapter.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(RenderError::InvalidSize { width, height, max });
    }
    Ok(())
}

/// `samples` where the adapter supports that MSAA count for both colour and depth, else 1.
fn supported_samples(
    adapter: &wgpu::Adapter,
    samples: u32,
    color_format: wgpu::TextureFormat,
) -> u32 {
    let supports = |format| {
        adapter
            .get_texture_format_features(format)
            .flags
            .sample_count_supported(samples)
    };
    if samples > 1 && supports(color_format) && supports(DEPTH_FORMAT) {
        samples
    } else {
        1
    }
}

/// The globals uniform buffer, its bind group and the pipeline layout that binds it.
fn globals_binding(device: &wgpu::Device) -> (wgpu::Buffer, wgpu::BindGroup, wgpu::PipelineLayout) {
    let globals = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("globals"),
        size: std::mem::size_of::<Globals>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("globals layout"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("globals"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: globals.as_entire_binding(),
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("rprkin layout"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    (globals, bind_group, pipeline_layout)
}

/// The lit-solid pipelines (shape vertices and per-solid instances; both
/// faces drawn, then back faces culled) and the line pipeline (grid, axes).
fn pipelines(
    base: &PipelineBase<'_>,
    wide_lines: bool,
) -> (
    wgpu::RenderPipeline,
    wgpu::RenderPipeline,
    wgpu::RenderPipeline,
) {
    let cube_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let inst_attrs = wgpu::vertex_attr_array![
        2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32
    ];
    let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
    let segment_attrs = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x4, 2 => Float32x3, 3 => Float32x4
    ];
    let solid_buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &cube_attrs,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &inst_attrs,
        }),
    ];
    let solids = |label, cull_mode| {
        base.build(&PipelineSpec {
            label,
            vertex_entry: "vs_box",
            fragment_entry: "fs_box",
            buffers: &solid_buffers,
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode,
                ..Default::default()
            },
        })
    };
    // Mesh files do not all wind their triangles alike: both faces drawn.
    let boxes = solids("solids", None);
    let culled = solids("built-in solids", Some(wgpu::Face::Back));
    let lines = if wide_lines {
        // One instance a segment: its two vertices, read as one.
        base.build(&PipelineSpec {
            label: "wide lines",
            vertex_entry: "vs_wide_line",
            fragment_entry: "fs_line",
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 2 * std::mem::size_of::<LineVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &segment_attrs,
            })],
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                ..Default::default()
            },
        })
    } else {
        base.build(&PipelineSpec {
            label: "lines",
            vertex_entry: "vs_line",
            fragment_entry: "fs_line",
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<LineVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &line_attrs,
            })],
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::LineList,
                ..Default::default()
            },
        })
    };
    (boxes, culled, lines)
}

impl Gpu {
    /// Finds an adapter (honouring `WGPU_BACKEND`), opens a device and builds
    /// the pipelines and targets for `width` × `height` with `samples` MSAA
    /// (4 where the adapter supports it, else 1).
    pub fn new(width: u32, height: u32, samples: u32) -> Result<Self> {
        let (adapter, summary) = open_adapter()?;
        check_size(&adapter, width, height)?;
        // 4 samples a pixel as a frame twice the size, where it fits the adapter.
        let scale = if supersamples(width, height, samples)
            && check_size(&adapter, width * SUPERSAMPLE, height * SUPERSAMPLE).is_ok()
        {
            SUPERSAMPLE
        } else {
            1
        };
        let samples = if scale > 1 {
            1
        } else {
            supported_samples(&adapter, samples, COLOR_FORMAT)
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rprkin"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device(format!("{} ({}): {e}", summary.name, summary.backend)))?;
        // wgpu's default handler panics on an allocation that fails (and on
        // the views of a texture that could not be made): the targets and
        // buffers are made inside scopes that catch both.
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let gpu = Gpu::build(
            device,
            queue,
            summary,
            (width, height),
            (samples, scale),
            (true, clears_by_copy(&adapter)),
        );
        let invalid = pollster::block_on(validation.pop());
        match (pollster::block_on(memory.pop()), invalid) {
            (None, None) => Ok(gpu),
            (Some(e), _) => Err(RenderError::DeviceOutOfMemory {
                width,
                height,
                cause: e.to_string(),
            }),
            (None, Some(e)) => Err(RenderError::Device(format!("making the renderer: {e}"))),
        }
    }

    /// Pipelines and targets on a device someone else opened (a window's),
    /// for images that stay on the device ([`Gpu::render_to_texture`]).
    pub fn on_device(
        adapter: &wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        (width, height): (u32, u32),
        samples: u32,
    ) -> Result<Self> {
        check_size(adapter, width, height)?;
        let samples = supported_samples(adapter, samples, SHOWN_FORMAT);
        let summary = summarise(adapter);
        Ok(Gpu::build(
            device,
            queue,
            summary,
            (width, height),
            (samples, 1),
            (false, clears_by_copy(adapter)),
        ))
    }

    /// The shader, pipelines, built-in shapes and targets on an open device,
    /// for frames of `width` × `height` drawn `scale` times as large and read
    /// back (or shown), on a CPU adapter through Vulkan (or another): frames
    /// there start from a copy of cleared targets, elsewhere from a clear.
    fn build(
        device: wgpu::Device,
        queue: wgpu::Queue,
        summary: AdapterSummary,
        (width, height): (u32, u32),
        (samples, scale): (u32, u32),
        (readback, cpu_vulkan): (bool, bool),
    ) -> Self {
        let clear_by_copy = cpu_vulkan;
        let (globals, bind_group, layout) = globals_binding(&device);
        let base = PipelineBase {
            device: &device,
            shader: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("rprkin shader"),
                source: wgpu::ShaderSource::Wgsl(SHADER.into()),
            }),
            layout,
            samples,
            color_format: if readback { COLOR_FORMAT } else { SHOWN_FORMAT },
        };
        let (box_pipeline, culled_box_pipeline, line_pipeline) = pipelines(&base, scale > 1);
        let builtin = builtins()
            .into_iter()
            .map(|(label, v)| (geometry_buffer(&device, label, &v), v.len() as u32))
            .collect();
        let Targets {
            msaa_view,
            resolve,
            resolve_view,
            depth,
            depth_view,
            readback,
            blank,
        } = Targets::new(
            &device,
            (width * scale, height * scale),
            samples,
            readback,
            clear_by_copy,
        );
        let color_format = base.color_format;
        let instances = vertex_buffer::<Instance>(&device, "instances", 64);
        let lines = vertex_buffer::<LineVertex>(&device, "lines", 256);
        Gpu {
            device,
            queue,
            summary,
            width,
            height,
            samples,
            scale,
            msaa_view,
            resolve,
            resolve_view,
            depth,
            depth_view,
            clear_by_copy,
            cpu_vulkan,
            #[cfg(test)]
            submitted: 0,
            blank,
            color_format,
            readback,
            next_slot: 0,
            globals,
            bind_group,
            box_pipeline,
            culled_box_pipeline,
            line_pipeline,
            builtin,
            meshes: Vec::new(),
            instances,
            lines,
        }
    }

    /// New targets for `width` × `height` (a resized window's view).
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        let max = self.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::InvalidSize { width, height, max });
        }
        let t = Targets::new(
            &self.device,
            (width * self.scale, height * self.scale),
            self.samples,
            !self.readback.is_empty(),
            self.clear_by_copy,
        );
        self.msaa_view = t.msaa_view;
        self.resolve = t.resolve;
        self.resolve_view = t.resolve_view;
        self.depth = t.depth;
        self.depth_view = t.depth_view;
        self.readback = t.readback;
        self.blank = t.blank;
        self.next_slot = 0;
        self.width = width;
        self.height = height;
        Ok(())
    }

    /// Starts frames from cleared copies of the targets (`on`, where they
    /// take one sample a pixel) or from clears, whatever the adapter: for
    /// tests that compare the two.
    #[cfg(test)]
    pub(crate) fn set_clear_by_copy(&mut self, on: bool) -> Result<()> {
        self.clear_by_copy = on;
        self.resize(self.width, self.height)
    }

    /// Whether frames start from cleared copies of the targets.
    #[cfg(test)]
    pub(crate) fn starts_from_blank(&self) -> bool {
        self.blank.is_some()
    }

    /// Whether the copies frames start from hold lines drawn on them.
    #[cfg(test)]
    pub(crate) fn blank_holds_lines(&self) -> bool {
        self.blank.as_ref().is_some_and(|b| !b.lines.is_empty())
    }

    /// The resolved colour (for egui's `register_native_texture`): `Rgba8Unorm`
    /// holding sRGB-encoded colour on a renderer made [`Gpu::on_device`].
    pub fn shown_view(&self) -> &wgpu::TextureView {
        &self.resolve_view
    }

    /// Whether the shaders must write sRGB-encoded colour (a unorm target).
    pub fn encodes_in_shader(&self) -> bool {
        self.color_format == SHOWN_FORMAT
    }

    pub fn summary(&self) -> &AdapterSummary {
        &self.summary
    }

    /// Whether the adapter is a CPU one through Vulkan (lavapipe), where
    /// frames start from cleared copies and a second device pays (see
    /// [`clears_by_copy`]).
    pub(crate) fn cpu_vulkan(&self) -> bool {
        self.cpu_vulkan
    }

    /// Samples a pixel of a frame: the targets' MSAA count, or the
    /// supersampled pixels that make one.
    pub fn samples(&self) -> u32 {
        self.samples * self.scale * self.scale
    }

    fn ensure_capacity(&mut self, instances: usize, lines: usize) {
        if instances > capacity::<Instance>(&self.instances) {
            self.instances =
                vertex_buffer::<Instance>(&self.device, "instances", instances.next_power_of_two());
        }
        if lines > capacity::<LineVertex>(&self.lines) {
            self.lines =
                vertex_buffer::<LineVertex>(&self.device, "lines", lines.next_power_of_two());
        }
    }

    /// Renders one frame and submits it, copied into the next readback slot;
    /// [`Gpu::read`] waits for it and reads it back as tight sRGB RGBA rows,
    /// top row first. At most [`READBACK_SLOTS`] frames may be in flight: a
    /// frame not read before as many later ones are submitted is overwritten
    /// (the sequence writer keeps one in flight, drawing the next while it
    /// reads it).
    ///
    /// # Errors
    /// [`RenderError::Device`] on a renderer that only shows its texture.
    pub fn submit(
        &mut self,
        globals: &Globals,
        batches: &Batches<'_>,
        lines: &[LineVertex],
        background: [f64; 4],
    ) -> Result<InFlight> {
        if self.readback.is_empty() {
            return Err(RenderError::Device(
                "this renderer shows its frames and cannot read them back".into(),
            ));
        }
        let slot = self.next_slot;
        self.next_slot = (slot + 1) % self.readback.len();
        #[cfg(test)]
        {
            self.submitted += 1;
        }
        let submission = self.encode_and_submit(globals, batches, lines, background, Some(slot));
        Ok(InFlight { slot, submission })
    }

    /// Renders one frame into the targets and submits it; the texture is shown by whoever owns the device.
    pub fn render_to_texture(
        &mut self,
        globals: &Globals,
        batches: &Batches<'_>,
        lines: &[LineVertex],
        background: [f64; 4],
    ) {
        let _ = self.encode_and_submit(globals, batches, lines, background, None);
    }

    /// Uploads, draws and submits one frame, copied into readback slot `slot` when given.
    fn encode_and_submit(
        &mut self,
        globals: &Globals,
        batches: &Batches<'_>,
        lines: &[LineVertex],
        background: [f64; 4],
        slot: Option<usize>,
    ) -> wgpu::SubmissionIndex {
        self.upload(globals, &batches.instances, lines);
        let draws = self.geometries(batches);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let (from_blank, lines_drawn) =
            self.start_from_blank(&mut encoder, background, globals, lines);
        let lines = if lines_drawn { 0 } else { lines.len() };
        self.draw(&mut encoder, &draws, lines, background, from_blank);
        if let Some(slot) = slot {
            self.copy_to_readback(&mut encoder, &self.readback[slot]);
        }
        self.queue.submit([encoder.finish()])
    }

    /// For each batch, the index of its vertex buffer (built-ins first, then
    /// meshes), its vertex count and its instance range; uploads meshes seen for the first time.
    fn geometries(&mut self, batches: &Batches<'_>) -> Vec<(usize, u32, std::ops::Range<u32>)> {
        let mut draws = Vec::with_capacity(batches.ranges.len());
        for (geometry, range) in &batches.ranges {
            let (buffer, count) = match geometry {
                Geometry::Builtin(k) => (*k, self.builtin[*k].1),
                Geometry::Mesh(m) => {
                    let at = match self
                        .meshes
                        .iter()
                        .position(|(have, ..)| Arc::ptr_eq(have, m))
                    {
                        Some(at) => at,
                        None => {
                            if self.meshes.len() >= MESH_CACHE {
                                self.meshes.remove(0);
                            }
                            let v = mesh_vertices(m);
                            let buffer = geometry_buffer(&self.device, "mesh", &v);
                            self.meshes.push((Arc::clone(m), buffer, v.len() as u32));
                            self.meshes.len() - 1
                        }
                    };
                    (self.builtin.len() + at, self.meshes[at].2)
                }
            };
            draws.push((buffer, count, range.clone()));
        }
        draws
    }

    /// Writes the frame's uniforms, instances and line vertices, growing the buffers as needed.
    fn upload(&mut self, globals: &Globals, instances: &[Instance], lines: &[LineVertex]) {
        self.ensure_capacity(instances.len(), lines.len());
        let mut globals = *globals;
        let (w, h) = (self.width * self.scale, self.height * self.scale);
        globals.ambient[1] = 2.0 / w as f32;
        globals.ambient[2] = 2.0 / h as f32;
        globals.ambient[3] = self.scale as f32;
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        if !instances.is_empty() {
            self.queue
                .write_buffer(&self.instances, 0, bytemuck::cast_slice(instances));
        }
        if !lines.is_empty() {
            self.queue
                .write_buffer(&self.lines, 0, bytemuck::cast_slice(lines));
        }
    }

    /// With a [`Blank`]: copies it into the colour and depth targets (first
    /// clearing it to `background` if it holds another, and drawing `lines`
    /// on it when the frame before drew the same), and returns true and
    /// whether the lines are in it: the frame's pass then loads the targets
    /// rather than clearing them, and draws the lines only if they are not.
    fn start_from_blank(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        background: [f64; 4],
        globals: &Globals,
        lines: &[LineVertex],
    ) -> (bool, bool) {
        let Some(mut blank) = self.blank.take() else {
            return (false, false);
        };
        // A still camera: the frame before drew the same lines.
        let still = !lines.is_empty() && is_lines_key(&blank.before, globals, lines);
        if !still {
            lines_key(&mut blank.before, globals, lines);
        }
        let cleared = blank.holds == Some(background);
        let in_blank = is_lines_key(&blank.lines, globals, lines);
        let usable = cleared && (in_blank || (blank.lines.is_empty() && !still));
        if !usable {
            let colour = blank.colour.create_view(&Default::default());
            let depth = blank.depth.create_view(&Default::default());
            // The same clear a frame would have had, so the same bits.
            let mut pass = begin_pass(
                encoder,
                "blank",
                (&colour, None, &depth),
                Start::Clear(background),
                true,
            );
            blank.lines.clear();
            if still {
                pass.set_bind_group(0, &self.bind_group, &[]);
                self.draw_lines(&mut pass, lines.len());
                blank.lines.extend_from_slice(&blank.before);
            }
            drop(pass);
            blank.holds = Some(background);
        }
        let whole = |texture| wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        };
        encoder.copy_texture_to_texture(
            whole(&blank.colour),
            whole(&self.resolve),
            self.resolve.size(),
        );
        encoder.copy_texture_to_texture(whole(&blank.depth), whole(&self.depth), self.depth.size());
        // Rebuilt, the blank holds the lines if the camera is still.
        let lines_drawn = if usable {
            in_blank && !lines.is_empty()
        } else {
            still
        };
        self.blank = Some(blank);
        (true, lines_drawn)
    }

    /// Draws the frame's `count` line vertices (uploaded by
    /// [`upload`](Gpu::upload)) in `pass`, whose bind group is set.
    fn draw_lines(&self, pass: &mut wgpu::RenderPass<'_>, count: usize) {
        if count == 0 {
            return;
        }
        pass.set_pipeline(&self.line_pipeline);
        pass.set_vertex_buffer(0, self.lines.slice(..));
        if self.scale > 1 {
            pass.draw(0..6, 0..count as u32 / 2);
        } else {
            pass.draw(0..count as u32, 0..1);
        }
    }

    /// The render pass: clear (or, `from_blank`, keep what
    /// [`start_from_blank`](Gpu::start_from_blank) copied in), the lines
    /// (grid, axes), then the lit boxes.
    fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        draws: &[(usize, u32, std::ops::Range<u32>)],
        lines: usize,
        background: [f64; 4],
        from_blank: bool,
    ) {
        let (view, resolve_target) = match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.resolve_view)),
            None => (&self.resolve_view, None),
        };
        let start = if from_blank {
            Start::Load
        } else {
            Start::Clear(background)
        };
        let targets = (view, resolve_target, &self.depth_view);
        let mut pass = begin_pass(encoder, "frame", targets, start, false);
        pass.set_bind_group(0, &self.bind_group, &[]);
        self.draw_lines(&mut pass, lines);
        let size = std::mem::size_of::<Instance>() as u64;
        let mut culled = None;
        for (buffer, count, range) in draws {
            let builtin = *buffer < self.builtin.len();
            if culled != Some(builtin) {
                pass.set_pipeline(if builtin {
                    &self.culled_box_pipeline
                } else {
                    &self.box_pipeline
                });
                culled = Some(builtin);
            }
            let vertices = if builtin {
                &self.builtin[*buffer].0
            } else {
                &self.meshes[*buffer - self.builtin.len()].1
            };
            pass.set_vertex_buffer(0, vertices.slice(..));
            // Each batch binds its own slice of the instances (no first-instance offsets, which GL lacks).
            pass.set_vertex_buffer(
                1,
                self.instances
                    .slice(u64::from(range.start) * size..u64::from(range.end) * size),
            );
            pass.draw(0..*count, 0..range.end - range.start);
        }
    }

    /// Copies the resolved colour into `readback`, rows padded to the copy alignment.
    fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder, readback: &wgpu::Buffer) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_bytes_per_row(self.width * self.scale)),
                    rows_per_image: Some(self.height * self.scale),
                },
            },
            wgpu::Extent3d {
                width: self.width * self.scale,
                height: self.height * self.scale,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Waits for `frame` (not for frames submitted after it) without
    /// reading it back.
    pub fn wait(&self, frame: InFlight) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(frame.submission),
                timeout: None,
            })
            .map(drop)
            .map_err(|e| RenderError::Device(format!("waiting for the frame: {e}")))
    }

    /// Waits for `frame` ([`Gpu::wait`]), maps its readback slot and
    /// unpads its rows into `out`.
    pub fn read(&self, frame: InFlight, out: &mut Vec<u8>) -> Result<()> {
        let readback = &self.readback[frame.slot];
        let (tx, rx) = mpsc::channel();
        readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait(frame)?;
        rx.recv()
            .map_err(|_| RenderError::Device("the readback callback never ran".into()))?
            .map_err(|e| RenderError::Device(format!("mapping the readback buffer: {e}")))?;
        {
            let view = readback
                .get_mapped_range(..)
                .map_err(|e| RenderError::Device(format!("reading the readback buffer: {e}")))?;
            if self.scale > 1 {
                downsample(&view, self.width, self.height, out);
            } else {
                unpad_rows(&view, self.width, self.height, out);
            }
        }
        readback.unmap();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_the_copy_alignment() {
        assert_eq!(padded_bytes_per_row(1), 256);
        assert_eq!(padded_bytes_per_row(64), 256);
        assert_eq!(padded_bytes_per_row(65), 512);
        assert_eq!(padded_bytes_per_row(333), 1536);
        assert_eq!(padded_bytes_per_row(640), 2560);
    }

    #[test]
    fn unpadding_keeps_each_row_and_drops_the_padding() {
        let (w, h) = (3u32, 2u32);
        let stride = padded_bytes_per_row(w) as usize;
        let mut padded = vec![0xEEu8; stride * h as usize];
        for r in 0..h as usize {
            for b in 0..(w * 4) as usize {
                padded[r * stride + b] = (r * 100 + b) as u8;
            }
        }
        let mut out = Vec::new();
        unpad_rows(&padded, w, h, &mut out);
        assert_eq!(out.len(), 24);
        assert_eq!(
            &out[..12],
            &(0..12).map(|b| b as u8).collect::<Vec<_>>()[..]
        );
        assert_eq!(
            &out[12..],
            &(0..12).map(|b| (100 + b) as u8).collect::<Vec<_>>()[..]
        );
        assert!(!out.contains(&0xEE));
    }

    /// The supersampled frame of `w` × `h` output pixels, padded as read back, from its texel function.
    fn supersampled(w: u32, h: u32, texel: impl Fn(usize, usize) -> [u8; 4]) -> Vec<u8> {
        let stride = padded_bytes_per_row(w * SUPERSAMPLE) as usize;
        let mut padded = vec![0xEEu8; stride * (h * SUPERSAMPLE) as usize];
        for y in 0..(h * SUPERSAMPLE) as usize {
            for x in 0..(w * SUPERSAMPLE) as usize {
                padded[y * stride + 4 * x..][..4].copy_from_slice(&texel(x, y));
            }
        }
        padded
    }

    #[test]
    fn a_block_of_one_colour_keeps_its_bytes() {
        let (w, h) = (5u32, 3u32);
        let colour = |x: usize, y: usize| [(x / 2 * 40) as u8, (y / 2 * 90) as u8, 7, 200];
        let mut out = Vec::new();
        downsample(&supersampled(w, h, colour), w, h, &mut out);
        assert_eq!(out.len(), (w * h * 4) as usize);
        for (i, p) in out.chunks_exact(4).enumerate() {
            let (x, y) = (i % w as usize, i / w as usize);
            assert_eq!(p, colour(2 * x, 2 * y), "pixel ({x}, {y})");
        }
    }

    #[test]
    fn the_bucketed_encoding_counts_the_boundaries_as_a_search_does() {
        let t = srgb_tables();
        let searched = |m: f32| t.upper.partition_point(|&u| u <= m) as u8;
        // Each boundary and the floats either side of it, where a miscount would show.
        let mut probes = vec![0.0f32, 1.0, 1.0f32.next_down()];
        for &u in &t.upper {
            probes.extend([u.next_down(), u, u.next_up()]);
        }
        // Each bucket's start and the float below it.
        for k in 1..=ENCODE_BUCKETS {
            let start = k as f32 / ENCODE_BUCKETS as f32;
            probes.extend([start.next_down(), start]);
        }
        // And means of four random bytes, as `downsample` makes them.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..100_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let sum: f32 = (0..4)
                .map(|i| t.decode[usize::from((state >> (8 * i + 24)) as u8)])
                .sum();
            probes.push(sum * 0.25);
        }
        for m in probes {
            assert_eq!(t.encode(m), searched(m), "mean {m:e}");
        }
        // The buckets are narrower than the closest two boundaries.
        let gap = t
            .upper
            .windows(2)
            .map(|p| p[1] - p[0])
            .fold(f32::MAX, f32::min);
        assert!(
            gap > 1.0 / ENCODE_BUCKETS as f32,
            "closest boundaries {gap:e} apart"
        );
    }

    #[test]
    fn blocks_are_averaged_in_linear_light_and_rounded_to_nearest() {
        // An independent reference: the IEC 61966-2-1 formulas in f64, no tables.
        let decode = |v: u8| {
            let c = f64::from(v) / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let encode = |l: f64| {
            255.0
                * if l <= 0.0031308 {
                    l * 12.92
                } else {
                    1.055 * l.powf(1.0 / 2.4) - 0.055
                }
        };
        // Black and white half and half: mid grey in light (188), not 128.
        let mut out = Vec::new();
        let half = |x: usize, _y: usize| {
            if x.is_multiple_of(2) {
                [0, 0, 0, 255]
            } else {
                [255, 255, 255, 255]
            }
        };
        downsample(&supersampled(1, 1, half), 1, 1, &mut out);
        assert_eq!(out, [188, 188, 188, 255]);
        assert!((encode(0.5) - 187.5).abs() < 0.6);
        // Random blocks (a fixed LCG): every channel as the reference rounds it,
        // but where the exact mean lies within 1e-3 of a rounding boundary (f32 sums).
        let mut next = crate::test_bytes(0x2545_F491_4F6C_DD1D);
        let (w, h) = (64u32, 64u32);
        let texels: Vec<[u8; 4]> = (0..4 * w * h)
            .map(|_| [next(), next(), next(), next()])
            .collect();
        let at = |x: usize, y: usize| texels[y * 2 * w as usize + x];
        downsample(&supersampled(w, h, at), w, h, &mut out);
        let mut near_boundary = 0;
        for (i, p) in out.chunks_exact(4).enumerate() {
            let (x, y) = (i % w as usize, i / w as usize);
            let block = [
                at(2 * x, 2 * y),
                at(2 * x + 1, 2 * y),
                at(2 * x, 2 * y + 1),
                at(2 * x + 1, 2 * y + 1),
            ];
            for c in 0..3 {
                let exact = encode(block.iter().map(|t| decode(t[c])).sum::<f64>() / 4.0);
                if (exact - exact.floor() - 0.5).abs() < 1e-3 {
                    near_boundary += 1;
                    assert!(
                        (f64::from(p[c]) - exact).abs() <= 0.5 + 1e-3,
                        "pixel ({x}, {y}) channel {c}"
                    );
                } else {
                    assert_eq!(
                        f64::from(p[c]),
                        exact.round(),
                        "pixel ({x}, {y}) channel {c}: {exact}"
                    );
                }
            }
            let alpha = block.iter().map(|t| f64::from(t[3])).sum::<f64>() / 4.0;
            assert_eq!(
                f64::from(p[3]),
                (alpha + 1e-9).round(),
                "pixel ({x}, {y}) alpha"
            );
        }
        assert!(
            near_boundary < 40,
            "{near_boundary} channels near a boundary"
        );
    }
}
