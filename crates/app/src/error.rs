//! The one error type of `rprkin-app`.

use std::path::PathBuf;

/// Everything the application library can fail with.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// Invalid kinematic input: a joint value, an unreachable point, a bad URDF.
    #[error(transparent)]
    Kin(#[from] rprkin_kin::KinError),
    /// Rendering failed (no adapter, bad size, …).
    #[error(transparent)]
    Render(#[from] rprkin_render::RenderError),
    /// An option of a request had a value outside what it allows.
    #[error("{option} = {value} is invalid: {allowed}")]
    InvalidOption {
        /// The option (`fps`, `frames`, `duration`, …).
        option: &'static str,
        /// The value given, as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A request that does not fit the arm (a motion of the wrong size, a missing motion).
    #[error("{0}")]
    Request(String),
    /// A file could not be read or written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Another run (process `pid`) is writing into the same output folder.
    #[error("{} is in use by another rprkin run (process {pid}); wait for it or choose another --out", dir.display())]
    InUse {
        /// The output folder.
        dir: PathBuf,
        /// The process holding it.
        pid: u32,
    },
    /// An output would replace or remove something rprkin did not write.
    #[error("{} {reason}, which rprkin did not write: move it or choose another output", path.display())]
    Foreign {
        /// The path in the way.
        path: PathBuf,
        /// What is there.
        reason: String,
    },
    /// The run was interrupted (SIGINT or SIGTERM); nothing was written.
    #[error("interrupted by signal {signal}; nothing was written")]
    Interrupted {
        /// The signal number (2 for SIGINT, 15 for SIGTERM).
        signal: i32,
    },
    /// A G-code program that cannot be run: where, the block, and why.
    #[error("{file}:{line}:{column}: {}{} (block `{block}`)", message, source.as_ref().map(|s| format!(": {s}")).unwrap_or_default())]
    Gcode {
        /// The file (or `<string>`).
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// The block's text.
        block: String,
        /// What is wrong.
        message: String,
        /// The kinematic error behind it (an unreachable point, a joint limit, a jump).
        source: Option<Box<rprkin_kin::KinError>>,
    },
    /// The MCAP writer failed.
    #[error("MCAP: {0}")]
    Mcap(String),
}

/// Result alias for `rprkin-app`.
pub type Result<T, E = AppError> = std::result::Result<T, E>;

impl AppError {
    /// The same error with joint values in radians shown in degrees (what
    /// the window's and the command line's users type); see [`KinError::in_degrees`](rprkin_kin::KinError::in_degrees).
    pub fn in_degrees(self) -> Self {
        match self {
            AppError::Kin(k) => AppError::Kin(k.in_degrees()),
            AppError::Gcode {
                file,
                line,
                column,
                block,
                message,
                source,
            } => AppError::Gcode {
                file,
                line,
                column,
                block,
                message,
                source: source.map(|s| Box::new(s.in_degrees())),
            },
            other => other,
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        AppError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn option(
        option: &'static str,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        AppError::InvalidOption {
            option,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Whether the machine has not the memory a renderer of the requested
    /// size needs (`MemoryError` in Python, exit status 1 on the command line).
    pub fn is_out_of_memory(&self) -> bool {
        matches!(
            self,
            AppError::Render(
                rprkin_render::RenderError::OutOfMemory { .. }
                    | rprkin_render::RenderError::DeviceOutOfMemory { .. }
            )
        )
    }

    /// Whether the error is the caller's input (exit status 2 on the command
    /// line, `ValueError` in Python) rather than a failure of the machine (no
    /// GPU adapter, a full disk, too little memory).
    pub fn is_input_error(&self) -> bool {
        match self {
            AppError::Kin(_)
            | AppError::InvalidOption { .. }
            | AppError::Request(_)
            | AppError::Gcode { .. }
            | AppError::Foreign { .. } => true,
            AppError::Render(r) => matches!(
                r,
                rprkin_render::RenderError::InvalidScene { .. }
                    | rprkin_render::RenderError::InvalidSize { .. }
                    | rprkin_render::RenderError::TooManyPixels { .. }
            ),
            _ => false,
        }
    }
}
