//! Frame sequences: PNG files written by encoder threads while the GPU renders
//! the next frames, plus an animated GIF. The renderer writes where it is told;
//! writing aside and committing the set is the caller's (the application's) job.

use std::borrow::Cow;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};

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
    /// PNG compression. Default [`PngCompression::Fast`].
    pub png: PngCompression,
    /// Encoder threads; 0 (default) means one per core beyond the first, at least one.
    pub workers: usize,
}

impl SequenceOptions {
    /// Frames into `frames_dir`, no GIF, 30 frames/s, fast PNG.
    pub fn new(frames_dir: impl Into<PathBuf>) -> Self {
        SequenceOptions {
            frames_dir: frames_dir.into(),
            gif: None,
            fps: 30.0,
            png: PngCompression::Fast,
            workers: 0,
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

/// The fixed GIF palette: 6 levels of red × 7 of green × 6 of blue (252 colours).
/// Boxes are flat-shaded, so a frame holds few colours and a fixed palette
/// costs a lookup per pixel instead of a quantiser run per frame.
const LEVELS: [u32; 3] = [6, 7, 6];

fn gif_palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..LEVELS[0] {
        for g in 0..LEVELS[1] {
            for b in 0..LEVELS[2] {
                for (v, n) in [(r, LEVELS[0]), (g, LEVELS[1]), (b, LEVELS[2])] {
                    p.push((v * 255 / (n - 1)) as u8);
                }
            }
        }
    }
    p.resize(256 * 3, 0);
    p
}

fn gif_indices(img: &Image) -> Vec<u8> {
    let q = |v: u8, n: u32| (u32::from(v) * (n - 1) + 127) / 255;
    img.rgba
        .chunks_exact(4)
        .map(|px| {
            ((q(px[0], LEVELS[0]) * LEVELS[1] + q(px[1], LEVELS[1])) * LEVELS[2]
                + q(px[2], LEVELS[2])) as u8
        })
        .collect()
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

/// One encoded GIF frame, ready for the writer.
type GifFrame = gif::Frame<'static>;

struct Job {
    index: usize,
    image: Image,
    scene_index: usize,
}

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
        mut progress: impl FnMut(usize) -> ControlFlow<()>,
    ) -> Result<SequenceOutput> {
        for s in scenes {
            s.validate()?;
        }
        camera.validate()?;
        if !(opts.fps.is_finite() && opts.fps > 0.0 && opts.fps <= 100.0) {
            return Err(RenderError::InvalidScene {
                what: "fps".into(),
                value: opts.fps,
                allowed: "a frame rate in (0, 100] frames/s",
            });
        }
        let frames_dir = &opts.frames_dir;
        std::fs::create_dir_all(frames_dir).map_err(|e| RenderError::io(frames_dir, e))?;
        self.write_sequence(
            scenes,
            camera,
            opts,
            frames_dir,
            opts.gif.as_deref(),
            &mut progress,
        )?;
        Ok(SequenceOutput {
            frames: (0..scenes.len())
                .map(|i| frames_dir.join(frame_name(i, scenes.len())))
                .collect(),
            gif: opts.gif.clone(),
        })
    }

    fn write_sequence(
        &mut self,
        scenes: &[Scene],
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
        let encoder = FrameEncoder {
            scenes,
            camera,
            dir,
            png: opts.png,
            gif_fps: gif_path.is_some().then_some(opts.fps),
        };
        let failed = AtomicBool::new(false);
        let (job_tx, job_rx) = mpsc::sync_channel::<Job>(2 * workers);
        let job_rx = Arc::new(Mutex::new(job_rx));
        let (done_tx, done_rx) = mpsc::channel::<Result<(usize, Option<GifFrame>)>>();
        std::thread::scope(|s| -> Result<()> {
            for _ in 0..workers {
                let (job_rx, done_tx) = (Arc::clone(&job_rx), done_tx.clone());
                let (failed, encoder) = (&failed, &encoder);
                s.spawn(move || encoder.serve(&job_rx, &done_tx, failed));
            }
            drop(done_tx);
            let render_error = self.feed(scenes, camera, &job_tx, &failed, progress);
            drop(job_tx);
            let gif_frames = collect(done_rx, scenes.len(), render_error)?;
            if let Some(path) = gif_path {
                write_gif(path, &gif_frames, self.opts.width, self.opts.height)?;
            }
            Ok(())
        })
    }

    /// Renders each scene and hands it to the encoders, calling `progress`;
    /// stops at the first render error (returned) or when an encoder failed.
    fn feed(
        &mut self,
        scenes: &[Scene],
        camera: &Camera,
        jobs: &mpsc::SyncSender<Job>,
        failed: &AtomicBool,
        progress: &mut impl FnMut(usize) -> ControlFlow<()>,
    ) -> Option<RenderError> {
        for (i, scene) in scenes.iter().enumerate() {
            if failed.load(Ordering::Relaxed) {
                return None;
            }
            match self.render_raw(scene, camera) {
                Ok(image) => {
                    let job = Job {
                        index: i,
                        image,
                        scene_index: i,
                    };
                    if jobs.send(job).is_err() {
                        return None;
                    }
                    if progress(i + 1).is_break() {
                        return Some(RenderError::Cancelled);
                    }
                }
                Err(e) => return Some(e),
            }
        }
        None
    }
}

/// What the encoder threads share: the scenes (for their text), where and how to write.
struct FrameEncoder<'a> {
    scenes: &'a [Scene],
    camera: &'a Camera,
    dir: &'a Path,
    png: PngCompression,
    /// The GIF's frame rate, frames/s, when a GIF is written.
    gif_fps: Option<f64>,
}

impl FrameEncoder<'_> {
    /// An encoder thread: takes rendered frames until the queue closes.
    fn serve(
        &self,
        jobs: &Mutex<mpsc::Receiver<Job>>,
        done: &mpsc::Sender<Result<(usize, Option<GifFrame>)>>,
        failed: &AtomicBool,
    ) {
        loop {
            let job = match jobs.lock() {
                Ok(rx) => rx.recv(),
                Err(_) => return,
            };
            let Ok(job) = job else { return };
            let r = self.encode(job);
            if r.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            if done.send(r).is_err() {
                return;
            }
        }
    }

    /// Draws a frame's text, writes its PNG and, for the GIF, its palette frame.
    fn encode(&self, mut job: Job) -> Result<(usize, Option<GifFrame>)> {
        annotate(&mut job.image, &self.scenes[job.scene_index], self.camera);
        let path = self.dir.join(frame_name(job.index, self.scenes.len()));
        let file = std::fs::File::create(&path).map_err(|e| RenderError::io(&path, e))?;
        job.image
            .write_png(std::io::BufWriter::new(file), self.png)?;
        let gif = self.gif_fps.map(|fps| {
            let delay = gif_delay(job.index, fps);
            let mut frame = gif::Frame {
                width: job.image.width as u16,
                height: job.image.height as u16,
                buffer: Cow::Owned(gif_indices(&job.image)),
                delay,
                ..gif::Frame::default()
            };
            frame.make_lzw_pre_encoded();
            frame
        });
        Ok((job.index, gif))
    }
}

/// Gathers the encoders' results in frame order; the first error (the render's first) wins.
fn collect(
    done: mpsc::Receiver<Result<(usize, Option<GifFrame>)>>,
    total: usize,
    render_error: Option<RenderError>,
) -> Result<Vec<Option<GifFrame>>> {
    let mut gif_frames: Vec<Option<GifFrame>> = (0..total).map(|_| None).collect();
    let mut first_error = render_error;
    for r in done {
        match r {
            Ok((i, f)) => gif_frames[i] = f,
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    match first_error {
        Some(e) => Err(e),
        None => Ok(gif_frames),
    }
}

fn write_gif(path: &Path, frames: &[Option<GifFrame>], width: u32, height: u32) -> Result<()> {
    let enc_err = |e: gif::EncodingError| RenderError::Encode {
        what: "GIF",
        message: e.to_string(),
    };
    if width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
        return Err(RenderError::Encode {
            what: "GIF",
            message: format!("{width} × {height} px exceeds GIF's 65535 px sides"),
        });
    }
    let file = std::fs::File::create(path).map_err(|e| RenderError::io(path, e))?;
    let palette = gif_palette();
    let mut enc = gif::Encoder::new(
        std::io::BufWriter::new(file),
        width as u16,
        height as u16,
        &palette,
    )
    .map_err(enc_err)?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(enc_err)?;
    for f in frames.iter().flatten() {
        enc.write_lzw_pre_encoded_frame(f).map_err(enc_err)?;
    }
    let mut w = enc.into_inner().map_err(enc_err)?;
    std::io::Write::flush(&mut w).map_err(|e| RenderError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_indices_round_trip_palette_colours() {
        let p = gif_palette();
        let img = Image {
            width: 252,
            height: 1,
            rgba: p[..252 * 3]
                .chunks(3)
                .flat_map(|c| [c[0], c[1], c[2], 255])
                .collect(),
        };
        let idx = gif_indices(&img);
        assert_eq!(idx, (0..252).map(|i| i as u8).collect::<Vec<_>>());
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
