//! Writing a run's outputs — PNG frames, GIF, MCAP — all of them or none,
//! through the [`OutputWriter`].

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rprkin_render::{RenderOptions, Renderer, SequenceOptions, VideoFormat, VideoOptions};
use serde::Serialize;

use crate::error::{AppError, Result};
use crate::plan::{Motion, MotionRequest, PathKind, Plan, plan};
use crate::robot::Robot;
use crate::scene::{Animation, Decorations, View, ViewAngles};
use crate::writer::{OutputKind, OutputWriter};

/// A file-name-safe version of an arm name: ASCII letters, digits, `-` and
/// `_` kept, anything else `_` (`arm` when nothing is left).
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "arm".into() } else { s }
}

/// Which outputs a run writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outputs {
    /// PNG frames, `NAME_frames/frame_0000.png …`.
    pub frames: bool,
    /// The animated GIF, `NAME.gif`.
    pub gif: bool,
    /// The Foxglove recording, `NAME.mcap`.
    pub mcap: bool,
    /// The joint plot, `NAME_joints.png` (position, velocity, acceleration over time).
    pub plot: bool,
    /// A video, `NAME.mp4` or `NAME.webm`, through ffmpeg (found on the PATH). Default none.
    pub video: Option<VideoFormat>,
}

impl Outputs {
    /// Whether the run renders (frames, GIF or video need a GPU adapter).
    pub fn renders(&self) -> bool {
        self.frames || self.gif || self.video.is_some()
    }
}

/// A flag another thread (a signal handler, a window's Cancel button) sets
/// to stop a run before it commits: the value is the reason (a signal number).
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicUsize>);

impl Cancel {
    /// A flag nobody has set.
    pub fn new() -> Self {
        Cancel::default()
    }

    /// The shared atomic, for a signal handler to store the signal number in (0 = go on).
    pub fn flag(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.0)
    }

    /// Asks the run to stop, for `reason` (a signal number; not 0).
    pub fn request(&self, reason: i32) {
        self.0
            .store(reason.unsigned_abs() as usize, Ordering::SeqCst);
    }

    /// The reason a stop was asked for, if one was.
    pub fn requested(&self) -> Option<i32> {
        match self.0.load(Ordering::SeqCst) {
            0 => None,
            r => Some(i32::try_from(r).unwrap_or(i32::MAX)),
        }
    }

    /// `Err(Interrupted)` once a stop was asked for.
    fn check(&self) -> Result<()> {
        match self.requested() {
            Some(signal) => Err(AppError::Interrupted { signal }),
            None => Ok(()),
        }
    }
}

/// Where a run writes and at what image size.
#[derive(Debug, Clone)]
pub struct OutputRequest {
    /// The output folder.
    pub dir: PathBuf,
    /// Image size, pixels. Default 640 × 480.
    pub size: (u32, u32),
    /// What to write. Default everything.
    pub outputs: Outputs,
    /// Set to stop the run before it commits (nothing is then written).
    pub cancel: Cancel,
    /// When the recording's clock starts, nanoseconds since the Unix epoch;
    /// `None` (default): the moment it is written.
    pub start_time_ns: Option<u64>,
    /// Where the camera looks from. Default the three-quarter view.
    pub angles: ViewAngles,
    /// Camera zoom (1 frames the whole motion). Default 1.
    pub zoom: f64,
    /// What the frames show besides the arm. Default tool path, markers and grid label.
    pub decorations: Decorations,
    /// Samples per pixel: 4 (default, anti-aliased edges) or 1 (jagged
    /// edges, about three times faster on a software adapter such as llvmpipe).
    pub msaa: u32,
    /// Devices drawing the frames, each every other frame: 0 (default)
    /// lets the renderer choose (two on a CPU adapter through Vulkan for 16
    /// frames or more: faster, and more memory), 1 or 2
    /// ([`rprkin_render::SequenceOptions::devices`]).
    pub devices: usize,
}

impl OutputRequest {
    /// Every output into `dir` at 640 × 480.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        OutputRequest {
            dir: dir.into(),
            size: (640, 480),
            outputs: Outputs {
                frames: true,
                gif: true,
                mcap: true,
                plot: true,
                video: None,
            },
            cancel: Cancel::new(),
            start_time_ns: None,
            angles: ViewAngles::ISO,
            zoom: 1.0,
            decorations: Decorations::default(),
            msaa: 4,
            devices: 0,
        }
    }
}

/// What writing a run's outputs did.
#[derive(Debug, Clone, Serialize)]
pub struct Written {
    /// Files and folders written, in commit order.
    pub files: Vec<PathBuf>,
    /// The adapter that rendered, if anything was rendered.
    pub adapter: Option<String>,
    /// How many devices on it drew the frames in turn (1 or 2; see
    /// [`OutputRequest::devices`]), if anything was rendered.
    pub devices: Option<usize>,
}

/// Writes the outputs of a planned run, all of them or none: the recording,
/// then the frames and GIF (`progress(done, total)` after each frame), then
/// one commit.
///
/// # Errors
/// [`AppError::Request`] when nothing is asked for; [`AppError::InUse`] when
/// another run writes into the folder; [`AppError::Foreign`] when an output
/// would replace something rprkin did not write; [`AppError::Interrupted`]
/// when [`OutputRequest::cancel`] was set; [`AppError::Render`],
/// [`AppError::Io`], [`AppError::Mcap`]. On any error nothing is written.
pub fn write_outputs(
    robot: &Robot,
    plan: &Plan,
    req: &OutputRequest,
    mut progress: impl FnMut(usize, usize),
) -> Result<Written> {
    let Outputs {
        frames,
        gif,
        mcap,
        plot,
        video,
    } = req.outputs;
    if !rprkin_render::MSAA_SAMPLES.contains(&req.msaa) {
        return Err(AppError::option(
            "msaa",
            req.msaa,
            "1 or 4 samples per pixel",
        ));
    }
    if req.devices > 2 {
        return Err(AppError::option(
            "devices",
            req.devices,
            "0 (chosen by the renderer), 1 or 2 devices",
        ));
    }
    if video.is_some() {
        // Before anything is written: without ffmpeg the run writes nothing.
        rprkin_render::check_ffmpeg()?;
    }
    if !(frames || gif || mcap || plot || video.is_some()) {
        return Err(AppError::Request(
            "nothing to write: frames, GIF, MCAP and joint plot are all turned off".into(),
        ));
    }
    let stem = file_stem(robot.name());
    let frames_name = format!("{stem}_frames");
    let mut writer = OutputWriter::new(&req.dir)?;
    // Staged (and so committed) in the order frames, GIF, MCAP.
    let frames_dir = (frames || gif || video.is_some())
        .then(|| writer.stage(&frames_name, OutputKind::Frames))
        .transpose()?;
    let gif_path = gif
        .then(|| writer.stage(&format!("{stem}.gif"), OutputKind::File))
        .transpose()?;
    let mcap_path = mcap
        .then(|| writer.stage(&format!("{stem}.mcap"), OutputKind::File))
        .transpose()?;
    let video_path = video
        .map(|v| {
            writer
                .stage(&format!("{stem}.{}", v.name()), OutputKind::File)
                .map(|path| VideoOptions { path, format: v })
        })
        .transpose()?;
    let plot_path = plot
        .then(|| writer.stage(&format!("{stem}_joints.png"), OutputKind::File))
        .transpose()?;
    // The plot and the recording are written on a thread of their own while
    // the renderer starts (finding the adapter and compiling the shaders are
    // single-threaded) and draws; both must succeed before anything commits.
    let records = || -> Result<()> {
        if let Some(path) = &plot_path {
            crate::plot::write_joint_plot(robot.model(), &plan.trajectory, path)?;
        }
        if let Some(path) = &mcap_path {
            let start = req.start_time_ns.unwrap_or_else(crate::record::now_ns);
            crate::record::write_mcap(path, robot, plan, start)?;
        }
        Ok(())
    };
    let rendered = std::thread::scope(|s| -> Result<Option<(String, usize)>> {
        let recorded = frames_dir.is_some().then(|| s.spawn(records));
        let rendered = match frames_dir {
            None => {
                records()?;
                None
            }
            Some(dir) => {
                req.cancel.check()?;
                let mut progress = |done, total| {
                    progress(done, total);
                    match req.cancel.requested() {
                        Some(_) => ControlFlow::Break(()),
                        None => ControlFlow::Continue(()),
                    }
                };
                let rendered =
                    render_frames(robot, plan, req, dir, gif_path, video_path, &mut progress);
                Some(rendered.map_err(|e| match req.cancel.requested() {
                    Some(signal) => AppError::Interrupted { signal },
                    None => e,
                }))
            }
        };
        // The recording's own error first: it was asked for before the frames.
        if let Some(handle) = recorded {
            handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        }
        rendered.transpose()
    })?;
    if rendered.is_some() && !frames {
        writer.discard(&frames_name);
    }
    req.cancel.check()?;
    let (adapter, devices) = rendered.unzip();
    Ok(Written {
        files: writer.commit()?,
        adapter,
        devices,
    })
}

/// Renders every sample of `plan` into `frames_dir` (and the GIF), the camera
/// fitted to the whole motion; returns the adapter's name and how many
/// devices on it drew.
fn render_frames(
    robot: &Robot,
    plan: &Plan,
    req: &OutputRequest,
    frames_dir: PathBuf,
    gif: Option<PathBuf>,
    video: Option<VideoOptions>,
    progress: &mut impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<(String, usize)> {
    let view = View::around_motion(robot, &plan.trajectory.q).looking(req.angles, req.zoom)?;
    let anim = Animation::new(
        robot,
        &plan.trajectory.q,
        Some(&plan.motion),
        &view,
        &req.decorations,
    );
    let (width, height) = req.size;
    let mut renderer = Renderer::new(RenderOptions {
        width,
        height,
        msaa: req.msaa,
        ..RenderOptions::default()
    })?;
    let camera = view.motion_camera(
        robot,
        &plan.trajectory.q,
        f64::from(width) / f64::from(height),
    );
    let opts = SequenceOptions {
        gif,
        fps: plan.fps,
        video,
        devices: req.devices,
        ..SequenceOptions::new(frames_dir)
    };
    let n = anim.len();
    // Scenes are made as frames are drawn; a sample that fails (none should:
    // the plan validated every one) ends the run with its own error.
    let mut failed_sample = None;
    let rendered = renderer.render_sequence_from(
        n,
        |k| {
            anim.scene(k).map_err(|e| {
                failed_sample = Some(e);
                rprkin_render::RenderError::Cancelled
            })
        },
        &camera,
        &opts,
        |k| progress(k, n),
    );
    if let Some(e) = failed_sample {
        return Err(e.into());
    }
    rendered?;
    Ok((renderer.adapter().name.clone(), renderer.devices()))
}

/// What an animation run did.
#[derive(Debug, Clone, Serialize)]
pub struct AnimateReport {
    /// Arm name.
    pub arm: String,
    /// Motion, as given (SI units).
    pub motion: Motion,
    /// Path kind.
    pub path: PathKind,
    /// Profile name.
    pub profile: &'static str,
    /// Samples.
    pub samples: usize,
    /// Duration, seconds.
    pub duration_s: f64,
    /// Joint vector at the start and at the end.
    pub q_start: Vec<f64>,
    /// See `q_start`.
    pub q_end: Vec<f64>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Adapter that rendered, if any.
    pub adapter: Option<String>,
    /// Devices on it that drew the frames in turn (1 or 2), if any.
    pub devices: Option<usize>,
    /// Wall time of the run, seconds.
    pub wall_s: f64,
    /// What could not be drawn or recorded as the URDF describes it (a mesh
    /// not found, a visual left out), one sentence each.
    pub warnings: Vec<String>,
}

/// Plans `motion` and writes its outputs: the whole job of `rprkin animate`.
/// Planning and validation come first, so invalid input writes nothing.
///
/// # Errors
/// As [`plan`] (nothing written) and [`write_outputs`].
pub fn animate(
    robot: &Robot,
    motion: &MotionRequest,
    out: &OutputRequest,
    progress: impl FnMut(usize, usize),
) -> Result<AnimateReport> {
    let started = Instant::now();
    let plan = plan(robot, motion)?;
    animate_plan(robot, &plan, out, started, progress)
}

/// Writes the outputs of a plan made elsewhere (a G-code program's) and
/// reports the run, timed from `started`.
///
/// # Errors
/// As [`write_outputs`].
pub fn animate_plan(
    robot: &Robot,
    plan: &Plan,
    out: &OutputRequest,
    started: Instant,
    progress: impl FnMut(usize, usize),
) -> Result<AnimateReport> {
    let written = write_outputs(robot, plan, out, progress)?;
    let traj = &plan.trajectory;
    Ok(AnimateReport {
        arm: robot.model().name().to_owned(),
        motion: plan.motion.clone(),
        path: plan.path,
        profile: plan.profile.name(),
        samples: traj.len(),
        duration_s: plan.duration(),
        q_start: traj.q.first().cloned().unwrap_or_default(),
        q_end: traj.q.last().cloned().unwrap_or_default(),
        files: written.files,
        adapter: written.adapter,
        devices: written.devices,
        wall_s: started.elapsed().as_secs_f64(),
        warnings: robot.visuals().warnings.clone(),
    })
}
