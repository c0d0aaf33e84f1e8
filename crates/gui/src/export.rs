//! Export: the current animation into frames, GIF, MCAP and joint plot
//! through `rprkin_app::animate` — the same files `rprkin animate` writes for
//! the same request — on a thread of its own, with progress and Cancel.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;

use rprkin_app::{AnimateReport, AppError, MotionRequest, OutputRequest, Robot, animate};

/// How an export ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ExportEnd {
    /// Written: a line naming the files.
    Done(String),
    /// Cancelled: nothing was written.
    Cancelled,
    /// Failed: the message (nothing was written).
    Failed(String),
}

/// A running export.
pub struct Export {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    request: OutputRequest,
    handle: Option<JoinHandle<Result<AnimateReport, AppError>>>,
}

impl Export {
    /// Starts writing `motion` of `robot` as `out` asks, on a new thread.
    pub fn start(
        robot: Robot,
        motion: MotionRequest,
        out: OutputRequest,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let done = Arc::new(AtomicUsize::new(0));
        let total = Arc::new(AtomicUsize::new(0));
        let (d, t) = (Arc::clone(&done), Arc::clone(&total));
        let request = out.clone();
        let handle = std::thread::spawn(move || {
            animate(&robot, &motion, &out, |k, n| {
                d.store(k, Ordering::Relaxed);
                t.store(n, Ordering::Relaxed);
                wake();
            })
        });
        Export {
            done,
            total,
            request,
            handle: Some(handle),
        }
    }

    /// Frames written so far and the frames to write (0 before the first).
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Asks the export to stop before it commits (then nothing is written).
    pub fn cancel(&self) {
        self.request.cancel.request(-1);
    }

    /// Whether it was asked to stop.
    pub fn cancelling(&self) -> bool {
        self.request.cancel.requested().is_some()
    }

    /// How it ended, once it has (`None` while it runs).
    pub fn poll(&mut self) -> Option<ExportEnd> {
        if !self.handle.as_ref().is_some_and(|h| h.is_finished()) {
            return None;
        }
        let handle = self.handle.take()?;
        Some(match handle.join() {
            Ok(Ok(report)) => ExportEnd::Done(format!(
                "wrote {} into {}",
                report
                    .files
                    .iter()
                    .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.request.dir.display()
            )),
            Ok(Err(AppError::Interrupted { .. })) => ExportEnd::Cancelled,
            Ok(Err(e)) => ExportEnd::Failed(e.in_degrees().to_string()),
            Err(_) => ExportEnd::Failed("the export thread stopped unexpectedly".into()),
        })
    }
}
