//! Video files: the frames piped, in order, into `ffmpeg` (found on the
//! `PATH`) as raw RGBA at the animation's exact frame rate.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::error::{RenderError, Result};
use crate::image::Image;

/// A video container and codec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// MP4 with H.264 (`libx264`, yuv420p, CRF 18), plays everywhere.
    Mp4,
    /// WebM with VP9 (`libvpx-vp9`, CRF 32).
    Webm,
}

impl VideoFormat {
    /// Every format, in the order of [`VideoFormat::NAMES`].
    pub const ALL: [VideoFormat; 2] = [VideoFormat::Mp4, VideoFormat::Webm];
    /// The names people type: `mp4`, `webm` (also the file extensions).
    pub const NAMES: [&'static str; 2] = ["mp4", "webm"];

    /// The name and file extension: `mp4` or `webm`.
    pub fn name(self) -> &'static str {
        match self {
            VideoFormat::Mp4 => "mp4",
            VideoFormat::Webm => "webm",
        }
    }

    fn codec_args(self) -> &'static [&'static str] {
        match self {
            VideoFormat::Mp4 => &[
                "-c:v",
                "libx264",
                "-preset",
                "veryfast",
                "-crf",
                "18",
                "-movflags",
                "+faststart",
            ],
            VideoFormat::Webm => &[
                "-c:v",
                "libvpx-vp9",
                "-b:v",
                "0",
                "-crf",
                "32",
                "-deadline",
                "realtime",
                "-cpu-used",
                "8",
            ],
        }
    }
}

/// A video to write with a sequence: where, and in which format.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VideoOptions {
    /// The file to write (its extension should be the format's name).
    pub path: PathBuf,
    /// Container and codec.
    pub format: VideoFormat,
}

/// What to install when ffmpeg is missing.
const FFMPEG_REMEDY: &str = "install ffmpeg (Debian/Ubuntu: `apt-get install ffmpeg`; macOS: `brew install ffmpeg`) so that it is on the PATH, or leave out the video";

/// Whether `ffmpeg` runs (`ffmpeg -version`).
///
/// # Errors
/// [`RenderError::Video`] saying how to get it when it does not.
pub fn check_ffmpeg() -> Result<()> {
    match Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
    {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(RenderError::Video(format!(
            "`ffmpeg -version` failed ({s}); {FFMPEG_REMEDY}"
        ))),
        Err(e) => Err(RenderError::Video(format!(
            "ffmpeg was not found on the PATH ({e}); {FFMPEG_REMEDY}"
        ))),
    }
}

/// An ffmpeg process taking frames on its standard input.
pub(crate) struct VideoWriter {
    child: Child,
    stdin: Option<ChildStdin>,
    path: PathBuf,
}

impl VideoWriter {
    /// Starts ffmpeg for `width` × `height` frames at `fps` into `opts.path`.
    pub(crate) fn start(opts: &VideoOptions, width: u32, height: u32, fps: f64) -> Result<Self> {
        check_ffmpeg()?;
        let mut child = Command::new("ffmpeg")
            .args([
                "-hide_banner",
                "-loglevel",
                "error",
                "-y",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgba",
            ])
            .args([
                "-s",
                &format!("{width}x{height}"),
                "-framerate",
                &format!("{fps}"),
                "-i",
                "-",
            ])
            // yuv420p needs even sides: pad odd ones by a pixel.
            .args([
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                "-pix_fmt",
                "yuv420p",
            ])
            .args(opts.format.codec_args())
            .args(["-r", &format!("{fps}"), "-f", opts.format.name()])
            .arg(&opts.path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                RenderError::Video(format!("cannot start ffmpeg: {e}; {FFMPEG_REMEDY}"))
            })?;
        let stdin = child.stdin.take();
        Ok(VideoWriter {
            child,
            stdin,
            path: opts.path.clone(),
        })
    }

    /// Sends one frame.
    pub(crate) fn write(&mut self, img: &Image) -> Result<()> {
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(RenderError::Video("ffmpeg's input is closed".into()));
        };
        stdin
            .write_all(&img.rgba)
            .map_err(|e| RenderError::Video(format!("ffmpeg stopped taking frames: {e}")))
    }

    /// Closes the input and waits for ffmpeg; its messages on failure.
    pub(crate) fn finish(mut self) -> Result<()> {
        drop(self.stdin.take());
        let out = self
            .child
            .wait_with_output()
            .map_err(|e| RenderError::Video(format!("waiting for ffmpeg: {e}")))?;
        if out.status.success() {
            Ok(())
        } else {
            let text = String::from_utf8_lossy(&out.stderr);
            let tail: String = text
                .chars()
                .rev()
                .take(600)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            Err(RenderError::Video(format!(
                "ffmpeg failed writing {} ({}): {}",
                display(&self.path),
                out.status,
                tail.trim()
            )))
        }
    }
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
