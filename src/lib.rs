//! The `rprkin` application layer: what the `rprkin` program runs.
//!
//! [`app`] plans and writes animations (frames, GIF, MCAP), [`scene`] turns an
//! arm's pose into boxes for the renderer, [`record`] writes Foxglove-ready
//! MCAP recordings, [`cli`] is the command line.

pub mod app;
pub mod cli;
pub mod record;
pub mod scene;

use std::path::PathBuf;

/// Everything the program can fail with.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// Invalid kinematic input: a joint value, an unreachable point, a bad URDF.
    #[error(transparent)]
    Kin(#[from] rprkin_kin::KinError),
    /// Rendering failed (no adapter, bad size, …).
    #[error(transparent)]
    Render(#[from] rprkin_render::RenderError),
    /// A command-line value was wrong.
    #[error("{0}")]
    Usage(String),
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("MCAP: {0}")]
    Mcap(String),
}

impl AppError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        AppError::Io {
            path: path.into(),
            source,
        }
    }

    /// The exit status: 2 for invalid input, 1 for failures of the machine (no GPU adapter, disk).
    pub fn exit_code(&self) -> u8 {
        match self {
            AppError::Kin(_) | AppError::Usage(_) => 2,
            AppError::Render(
                rprkin_render::RenderError::InvalidScene { .. }
                | rprkin_render::RenderError::InvalidSize { .. },
            ) => 2,
            _ => 1,
        }
    }
}

pub(crate) use rprkin_render::temp_beside;

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
