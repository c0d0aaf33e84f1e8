//! Writing a run's outputs — PNG frames, GIF, MCAP — through one writer with
//! one commit point.
//!
//! Every output is written into a staging folder inside the output folder
//! (`.rprkin-staging-PID-N`); [`OutputWriter::commit`] then moves each into
//! place by renames, in the order they were staged, moving an earlier output
//! of the same name aside first and putting it back if a later rename fails.
//! Dropping a writer that was not committed removes its staging folder (and
//! the output folder, when the writer created it and it is still empty), so a
//! failed run leaves an earlier output folder as it was.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rprkin_render::SequenceOptions;
use serde::Serialize;

use crate::error::{AppError, Result};
use crate::plan::{Motion, MotionRequest, PathKind, Plan, plan};
use crate::robot::Robot;
use crate::scene::{open_view, trajectory_scenes};

/// Outputs staged by a writer and committed together.
#[derive(Debug)]
pub struct OutputWriter {
    dir: PathBuf,
    staging: PathBuf,
    staged: Vec<String>,
    created_dir: bool,
}

impl OutputWriter {
    /// A writer of outputs into the folder `dir` (created if missing).
    ///
    /// # Errors
    /// [`AppError::Io`] when `dir` or its staging folder cannot be made.
    pub fn new(dir: &Path) -> Result<Self> {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir.to_path_buf()
        };
        let created_dir = !dir.exists();
        std::fs::create_dir_all(&dir).map_err(|e| AppError::io(&dir, e))?;
        let staging = dir.join(format!(
            ".rprkin-staging-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let writer = OutputWriter {
            staged: Vec::new(),
            created_dir,
            staging,
            dir,
        };
        std::fs::create_dir(&writer.staging).map_err(|e| AppError::io(&writer.staging, e))?;
        Ok(writer)
    }

    /// The staging path of the output `name` (a file or a folder directly in
    /// the output folder); write it there, and [`commit`](OutputWriter::commit)
    /// moves it to `dir/name`.
    pub fn stage(&mut self, name: &str) -> PathBuf {
        if !self.staged.iter().any(|s| s == name) {
            self.staged.push(name.to_owned());
        }
        self.staging.join(name)
    }

    /// Leaves the output `name` out of the commit (it was staged only as a step).
    pub fn discard(&mut self, name: &str) {
        self.staged.retain(|s| s != name);
    }

    /// Moves every staged output into the output folder, in the order staged,
    /// and returns their final paths. An earlier output of the same name is
    /// replaced; if a rename fails, the outputs moved so far are put back.
    ///
    /// # Errors
    /// [`AppError::Io`] naming the output that could not be moved.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let old = self.staging.join(".old");
        std::fs::create_dir(&old).map_err(|e| AppError::io(&old, e))?;
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        for name in self.staged.clone() {
            let (src, dst) = (self.staging.join(&name), self.dir.join(&name));
            let aside = old.join(&name);
            let moved_aside = match std::fs::symlink_metadata(&dst) {
                Ok(_) => match std::fs::rename(&dst, &aside) {
                    Ok(()) => Some(aside),
                    Err(e) => {
                        roll_back(&done);
                        return Err(AppError::io(&dst, e));
                    }
                },
                Err(_) => None,
            };
            if let Err(e) = std::fs::rename(&src, &dst) {
                if let Some(a) = &moved_aside {
                    let _ = std::fs::rename(a, &dst);
                }
                roll_back(&done);
                return Err(AppError::io(&dst, e));
            }
            done.push((dst, moved_aside));
        }
        self.created_dir = false;
        Ok(done.into_iter().map(|(dst, _)| dst).collect())
    }
}

/// Puts back what a failed commit moved: each new output out, the earlier one in.
fn roll_back(done: &[(PathBuf, Option<PathBuf>)]) {
    for (dst, aside) in done.iter().rev() {
        let _ = remove_any(dst);
        if let Some(a) = aside {
            let _ = std::fs::rename(a, dst);
        }
    }
}

fn remove_any(path: &Path) -> std::io::Result<()> {
    if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    }
}

impl Drop for OutputWriter {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.staging);
        if self.created_dir {
            // Fails, harmlessly, when anything else is in it.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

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
    /// PNG frames, `frames/frame_0000.png …`.
    pub frames: bool,
    /// The animated GIF, `NAME.gif`.
    pub gif: bool,
    /// The Foxglove recording, `NAME.mcap`.
    pub mcap: bool,
}

impl Outputs {
    /// Whether the run renders (frames or GIF need a GPU adapter).
    pub fn renders(&self) -> bool {
        self.frames || self.gif
    }
}

/// Where a run writes and at what image size.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRequest {
    /// The output folder.
    pub dir: PathBuf,
    /// Image size, pixels. Default 640 × 480.
    pub size: (u32, u32),
    /// What to write. Default everything.
    pub outputs: Outputs,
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
            },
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
}

/// Writes the outputs of a planned run, all of them or none: the recording,
/// then the frames and GIF (`progress(done, total)` after each frame), then
/// one commit.
///
/// # Errors
/// [`AppError::Request`] when nothing is asked for; [`AppError::Render`],
/// [`AppError::Io`], [`AppError::Mcap`]. On any error nothing is written.
pub fn write_outputs(
    robot: &Robot,
    plan: &Plan,
    req: &OutputRequest,
    mut progress: impl FnMut(usize, usize),
) -> Result<Written> {
    let Outputs { frames, gif, mcap } = req.outputs;
    if !(frames || gif || mcap) {
        return Err(AppError::Request(
            "nothing to write: frames, GIF and MCAP are all turned off".into(),
        ));
    }
    let stem = file_stem(robot.name());
    let mut writer = OutputWriter::new(&req.dir)?;
    // Staged (and so committed) in the order frames, GIF, MCAP.
    let frames_dir = (frames || gif).then(|| writer.stage("frames"));
    let gif_path = gif.then(|| writer.stage(&format!("{stem}.gif")));
    if mcap {
        crate::record::write_mcap(&writer.stage(&format!("{stem}.mcap")), robot, plan)?;
    }
    let mut adapter = None;
    if let Some(dir) = frames_dir {
        adapter = Some(render_frames(
            robot,
            plan,
            req.size,
            dir,
            gif_path,
            &mut progress,
        )?);
        if !frames {
            writer.discard("frames");
        }
    }
    Ok(Written {
        files: writer.commit()?,
        adapter,
    })
}

/// Renders every sample of `plan` into `frames_dir` (and the GIF); returns the adapter's name.
fn render_frames(
    robot: &Robot,
    plan: &Plan,
    size: (u32, u32),
    frames_dir: PathBuf,
    gif: Option<PathBuf>,
    progress: &mut impl FnMut(usize, usize),
) -> Result<String> {
    let (mut renderer, view, camera) = open_view(robot, size)?;
    let scenes = trajectory_scenes(robot.model(), &plan.trajectory.q, &view)?;
    let opts = SequenceOptions {
        gif,
        fps: plan.fps,
        ..SequenceOptions::new(frames_dir)
    };
    let n = scenes.len();
    renderer.render_sequence(&scenes, &camera, &opts, |k| progress(k, n))?;
    Ok(renderer.adapter().name.clone())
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
    /// Wall time of the run, seconds.
    pub wall_s: f64,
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
    let written = write_outputs(robot, &plan, out, progress)?;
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
        wall_s: started.elapsed().as_secs_f64(),
    })
}
