//! `--screenshot` (save the whole window once the arm is drawn) and `--bench`
//! (frame rate and latency while a slider is dragged and while the animation
//! plays), both driven from inside the running window.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui;

use crate::session::Session;
use crate::viewport::Viewport;

/// Where `--screenshot` and `--bench` leave their result for `run` to return.
pub type Outcome = Arc<Mutex<Option<Result<String, String>>>>;

fn finish(outcome: &Outcome, result: Result<String, String>) {
    if let Ok(mut o) = outcome.lock() {
        *o = Some(result);
    }
}

/// Frames the view is drawn before the screenshot is asked for (the first
/// ones compile shaders and lay out the panels).
const SETTLE_FRAMES: u64 = 3;
/// Frames after which a screenshot that never came is an error.
const SCREENSHOT_TIMEOUT_FRAMES: u64 = 600;

/// A pending `--screenshot`.
pub struct Screenshot {
    path: PathBuf,
    outcome: Outcome,
    image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    requested: bool,
    frames: u64,
}

impl Screenshot {
    /// A screenshot into `path`, its result left in `outcome`.
    pub fn new(path: PathBuf, outcome: Outcome) -> Self {
        Screenshot {
            path,
            outcome,
            image: Arc::new(Mutex::new(None)),
            requested: false,
            frames: 0,
        }
    }

    /// At the end of each frame: asks for the screenshot once the view has
    /// drawn, saves it when it comes; returns whether the window should close.
    pub fn step(&mut self, ctx: &egui::Context, viewport: &Viewport) -> bool {
        self.frames += 1;
        ctx.request_repaint();
        let taken = self.image.lock().ok().and_then(|mut i| i.take());
        if let Some(image) = taken {
            let [w, h] = image.size;
            let rgba: Vec<u8> = image
                .pixels
                .iter()
                .flat_map(|c| {
                    let [r, g, b, _] = c.to_array();
                    [r, g, b, 255]
                })
                .collect();
            let img = rprkin_render::Image {
                width: w as u32,
                height: h as u32,
                rgba,
            };
            let result = img
                .save_png(&self.path, Default::default())
                .map(|()| self.path.display().to_string())
                .map_err(|e| format!("saving the screenshot {}: {e}", self.path.display()));
            finish(&self.outcome, result);
            return true;
        }
        if let Some(e) = &viewport.error
            && self.frames > SETTLE_FRAMES
        {
            finish(
                &self.outcome,
                Err(format!("the 3-D view was not drawn: {e}")),
            );
            return true;
        }
        if self.frames > SCREENSHOT_TIMEOUT_FRAMES {
            finish(
                &self.outcome,
                Err("no screenshot came back from the window".into()),
            );
            return true;
        }
        if !self.requested && viewport.drawn >= SETTLE_FRAMES {
            let slot = Arc::clone(&self.image);
            let waker = ctx.clone();
            ctx.request_screenshot(move |image| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(image);
                }
                waker.request_repaint();
            });
            self.requested = true;
        }
        false
    }
}

/// The phases of `--bench`: settle, drag a slider, play the animation.
const PHASES: [&str; 3] = ["settle", "drag", "playback"];
/// Seconds of the settle phase (shaders, first layouts; not measured).
const SETTLE_SECONDS: f64 = 1.0;

/// A running `--bench`.
pub struct Bench {
    seconds: f64,
    outcome: Outcome,
    phase: usize,
    phase_start: Option<Instant>,
    last: Option<Instant>,
    change_at: Option<Instant>,
    /// Frame intervals of the drag and playback phases, seconds.
    intervals: [Vec<f64>; 2],
    /// Slider change to the start of the next frame (the changed frame was presented by then), seconds.
    latencies: Vec<f64>,
    k: u64,
}

/// Frames per second, and the median, 95th percentile and largest of `v` in milliseconds.
fn summary(v: &[f64]) -> serde_json::Value {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let pick = |q: f64| {
        s.get(((s.len() as f64 - 1.0) * q).round() as usize)
            .map_or(f64::NAN, |x| x * 1e3)
    };
    let total: f64 = s.iter().sum();
    serde_json::json!({
        "frames": s.len(),
        "fps": if total > 0.0 { s.len() as f64 / total } else { f64::NAN },
        "ms_p50": pick(0.5),
        "ms_p95": pick(0.95),
        "ms_max": pick(1.0),
    })
}

impl Bench {
    /// A benchmark of `seconds` per measured phase, its JSON left in `outcome`.
    pub fn new(seconds: f64, outcome: Outcome) -> Self {
        Bench {
            seconds,
            outcome,
            phase: 0,
            phase_start: None,
            last: None,
            change_at: None,
            intervals: [Vec::new(), Vec::new()],
            latencies: Vec::new(),
            k: 0,
        }
    }

    /// At the start of each frame: records the interval since the last one,
    /// then drags the first joint (settle and drag phases) or keeps the
    /// animation looping (playback); returns whether the window should close.
    pub fn frame(
        &mut self,
        ctx: &egui::Context,
        session: &mut Session,
        viewport: &Viewport,
    ) -> bool {
        let now = Instant::now();
        ctx.request_repaint();
        let start = *self.phase_start.get_or_insert(now);
        if let Some(last) = self.last
            && self.phase > 0
        {
            self.intervals[self.phase - 1].push((now - last).as_secs_f64());
        }
        if let Some(at) = self.change_at.take()
            && self.phase == 1
        {
            self.latencies.push((now - at).as_secs_f64());
        }
        self.last = Some(now);
        let limit = if self.phase == 0 {
            SETTLE_SECONDS
        } else {
            self.seconds
        };
        if (now - start).as_secs_f64() >= limit {
            self.phase += 1;
            self.phase_start = Some(now);
            self.last = None;
            if self.phase == 2 {
                session.playback.looping = true;
                session.animate();
                if let Some(e) = &session.anim_error {
                    finish(
                        &self.outcome,
                        Err(format!("the benchmark's animation: {e}")),
                    );
                    return true;
                }
            }
            if self.phase == PHASES.len() {
                self.report(ctx, viewport);
                return true;
            }
        }
        if self.phase < 2 {
            self.k += 1;
            let arm = session.robot().model();
            let (lo, hi) = arm.joints()[0].sampling_range();
            let value = lo + (hi - lo) * (0.5 + 0.4 * (self.k as f64 * 0.05).sin());
            if session.set_joint(0, value).is_ok() {
                self.change_at = Some(now);
            }
        }
        false
    }

    fn report(&self, ctx: &egui::Context, viewport: &Viewport) {
        let rect = ctx.content_rect();
        let ppp = ctx.pixels_per_point();
        let json = serde_json::json!({
            "adapter": viewport.adapter(),
            "window_points": [rect.width(), rect.height()],
            "pixels_per_point": ppp,
            "seconds_per_phase": self.seconds,
            "drag": summary(&self.intervals[0]),
            "drag_latency": summary(&self.latencies),
            "playback": summary(&self.intervals[1]),
        });
        finish(&self.outcome, Ok(json.to_string()));
    }
}
