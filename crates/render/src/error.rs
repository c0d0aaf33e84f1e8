//! The one error type of `rprkin-render`.

use std::path::PathBuf;

/// Everything that can go wrong while rendering.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No GPU adapter (hardware or software) was found.
    #[error("no GPU adapter found (backends tried: {backends}): {cause}; remedy: {remedy}")]
    NoAdapter {
        /// The backends wgpu tried (from `WGPU_BACKEND`, or all).
        backends: String,
        /// What wgpu said.
        cause: String,
        /// What to install or set.
        remedy: &'static str,
    },
    /// The image size is zero or larger than the adapter allows.
    #[error("image size {width} × {height} px is invalid: each side must be 1 to {max} px")]
    InvalidSize {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
        /// Largest side the adapter supports, pixels.
        max: u32,
    },
    /// The image has more pixels than the renderer takes (its targets would
    /// need more memory than is sensible to ask for).
    #[error(
        "image size {width} × {height} px is too large: at most {max_pixels} pixels (for example 8192 × 4096)"
    )]
    TooManyPixels {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
        /// Most pixels an image may have.
        max_pixels: u64,
    },
    /// A scene, camera or option held a value that cannot be drawn.
    #[error("invalid scene: {what} = {value}, allowed: {allowed}")]
    InvalidScene {
        /// Which item (for example `box 2 size[0]`).
        what: String,
        /// The offending value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The machine has not the memory a renderer of this size needs (refused
    /// before anything is allocated).
    #[error(
        "not enough memory for {width} × {height} px images: the renderer needs about {needed} bytes, {available} are available; use a smaller size"
    )]
    OutOfMemory {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
        /// Bytes the renderer would need (an estimate).
        needed: u64,
        /// Bytes this process can still allocate.
        available: u64,
    },
    /// The estimate let the renderer through but the adapter could not
    /// allocate its targets and buffers (wgpu's out-of-memory error, caught
    /// as the renderer was made, nothing drawn).
    #[error(
        "not enough memory for {width} × {height} px images: the adapter could not allocate the renderer's targets ({cause}); use a smaller size"
    )]
    DeviceOutOfMemory {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
        /// What wgpu reported.
        cause: String,
    },
    /// Writing the video failed (ffmpeg missing, or it refused the frames).
    #[error("video: {0}")]
    Video(String),
    /// The GPU device failed.
    #[error("GPU device error: {0}")]
    Device(String),
    /// The caller's progress callback asked to stop.
    #[error("the sequence was cancelled")]
    Cancelled,
    /// Writing an output failed; nothing partial is left behind.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Encoding an image failed.
    #[error("cannot encode {what}: {message}")]
    Encode {
        /// `PNG` or `GIF`.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
}

/// Result alias for `rprkin-render`.
pub type Result<T, E = RenderError> = std::result::Result<T, E>;

impl RenderError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RenderError::Io {
            path: path.into(),
            source,
        }
    }
}
