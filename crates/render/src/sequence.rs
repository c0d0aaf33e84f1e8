//! Frame sequences: PNG files written by encoder threads while the GPU renders
//! the next frames, plus an animated GIF. The renderer writes where it is told;
//! writing aside and committing the set is the caller's (the application's) job.

use std::borrow::Cow;
use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, mpsc};

use crate::error::{RenderError, Result};
use crate::image::{Image, PngCompression};
use crate::scene::{Camera, Scene};
use crate::{Renderer, annotate};

/// Where and how to write a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceOptions {
    /// The folder of `frame_0000.png …` (created if missing).
    pub frames_dir: PathBuf,
    /// The animated GIF to write, if any.
    pub gif: Option<PathBuf>,
    /// Frames per second of the GIF (its delays are whole hundredths of a second). Default 30.
    pub fps: f64,
    /// PNG compression of the frames. Default [`PngCompression::Fastest`].
    pub png: PngCompression,
    /// Encoder threads; 0 (default) means one per core beyond the first, at least one.
    pub workers: usize,
    /// A video to write as well (through ffmpeg), if any.
    pub video: Option<crate::video::VideoOptions>,
    /// Devices drawing the frames, each every other frame: 1 or 2, or 0
    /// (default) for two on a CPU adapter through Vulkan (lavapipe) on a
    /// machine with at least two cores, for sequences of at least
    /// [`SECOND_DEVICE_FRAMES`] frames, where a second renderer's memory is
    /// at most a quarter of the memory available; one otherwise.
    ///
    /// lavapipe copies each frame's targets in and out and hands the frame
    /// to its rasteriser threads from one queue thread, one submission at a
    /// time, so one device leaves the cores idle part of each frame; a
    /// second device, with its own queue thread, draws beside it. On the
    /// 2-core Xeon of `README.md`'s benchmarks that cut the time of 600
    /// frames at 640 × 480 by 11–14 % (17–21 % with the GIF) and of 200 at
    /// 1920 × 1080 by 16–19 %, for about 39 MB more memory (228 MB at
    /// 1920 × 1080). The second device opens on a thread of its own
    /// while the GIF palette's frames are drawn, and stays open for the
    /// renderer's later sequences. The frames are the same bits either
    /// way. On a GPU one device is already fast and a second only takes memory.
    pub devices: usize,
}

/// The fewest frames for which a sequence opens a second device by itself
/// ([`SequenceOptions::devices`] 0): opening one and compiling its shaders
/// costs about as much CPU as a few frames.
pub const SECOND_DEVICE_FRAMES: usize = 16;

impl SequenceOptions {
    /// Frames into `frames_dir`, no GIF, 30 frames/s, fast PNG.
    pub fn new(frames_dir: impl Into<PathBuf>) -> Self {
        SequenceOptions {
            frames_dir: frames_dir.into(),
            gif: None,
            fps: 30.0,
            png: PngCompression::Fastest,
            workers: 0,
            video: None,
            devices: 0,
        }
    }
}

/// What a sequence wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceOutput {
    /// The frame files, in order.
    pub frames: Vec<PathBuf>,
    /// The GIF, if one was asked for.
    pub gif: Option<PathBuf>,
}

/// A GIF's global palette, trained on frames of the animation: 254 colours
/// from NeuQuant (the `color_quant` crate, the quantiser of the `gif` crate),
/// then the index frames use for "unchanged" (transparent), then the exact
/// background as the last entry, so the background stays exactly the background.
#[derive(Debug, Clone)]
pub(crate) struct GifPalette {
    /// 256 RGB triples.
    rgb: Vec<u8>,
    background: [u8; 3],
}

/// Bits per channel of the colour cells whose nearest palette entry is cached.
const CELL_BITS: u32 = 6;
const UNSET: u16 = u16::MAX;

impl GifPalette {
    /// Index of the exact background.
    const BACKGROUND: u8 = 255;
    /// Index that marks a pixel unchanged from the frame before (the GIF's
    /// transparent index); no pixel is mapped to it.
    const UNCHANGED: u8 = 254;
    /// Trained colours, indices `0..TRAINED`.
    const TRAINED: usize = 254;

    /// Trains the palette on `images` (all their pixels) with `background` kept exact.
    pub(crate) fn train(images: &[&Image], background: [u8; 3]) -> Self {
        // Every 3rd pixel of each frame: enough to learn from, a third of the time.
        let mut pixels = Vec::new();
        for img in images {
            for px in img.rgba.chunks_exact(4).step_by(3) {
                pixels.extend_from_slice(px);
            }
        }
        // NeuQuant needs some pixels to learn from.
        if pixels.len() < 4 * 256 {
            pixels.resize(4 * 256, 0);
        }
        let nq = color_quant::NeuQuant::new(20, Self::TRAINED, &pixels);
        let mut rgb = nq.color_map_rgb();
        rgb.resize(Self::TRAINED * 3, 0);
        // The unchanged slot is never shown: give it the background's colour.
        rgb.extend_from_slice(&background);
        rgb.extend_from_slice(&background);
        GifPalette { rgb, background }
    }

    /// The nearest palette entry to an RGB colour (the background exactly).
    fn nearest(&self, c: [u8; 3]) -> u8 {
        if c == self.background {
            return Self::BACKGROUND;
        }
        let mut best = (u32::MAX, 0u8);
        for (k, p) in self.rgb.chunks_exact(3).take(Self::TRAINED).enumerate() {
            let d: u32 = (0..3)
                .map(|i| {
                    let e = i32::from(p[i]) - i32::from(c[i]);
                    (e * e) as u32
                })
                .sum();
            if d < best.0 {
                best = (d, k as u8);
            }
        }
        best.1
    }

    /// Palette indices of `img`: each pixel's colour cell looked up in
    /// `cache` (filled on first use: one nearest-entry search per cell), the
    /// background exact. Four pixels of background side by side (most of a
    /// frame) are recognised at once, and a pixel of the colour of the one before
    /// (a face, a line) takes its index without the cache.
    fn indices(&self, img: &Image, cache: &mut Vec<u16>) -> Vec<u8> {
        let cells = 1usize << (3 * CELL_BITS);
        if cache.len() != cells {
            *cache = vec![UNSET; cells];
        }
        let shift = 8 - CELL_BITS;
        let low = (1u32 << CELL_BITS) - 1;
        let [r, g, b] = self.background;
        // Colours as little-endian words, alpha masked off.
        let background = u32::from_le_bytes([r, g, b, 0]);
        let mut before = (background, Self::BACKGROUND);
        let mut one = |px: &[u8; 4]| {
            let c = u32::from_le_bytes(*px) & 0x00FF_FFFF;
            if c == before.0 {
                return before.1;
            }
            let k = if c == background {
                Self::BACKGROUND
            } else {
                // Red's cell bits highest, then green's, then blue's.
                let cell = (((c >> shift) & low) << (2 * CELL_BITS))
                    | (((c >> (8 + shift)) & low) << CELL_BITS)
                    | ((c >> (16 + shift)) & low);
                let cell = cell as usize;
                match cache[cell] {
                    UNSET => {
                        // The cell's centre stands for every colour in it.
                        let half = 1u8 << (shift - 1);
                        let centre = [px[0], px[1], px[2]].map(|v| ((v >> shift) << shift) | half);
                        let k = self.nearest(centre);
                        cache[cell] = u16::from(k);
                        k
                    }
                    k => k as u8,
                }
            };
            before = (c, k);
            k
        };
        let four = |w: u32| u128::from(w) * 0x0000_0001_0000_0001_0000_0001_0000_0001;
        let (background4, mask4) = (four(background), four(0x00FF_FFFF));
        let mut out = Vec::with_capacity(img.rgba.len() / 4);
        let (quads, rest) = img.rgba.as_chunks::<16>();
        for quad in quads {
            if u128::from_le_bytes(*quad) & mask4 == background4 {
                out.extend_from_slice(&[Self::BACKGROUND; 4]);
            } else {
                out.extend(quad.as_chunks::<4>().0.iter().map(&mut one));
            }
        }
        out.extend(rest.as_chunks::<4>().0.iter().map(&mut one));
        out
    }
}

fn frame_name(index: usize, total: usize) -> String {
    let digits = (total.saturating_sub(1)).to_string().len().max(4);
    format!("frame_{index:0digits$}.png")
}

/// The delay of GIF frame `index` at `fps`, in the hundredths of a second GIF
/// counts in: the rounding is carried from frame to frame (30 frames/s gives
/// 3, 4, 3, 3, 4, 3, …) so that the whole animation lasts as long as it should;
/// at least 2 (browsers play shorter delays as 10), so above 50 frames/s a GIF
/// plays at 50.
pub(crate) fn gif_delay(index: usize, fps: f64) -> u16 {
    let at = |k: usize| (100.0 * k as f64 / fps).round();
    (at(index + 1) - at(index)).clamp(2.0, 65_535.0) as u16
}

/// One frame for the GIF: its palette indices, whole, and its delay
/// (hundredths of a second). The writer, which takes the frames in order,
/// compares each with the one before.
struct GifFrame {
    indices: Vec<u8>,
    delay: u16,
}

struct Job {
    index: usize,
    image: Image,
    /// The frame's scene (its text is drawn by the encoder).
    scene: Scene,
}

/// A second device opening on a thread of its own (see `Renderer::open_second`).
type Opening = std::thread::JoinHandle<Result<crate::gpu::Gpu>>;

/// A frame on its way: submitted and not read back yet, or already drawn
/// (a frame of the GIF's palette).
enum Drawing {
    InFlight(crate::Submitted),
    Done(Image),
}

/// Where a sequence's scenes come from: `count` scenes, the `k`-th made on demand
/// (so a long animation never holds all its scenes at once).
type SceneSource<'s> = dyn FnMut(usize) -> Result<Scene> + 's;

impl Renderer {
    /// Renders `scenes` with `camera` into numbered PNG files in
    /// `frames_dir` (and a GIF), calling `progress(done)` after each frame the
    /// GPU finishes; `progress` returning `ControlFlow::Break` stops the
    /// sequence with [`RenderError::Cancelled`]. Every scene is checked before
    /// anything is written; a failure later on may leave some frames written
    /// (write into a staging folder and commit it when this returns `Ok`).
    ///
    /// # Errors
    /// Every scene is validated before anything is written
    /// ([`RenderError::InvalidScene`]); [`RenderError::Io`] for folders or
    /// files that cannot be written; [`RenderError::Encode`]; [`RenderError::Device`].
    pub fn render_sequence(
        &mut self,
        scenes: &[Scene],
        camera: &Camera,
        opts: &SequenceOptions,
        progress: impl FnMut(usize) -> ControlFlow<()>,
    ) -> Result<SequenceOutput> {
        for s in scenes {
            s.validate()?;
        }
        self.render_sequence_from(
            scenes.len(),
            |k| Ok(scenes[k].clone()),
            camera,
            opts,
            progress,
        )
    }

    /// As [`render_sequence`](Renderer::render_sequence), with the `count`
    /// scenes made by `scene(k)`, each once, as they are rendered (with a
    /// GIF the first, middle and last ones first: its palette learns from
    /// them, and they are kept until written), so memory stays flat in the
    /// number of frames. Each scene is validated before it is drawn;
    /// an error from `scene` or a bad scene stops the sequence (frames
    /// written before it stay: write into a staging folder).
    ///
    /// # Errors
    /// As [`render_sequence`](Renderer::render_sequence), and the first error of `scene`.
    pub fn render_sequence_from(
        &mut self,
        count: usize,
        mut scene: impl FnMut(usize) -> Result<Scene>,
        camera: &Camera,
        opts: &SequenceOptions,
        mut progress: impl FnMut(usize) -> ControlFlow<()>,
    ) -> Result<SequenceOutput> {
        camera.validate()?;
        if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 100.0) {
            return Err(RenderError::InvalidScene {
                what: "fps".into(),
                value: opts.fps,
                allowed: "a frame rate in (0, 100] frames/s",
            });
        }
        if opts.devices > 2 {
            return Err(RenderError::InvalidScene {
                what: "devices".into(),
                value: opts.devices as f64,
                allowed: "0 (chosen by the adapter), 1 or 2 devices",
            });
        }
        let frames_dir = &opts.frames_dir;
        std::fs::create_dir_all(frames_dir).map_err(|e| RenderError::io(frames_dir, e))?;
        self.write_sequence(
            count,
            &mut scene,
            camera,
            opts,
            frames_dir,
            opts.gif.as_deref(),
            &mut progress,
        )?;
        Ok(SequenceOutput {
            frames: (0..count)
                .map(|i| frames_dir.join(frame_name(i, count)))
                .collect(),
            gif: opts.gif.clone(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn write_sequence(
        &mut self,
        count: usize,
        scenes: &mut SceneSource<'_>,
        camera: &Camera,
        opts: &SequenceOptions,
        dir: &Path,
        gif_path: Option<&Path>,
        progress: &mut impl FnMut(usize) -> ControlFlow<()>,
    ) -> Result<()> {
        let workers = if opts.workers > 0 {
            opts.workers
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get().saturating_sub(1).max(1))
        };
        // A second device opens on a thread of its own while the GIF
        // palette's frames are drawn.
        let opening = self.open_second(count, opts.devices)?;
        // The palette's frames, drawn first, are kept to be written in turn;
        // the palette learns from them on a thread of its own while the
        // other frames are drawn, and what needs it waits for it.
        let palette_frames = match gif_path {
            Some(_) => self.palette_frames(count, scenes, camera).map(Some),
            None => Ok(None),
        };
        // Asked for, the second device is waited for (its error is the
        // run's). Left to the renderer, one still opening takes its turns
        // from the frame after it is open, and the first device draws until
        // then (without a GIF there are no palette frames to open beside).
        let mut opening = match opening {
            Some(handle)
                if opts.devices == 2 || handle.is_finished() || palette_frames.is_err() =>
            {
                self.take_second(Some(handle), opts.devices)?;
                None
            }
            opening => opening,
        };
        let (learn_from, mut drawn) = match palette_frames? {
            Some((shown, drawn)) => (Some(shown), drawn),
            None => (None, Vec::new()),
        };
        let both = opts.devices != 1 && self.second.is_some();
        let palette = OnceLock::new();
        let encoder = FrameEncoder {
            count,
            camera,
            dir,
            png: opts.png,
            gif: learn_from.is_some().then_some((opts.fps, &palette)),
            video: opts.video.is_some(),
        };
        let mut video = match &opts.video {
            Some(v) => Some(crate::video::VideoWriter::start(
                v,
                self.opts.width,
                self.opts.height,
                opts.fps,
            )?),
            None => None,
        };
        let gif = match gif_path {
            Some(path) => Some(GifTarget::open(path, self.opts.width, self.opts.height)?),
            None => None,
        };
        let bg = self.opts.background;
        let background = [0, 1, 2].map(|i| (bg[i].clamp(0.0, 1.0) * 255.0).round() as u8);
        let failed = AtomicBool::new(false);
        let (job_tx, job_rx) = mpsc::sync_channel::<Job>(2 * workers);
        let job_rx = Arc::new(Mutex::new(job_rx));
        let (done_tx, done_rx) = mpsc::channel::<Result<Done>>();
        let written = std::thread::scope(|s| -> Result<()> {
            if let Some(shown) = learn_from {
                let palette = &palette;
                s.spawn(move || {
                    // Set whatever happens, so that nothing waits for ever:
                    // `None` if training panicked.
                    let trained = std::panic::catch_unwind(|| {
                        GifPalette::train(&shown.iter().collect::<Vec<_>>(), background)
                    });
                    let _ = palette.set(trained.ok());
                });
            }
            for _ in 0..workers {
                let (job_rx, done_tx) = (Arc::clone(&job_rx), done_tx.clone());
                let (failed, encoder) = (&failed, &encoder);
                s.spawn(move || encoder.serve(&job_rx, &done_tx, failed));
            }
            drop(done_tx);
            // The GIF is written as frames arrive, in order (its memory stays
            // flat in the number of frames); a writer thread takes them.
            let gif = gif.map(|target| (target, &palette));
            let writer = s.spawn(|| collect(done_rx, gif, video.as_mut(), &failed));
            let render_error = self.feed(
                (count, both, &mut opening),
                scenes,
                camera,
                &mut drawn,
                (&job_tx, &failed),
                progress,
            );
            drop(job_tx);
            let written = writer.join().unwrap_or_else(|_| {
                Err(RenderError::Device("the GIF writer thread panicked".into()))
            });
            match (render_error, written) {
                (Some(e), _) | (None, Err(e)) => Err(e),
                (None, Ok(())) => Ok(()),
            }
        });
        // One still opening when the frames ran out is kept for later
        // sequences (left to the renderer, a failure only means one device).
        self.take_second(opening, 0)?;
        written?;
        if let Some(v) = video {
            v.finish()?;
        }
        Ok(())
    }

    /// The first, middle and last frames, for the GIF's palette to learn
    /// from: with their text, and as drawn (no text yet), to be written in
    /// turn rather than drawn again.
    fn palette_frames(
        &mut self,
        count: usize,
        scenes: &mut SceneSource<'_>,
        camera: &Camera,
    ) -> Result<(Vec<Image>, Vec<Job>)> {
        let mut picks = vec![0, count / 2, count.saturating_sub(1)];
        picks.dedup();
        let mut images = Vec::new();
        let mut drawn = Vec::new();
        for &index in picks.iter().filter(|&&k| k < count) {
            let scene = scenes(index)?;
            let image = self.render_raw(&scene, camera)?;
            let mut shown = image.clone();
            annotate(&mut shown, &scene, camera);
            images.push(shown);
            drawn.push(Job {
                index,
                image,
                scene,
            });
        }
        Ok((images, drawn))
    }

    /// Starts opening a second device for a sequence of `count` frames,
    /// where [`SequenceOptions::devices`] asks for one (2) or leaves it to
    /// the adapter (0) and none is open yet. Left to the adapter, one opens
    /// only where it would take at most a quarter of the memory available.
    ///
    /// # Errors
    /// [`RenderError::OutOfMemory`] when one is asked for and the memory
    /// a renderer needs is not available.
    fn open_second(&self, count: usize, devices: usize) -> Result<Option<Opening>> {
        if self.second.is_some() || !matches!(devices, 0 | 2) {
            return Ok(None);
        }
        let (width, height, msaa) = (self.opts.width, self.opts.height, self.opts.msaa);
        let needed = crate::memory::renderer_bytes(width, height, msaa);
        let available = crate::memory::available_bytes();
        if devices == 0 {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let wanted = count >= SECOND_DEVICE_FRAMES
                && self.gpu.cpu_vulkan()
                && cores >= 2
                && available.is_none_or(|a| a / 4 >= needed);
            if !wanted {
                return Ok(None);
            }
        } else if let Some(available) = available
            && needed > available
        {
            return Err(RenderError::OutOfMemory {
                width,
                height,
                needed,
                available,
            });
        }
        let (opts, light) = (self.opts, self.light);
        // A device of its own instance, not a second device on the first
        // one's adapter: lavapipe's devices on one adapter queue their frames
        // to one rasteriser (llvmpipe's, one a screen), where each instance
        // has its own. On the 2.0 GHz Xeon 600 frames took 7.76–7.95 s on
        // one adapter, 6.80–7.14 s on two instances.
        Ok(Some(std::thread::spawn(move || {
            let mut gpu = crate::gpu::Gpu::new(width, height, msaa)?;
            // Only to build the driver's shaders: a device that cannot draw
            // this fails at its first frame of the sequence, with that error.
            let _ = crate::warm_up(&mut gpu, &opts, &light);
            Ok(gpu)
        })))
    }

    /// Keeps the device [`open_second`](Renderer::open_second) opened
    /// (waiting for it) if it is the same adapter drawing the same samples.
    /// When it failed, or is another, the error is returned if a second
    /// device was asked for (`devices` 2); otherwise the frames are drawn on
    /// one device.
    fn take_second(&mut self, opening: Option<Opening>, devices: usize) -> Result<()> {
        let Some(opening) = opening else {
            return Ok(());
        };
        let opened = opening
            .join()
            .unwrap_or_else(|_| {
                Err(RenderError::Device(
                    "opening a second device panicked".into(),
                ))
            })
            .and_then(|gpu| {
                if gpu.summary() == self.gpu.summary() && gpu.samples() == self.gpu.samples() {
                    Ok(gpu)
                } else {
                    Err(RenderError::Device(format!(
                        "a second device opened {} ({}) with {} samples a pixel, \
                         not {} ({}) with {}",
                        gpu.summary().name,
                        gpu.summary().backend,
                        gpu.samples(),
                        self.gpu.summary().name,
                        self.gpu.summary().backend,
                        self.gpu.samples()
                    )))
                }
            });
        match opened {
            Ok(gpu) => self.second = Some(gpu),
            Err(e) if devices == 2 => return Err(e),
            Err(_) => {}
        }
        Ok(())
    }

    /// Renders each scene (taking those in `drawn`, already drawn, as they
    /// are) and hands it to the encoders, calling `progress`; stops at the
    /// first render error (returned) or when an encoder failed.
    ///
    /// Frame `i + 1` is made and submitted before frame `i` is read back, so
    /// the renderer's threads draw one while this thread reads the other
    /// and makes the next scene. With `both` devices, frames go to each in
    /// turn and frame `i` is read once frame `i + 2` is submitted: each
    /// device then has a frame to draw while this thread reads. A second
    /// device still `opening` joins once it is open.
    fn feed(
        &mut self,
        (count, mut both, opening): (usize, bool, &mut Option<Opening>),
        scenes: &mut SceneSource<'_>,
        camera: &Camera,
        drawn: &mut Vec<Job>,
        (jobs, failed): (&mpsc::SyncSender<Job>, &AtomicBool),
        progress: &mut impl FnMut(usize) -> ControlFlow<()>,
    ) -> Option<RenderError> {
        // Frames in flight while the oldest is read: one a device, and one
        // more on the first (each device has two readback slots). This
        // relies on the frames going to the devices in turn.
        let mut ahead = if both { 2 } else { 1 };
        let mut drawing: VecDeque<(usize, Scene, Drawing)> = VecDeque::with_capacity(3);
        let mut on_second = false;
        for i in 0..=count {
            if failed.load(Ordering::Relaxed) {
                return None;
            }
            if opening.as_ref().is_some_and(|h| h.is_finished()) {
                // Left to the renderer: an error only means one device.
                let _ = self.take_second(opening.take(), 0);
                if self.second.is_some() {
                    // The first device drew every frame so far and has at
                    // most one in flight, so either may take the next: the
                    // second, which has none.
                    (both, ahead, on_second) = (true, 2, true);
                }
            }
            let next = if i == count {
                Ok(None)
            } else if let Some(at) = drawn.iter().position(|job| job.index == i) {
                let job = drawn.swap_remove(at);
                Ok(Some((i, job.scene, Drawing::Done(job.image))))
            } else {
                // `submit_raw_on` validates the scene.
                scenes(i).and_then(|scene| {
                    let frame = self.submit_raw_on(both && on_second, &scene, camera)?;
                    on_second = !on_second;
                    Ok(Some((i, scene, Drawing::InFlight(frame))))
                })
            };
            // A bad next scene still lets the frames before it be written, as without the overlap.
            let (next, error) = match next {
                Ok(next) => (next, None),
                Err(e) => (None, Some(e)),
            };
            drawing.extend(next);
            let last = i == count || error.is_some();
            while drawing.len() > ahead || (last && !drawing.is_empty()) {
                let Some((index, scene, frame)) = drawing.pop_front() else {
                    break;
                };
                let image = match frame {
                    Drawing::Done(image) => image,
                    Drawing::InFlight(frame) => match self.read_raw(frame) {
                        Ok(image) => image,
                        Err(e) => return Some(e),
                    },
                };
                if jobs
                    .send(Job {
                        index,
                        image,
                        scene,
                    })
                    .is_err()
                {
                    return None;
                }
                if progress(index + 1).is_break() {
                    return Some(RenderError::Cancelled);
                }
            }
            if error.is_some() {
                return error;
            }
        }
        None
    }
}

/// What the encoder threads share: the frame count, the camera (for text), where and how to write.
struct FrameEncoder<'a> {
    count: usize,
    camera: &'a Camera,
    dir: &'a Path,
    png: PngCompression,
    /// The GIF's frame rate, frames/s, and palette (`None` if training it
    /// failed; set before long), when a GIF is written.
    gif: Option<(f64, &'a OnceLock<Option<GifPalette>>)>,
    /// Whether frames go on to the video.
    video: bool,
}

/// An encoded frame: its index, its GIF frame, and the image for the video.
type Done = (usize, Option<GifFrame>, Option<Image>);

impl FrameEncoder<'_> {
    /// An encoder thread: takes rendered frames until the queue closes.
    fn serve(
        &self,
        jobs: &Mutex<mpsc::Receiver<Job>>,
        done: &mpsc::Sender<Result<Done>>,
        failed: &AtomicBool,
    ) {
        let mut cache = Vec::new();
        loop {
            let job = match jobs.lock() {
                Ok(rx) => rx.recv(),
                Err(_) => return,
            };
            let Ok(job) = job else { return };
            let r = self.encode(job, &mut cache);
            if r.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            if done.send(r).is_err() {
                return;
            }
        }
    }

    /// Draws a frame's text, writes its PNG and, for the GIF, its palette frame.
    fn encode(&self, mut job: Job, cache: &mut Vec<u16>) -> Result<Done> {
        annotate(&mut job.image, &job.scene, self.camera);
        let path = self.dir.join(frame_name(job.index, self.count));
        let file = std::fs::File::create(&path).map_err(|e| RenderError::io(&path, e))?;
        job.image
            .write_png(std::io::BufWriter::new(file), self.png)?;
        let gif = match self.gif {
            Some((fps, palette)) => Some(GifFrame {
                indices: trained(palette)?.indices(&job.image, cache),
                delay: gif_delay(job.index, fps),
            }),
            None => None,
        };
        let image = self.video.then_some(job.image);
        Ok((job.index, gif, image))
    }
}

/// The GIF's palette, once trained (waiting for it until then).
fn trained(palette: &OnceLock<Option<GifPalette>>) -> Result<&GifPalette> {
    palette.wait().as_ref().ok_or_else(|| RenderError::Encode {
        what: "GIF",
        message: "training its palette failed".into(),
    })
}

/// Takes the encoders' results; hands GIF frames to `gif` (its file and
/// its palette, once trained) and images to `video` in frame order as
/// they become ready (a few wait at most: the encoders run a few frames
/// ahead), and finishes the GIF. The first error wins; an error sets
/// `failed` so the renderer stops.
fn collect(
    done: mpsc::Receiver<Result<Done>>,
    gif: Option<(GifTarget, &OnceLock<Option<GifPalette>>)>,
    mut video: Option<&mut crate::video::VideoWriter>,
    failed: &AtomicBool,
) -> Result<()> {
    let gif = gif.map(|(target, palette)| trained(palette).and_then(|p| target.start(p)));
    let (mut gif, mut first_error) = match gif {
        Some(Ok(g)) => (Some(g), None),
        Some(Err(e)) => {
            failed.store(true, Ordering::Relaxed);
            (None, Some(e))
        }
        None => (None, None),
    };
    let mut waiting = std::collections::BTreeMap::new();
    let mut next = 0usize;
    for r in done {
        match r {
            Ok((i, f, img)) => {
                waiting.insert(i, (f, img));
                while let Some((f, img)) = waiting.remove(&next) {
                    if first_error.is_none() {
                        let step = || -> Result<()> {
                            if let (Some(g), Some(f)) = (gif.as_mut(), f) {
                                g.write(f)?;
                            }
                            if let (Some(v), Some(img)) = (video.as_deref_mut(), img) {
                                v.write(&img)?;
                            }
                            Ok(())
                        };
                        if let Err(e) = step() {
                            failed.store(true, Ordering::Relaxed);
                            first_error = Some(e);
                        }
                    }
                    next += 1;
                }
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    match (first_error, gif) {
        (Some(e), _) => Err(e),
        (None, Some(g)) => g.finish(),
        (None, None) => Ok(()),
    }
}

/// A GIF's file, made before the frames are drawn (so that a GIF that
/// cannot be written stops the run first), and its size; its header, which
/// holds the palette, is written once the palette is trained.
struct GifTarget {
    file: std::fs::File,
    path: PathBuf,
    width: u32,
    height: u32,
}

impl GifTarget {
    fn open(path: &Path, width: u32, height: u32) -> Result<Self> {
        if width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
            return Err(RenderError::Encode {
                what: "GIF",
                message: format!("{width} × {height} px exceeds GIF's 65535 px sides"),
            });
        }
        let file = std::fs::File::create(path).map_err(|e| RenderError::io(path, e))?;
        Ok(GifTarget {
            file,
            path: path.to_path_buf(),
            width,
            height,
        })
    }

    /// Writes the header with `palette`: the GIF, ready for its frames.
    fn start(self, palette: &GifPalette) -> Result<GifWriter> {
        let GifTarget {
            file,
            path,
            width,
            height,
        } = self;
        let mut enc = gif::Encoder::new(
            std::io::BufWriter::new(file),
            width as u16,
            height as u16,
            &palette.rgb,
        )
        .map_err(gif_err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        Ok(GifWriter {
            enc,
            path,
            width: width as usize,
            height: height as usize,
            shown: None,
            lzw: crate::lzw::Lzw::new(),
            encoded: Vec::new(),
        })
    }
}

/// An animated GIF being written frame by frame.
struct GifWriter {
    enc: gif::Encoder<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
    width: usize,
    height: usize,
    /// The indices on screen after the frames written so far.
    shown: Option<Vec<u8>>,
    /// The compressor, kept with its table from frame to frame.
    lzw: crate::lzw::Lzw,
    /// A frame's compressed data, its buffer kept from frame to frame.
    encoded: Vec<u8>,
}

fn gif_err(e: gif::EncodingError) -> RenderError {
    RenderError::Encode {
        what: "GIF",
        message: e.to_string(),
    }
}

impl GifWriter {
    /// Writes `frame` as the part of it that differs from what is on screen
    /// (see [`changed_part`]), each frame kept on screen under the next.
    fn write(&mut self, frame: GifFrame) -> Result<()> {
        let mut out = match &self.shown {
            None => gif::Frame {
                width: self.width as u16,
                height: self.height as u16,
                buffer: Cow::Borrowed(&frame.indices),
                ..gif::Frame::default()
            },
            Some(shown) => changed_part(shown, &frame.indices, self.width, self.height),
        };
        out.delay = frame.delay;
        out.dispose = gif::DisposalMethod::Keep;
        self.encoded.clear();
        self.lzw.encode(&out.buffer, &mut self.encoded);
        out.buffer = Cow::Borrowed(&self.encoded);
        self.enc
            .write_lzw_pre_encoded_frame(&out)
            .map_err(gif_err)?;
        drop(out);
        self.shown = Some(frame.indices);
        Ok(())
    }

    fn finish(self) -> Result<()> {
        let path = self.path;
        let mut w = self.enc.into_inner().map_err(gif_err)?;
        std::io::Write::flush(&mut w).map_err(|e| RenderError::io(&path, e))
    }
}

/// The smallest rectangle holding every pixel where `next` differs from
/// `shown` (both `width` × `height` palette indices), with the pixels inside
/// it that do not differ marked [`GifPalette::UNCHANGED`], the frame's
/// transparent index: drawn over `shown`, it shows exactly `next`. A frame
/// that changes nothing is one transparent pixel. Long runs of the one index
/// compress well, and only the rectangle is encoded.
fn changed_part<'a>(shown: &[u8], next: &[u8], width: usize, height: usize) -> gif::Frame<'a> {
    let differs = |y: usize| {
        let row = y * width..(y + 1) * width;
        shown[row.clone()] != next[row]
    };
    let top = (0..height).find(|&y| differs(y));
    let Some(top) = top else {
        return gif::Frame {
            width: 1,
            height: 1,
            buffer: Cow::Owned(vec![GifPalette::UNCHANGED]),
            transparent: Some(GifPalette::UNCHANGED),
            ..gif::Frame::default()
        };
    };
    let bottom = (top..height).rev().find(|&y| differs(y)).unwrap_or(top);
    let (mut left, mut right) = (width, 0);
    for y in top..=bottom {
        let row = y * width;
        let same = |x: &usize| shown[row + x] == next[row + x];
        if let Some(l) = (0..left).find(|x| !same(x)) {
            left = l;
        }
        if let Some(r) = (right..width).rev().find(|x| !same(x)) {
            right = r;
        }
    }
    let (w, h) = (right.max(left) + 1 - left, bottom + 1 - top);
    let mut buffer = Vec::with_capacity(w * h);
    for y in top..=bottom {
        let at = y * width + left..y * width + left + w;
        buffer.extend(
            shown[at.clone()]
                .iter()
                .zip(&next[at])
                .map(|(s, n)| if s == n { GifPalette::UNCHANGED } else { *n }),
        );
    }
    gif::Frame {
        left: left as u16,
        top: top as u16,
        width: w as u16,
        height: h as u16,
        buffer: Cow::Owned(buffer),
        transparent: Some(GifPalette::UNCHANGED),
        ..gif::Frame::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{RenderOptions, Solid};
    use nalgebra::{Isometry3, Point3};

    /// `n` frames of a box moving across the view, each with its own text.
    fn moving(n: usize) -> (Vec<Scene>, Camera) {
        let cam = Camera::look_at(Point3::new(0.0, -10.0, 0.0), Point3::origin());
        let scenes = (0..n)
            .map(|i| Scene {
                solids: vec![Solid::cuboid(
                    Isometry3::translation(-3.0 + 0.3 * i as f64, 0.0, 0.2 * i as f64 - 2.0),
                    [0.8, 0.8, 0.8],
                    [0.2, 0.4, 0.9, 1.0],
                )],
                overlay: Some(format!("frame {}", i + 1)),
                ..Scene::default()
            })
            .collect();
        (scenes, cam)
    }

    /// `f`'s result, run on a thread of its own; a panic if it has not
    /// finished in two minutes. A mistake in how far ahead `feed` reads
    /// (more frames in flight on a device than it has readback slots)
    /// hangs instead of failing, so the tests of two devices watch the
    /// time: each takes a second or two here.
    fn within<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        let run = std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        match rx.recv_timeout(std::time::Duration::from_secs(120)) {
            Ok(v) => v,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                panic!(
                    "the sequence did not finish in 120 s: more frames in flight than readback slots?"
                )
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match run.join() {
                Err(panic) => std::panic::resume_unwind(panic),
                Ok(()) => unreachable!("the thread ended without sending its result"),
            },
        }
    }

    /// Every file of a folder, by name.
    fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut all: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                let name = e.file_name().into_string().unwrap();
                (name, std::fs::read(e.path()).unwrap())
            })
            .collect();
        all.sort();
        all
    }

    #[test]
    fn on_two_devices_every_other_frame_is_drawn_on_each_and_the_files_are_one_devices() {
        let size = RenderOptions {
            width: 96,
            height: 64,
            ..RenderOptions::default()
        };
        let (scenes, cam) = moving(20);
        let dir = tempfile::tempdir().unwrap();
        let mut written = Vec::new();
        for devices in [1, 2] {
            let out = dir.path().join(format!("on{devices}"));
            let opts = SequenceOptions {
                gif: Some(out.join("anim.gif")),
                devices,
                ..SequenceOptions::new(out.join("frames"))
            };
            let scenes = scenes.clone();
            let (r, seen) = within(move || {
                let mut r = Renderer::new(size).unwrap();
                let mut seen = Vec::new();
                r.render_sequence(&scenes, &cam, &opts, |n| {
                    seen.push(n);
                    ControlFlow::Continue(())
                })
                .unwrap();
                (r, seen)
            });
            assert_eq!(seen, (1..=20).collect::<Vec<_>>());
            assert_eq!(r.devices(), devices);
            // The GIF palette's three frames are drawn first, on the first
            // device, while the second opens and draws its warm-up frame;
            // the other 17 in turn, the first device first.
            let second = r.second.as_ref().map_or(0, |g| g.submitted);
            let expected = if devices == 1 {
                (20, 0)
            } else {
                (3 + 9, 1 + 8)
            };
            assert_eq!((r.gpu.submitted, second), expected);
            written.push((
                files(&out.join("frames")),
                std::fs::read(out.join("anim.gif")).unwrap(),
            ));
        }
        assert_eq!(written[0].0.len(), 20);
        assert!(
            written[0] == written[1],
            "two devices wrote other files than one"
        );
        // Each frame is its own: no two in a row the same.
        assert!(written[0].0.windows(2).all(|w| w[0].1 != w[1].1));
    }

    #[test]
    fn left_to_the_renderer_a_second_device_joins_while_the_first_draws() {
        // Without a GIF there are no palette frames to open the second
        // device beside: the first draws until it is open. The scenes come
        // slowly (5 ms each), so that it opens during the sequence; how
        // many frames each device drew depends on the machine's speed, so
        // it is printed, not asserted.
        let size = RenderOptions {
            width: 96,
            height: 64,
            ..RenderOptions::default()
        };
        let n = 60;
        let (scenes, cam) = moving(n);
        let dir = tempfile::tempdir().unwrap();
        let mut written = Vec::new();
        for devices in [1, 0] {
            let out = dir.path().join(format!("on{devices}"));
            let opts = SequenceOptions {
                devices,
                ..SequenceOptions::new(out.clone())
            };
            let scenes = scenes.clone();
            let (r, seen) = within(move || {
                let mut r = Renderer::new(size).unwrap();
                let mut seen = Vec::new();
                r.render_sequence_from(
                    n,
                    |k| {
                        std::thread::sleep(std::time::Duration::from_millis(5));
                        Ok(scenes[k].clone())
                    },
                    &cam,
                    &opts,
                    |k| {
                        seen.push(k);
                        ControlFlow::Continue(())
                    },
                )
                .unwrap();
                (r, seen)
            });
            assert_eq!(seen, (1..=n).collect::<Vec<_>>());
            let second = r.second.as_ref().map_or(0, |g| g.submitted);
            let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
            if devices == 0 && r.gpu.cpu_vulkan() && cores >= 2 {
                // Every frame once, on one device or the other, and the
                // second's warm-up frame; it stays open.
                assert_eq!(r.devices(), 2);
                assert_eq!(r.gpu.submitted + second, n + 1);
                println!("first {}, second {second}", r.gpu.submitted);
            } else {
                assert_eq!((r.devices(), r.gpu.submitted, second), (1, n, 0));
            }
            written.push(files(&out));
        }
        assert_eq!(written[0].len(), n);
        assert!(
            written[0] == written[1],
            "the second device wrote other files"
        );
    }

    #[test]
    fn a_trained_palette_keeps_the_background_and_stays_close() {
        // A shaded blue box on a grey background: a few hundred colours.
        let bg = [245u8, 246, 249];
        let (w, h) = (200u32, 100u32);
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let c = if (50..150).contains(&x) && (20..80).contains(&y) {
                    [20 + (x / 2) as u8, 60 + (y / 2) as u8, 200 - (x / 4) as u8]
                } else {
                    bg
                };
                rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        let img = Image {
            width: w,
            height: h,
            rgba,
        };
        let p = GifPalette::train(&[&img], bg);
        let mut cache = Vec::new();
        let idx = p.indices(&img, &mut cache);
        let mut err = 0u64;
        for (px, &k) in img.rgba.chunks_exact(4).zip(&idx) {
            let q = &p.rgb[3 * usize::from(k)..3 * usize::from(k) + 3];
            if px[..3] == bg {
                assert_eq!(k, GifPalette::BACKGROUND);
                assert_eq!(q, &bg);
            }
            err += (0..3).map(|i| u64::from(px[i].abs_diff(q[i]))).sum::<u64>();
        }
        let mean = err as f64 / (3.0 * f64::from(w * h));
        assert!(mean < 1.5, "mean channel error {mean}");
    }

    /// Each pixel's index is its colour cell's centre's nearest entry (the
    /// background its own), however the colours run: alone, in runs, the
    /// background between them and in stretches, one cell's colours side by side.
    #[test]
    fn indices_are_each_colour_cells_nearest_entry() {
        let bg = [250u8, 249, 246];
        let mut next = crate::test_bytes(12345);
        let mut rgba = Vec::new();
        // Not a multiple of four pixels.
        for i in 0..39_999usize {
            // Stretches of the background alone, aligned and not.
            let c = match i % 7 {
                _ if i < 999 || (i / 13) % 5 == 0 => bg,
                // And of a colour one off it.
                _ if (i / 11) % 9 == 4 => [bg[0], bg[1], bg[2] ^ 1],
                0 | 1 => bg,
                2 => [next(), next(), next()],
                // A run of one colour, then its cell's neighbour, then one off the background.
                3 | 4 => [40, 90, 200],
                5 => [41, 91, 201],
                _ => [bg[0], bg[1], bg[2] ^ 1],
            };
            rgba.extend_from_slice(&[c[0], c[1], c[2], next()]);
        }
        let img = Image {
            width: 3,
            height: 13_333,
            rgba,
        };
        let p = GifPalette::train(&[&img], bg);
        let shift = 8 - CELL_BITS;
        let half = 1u8 << (shift - 1);
        let expected: Vec<u8> = img
            .rgba
            .chunks_exact(4)
            .map(|px| {
                if px[..3] == bg {
                    GifPalette::BACKGROUND
                } else {
                    p.nearest([px[0], px[1], px[2]].map(|v| ((v >> shift) << shift) | half))
                }
            })
            .collect();
        let mut cache = Vec::new();
        assert_eq!(p.indices(&img, &mut cache), expected);
        // Again with the cache filled.
        assert_eq!(p.indices(&img, &mut cache), expected);
        assert!(expected.iter().any(|&k| k != GifPalette::BACKGROUND));
    }

    /// Drawn over the frame before, the changed part shows the next frame
    /// exactly, whatever changed: nothing, one pixel, a corner, everything.
    #[test]
    fn a_changed_part_over_the_frame_before_shows_the_next() {
        let (w, h) = (13usize, 7usize);
        let shown: Vec<u8> = (0..w * h).map(|i| (i * 7 % 250) as u8).collect();
        let mut cases = vec![shown.clone()];
        for changed in [
            vec![0],
            vec![w * h - 1],
            vec![3 * w + 5],
            vec![w + 2, 5 * w + 9],
        ] {
            let mut next = shown.clone();
            for i in changed {
                next[i] = 253 - next[i] % 100;
            }
            cases.push(next);
        }
        cases.push(shown.iter().map(|v| 250 - v).collect());
        for next in cases {
            let part = changed_part(&shown, &next, w, h);
            assert_eq!(part.transparent, Some(GifPalette::UNCHANGED));
            let (l, t) = (usize::from(part.left), usize::from(part.top));
            let (pw, ph) = (usize::from(part.width), usize::from(part.height));
            assert!(l + pw <= w && t + ph <= h && part.buffer.len() == pw * ph);
            let mut screen = shown.clone();
            for (i, &v) in part.buffer.iter().enumerate() {
                if v != GifPalette::UNCHANGED {
                    screen[(t + i / pw) * w + l + i % pw] = v;
                }
            }
            assert_eq!(screen, next);
            if next == shown {
                assert_eq!((pw, ph), (1, 1));
            } else {
                // The rectangle is the tightest: each edge row and column holds a change.
                let changes = |x: usize, y: usize| shown[y * w + x] != next[y * w + x];
                assert!(
                    (l..l + pw).any(|x| changes(x, t))
                        && (l..l + pw).any(|x| changes(x, t + ph - 1))
                );
                assert!(
                    (t..t + ph).any(|y| changes(l, y))
                        && (t..t + ph).any(|y| changes(l + pw - 1, y))
                );
            }
        }
    }

    #[test]
    fn gif_delays_add_up_to_the_duration() {
        for fps in [30.0, 24.0, 25.0, 7.0, 50.0] {
            let n = 97;
            let total: u32 = (0..n).map(|k| u32::from(gif_delay(k, fps))).sum();
            assert_eq!(f64::from(total), (100.0 * n as f64 / fps).round(), "{fps}");
        }
        assert_eq!(
            (0..6).map(|k| gif_delay(k, 30.0)).collect::<Vec<_>>(),
            [3, 4, 3, 3, 4, 3]
        );
        assert!((0..10).all(|k| gif_delay(k, 100.0) == 2));
    }

    #[test]
    fn frame_names_sort_in_order() {
        assert_eq!(frame_name(7, 60), "frame_0007.png");
        assert_eq!(frame_name(12345, 20000), "frame_12345.png");
    }
}
