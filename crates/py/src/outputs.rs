//! Outputs: `render` (frames and GIF) and `record_mcap`, written by the
//! application library's one output writer, exactly as `rprkin animate` writes them.

use std::path::PathBuf;

use pyo3::prelude::*;
use rprkin_app::scene::{Decorations, ViewAngles};
use rprkin_app::{
    OutputKind, OutputRequest, OutputWriter, Outputs, Plan, VideoFormat, write_outputs,
};

use crate::arms::PyArm;
use crate::convert::Count;
use crate::errors::{Error, Result};
use crate::trajectory::PyTrajectory;

/// The trajectory's plan at the frame rate `fps` (default: its own), validated against `arm`.
fn plan_for(arm: &PyArm, trajectory: &PyTrajectory, fps: Option<f64>) -> Result<Plan> {
    let p = &trajectory.plan;
    Ok(Plan::from_trajectory(
        &arm.robot,
        p.trajectory.clone(),
        p.motion.clone(),
        p.path,
        p.profile.clone(),
        fps.unwrap_or(p.fps),
    )?)
}

/// Renders a trajectory into out_dir/NAME_frames/frame_0000.png … (and out_dir/NAME.gif) at `size` (default
/// (640, 480)) pixels, the GIF at `fps` (default: the trajectory's rate); returns the paths written.
/// The camera fits the whole motion, seen from `view` ("iso", "front", "side", "top" or "AZ,EL" in degrees)
/// with `zoom`; `path` draws the tool path and start/target markers, `triads` every link frame's axes;
/// `plot` also writes the joint plot out_dir/NAME_joints.png, `video` ("mp4" or "webm") a video through
/// ffmpeg (on the PATH; a RenderError saying how to get it when missing); `msaa` is the samples per
/// pixel, 4 (anti-aliased) or 1 (jagged edges, about three times faster on a software adapter);
/// `devices` the devices drawing the frames in turn, 0 (the renderer chooses: two on a CPU adapter
/// through Vulkan for 16 frames or more, faster and taking more memory), 1 or 2.
#[pyfunction]
#[pyo3(
    signature = (arm, trajectory, out_dir, *, size=None, gif=true, fps=None, view="iso", zoom=1.0, path=true, triads=false, plot=true, video=None, msaa=Count(4), devices=Count(0)),
    // Written out: the default of a `Count` would read `...`.
    text_signature = "(arm, trajectory, out_dir, *, size=None, gif=True, fps=None, view='iso', zoom=1.0, path=True, triads=False, plot=True, video=None, msaa=4, devices=0)"
)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: &Bound<'_, PyTrajectory>,
    out_dir: PathBuf,
    size: Option<(Count, Count)>,
    gif: bool,
    fps: Option<f64>,
    view: &str,
    zoom: f64,
    path: bool,
    triads: bool,
    plot: bool,
    video: Option<&str>,
    msaa: Count,
    devices: Count,
) -> Result<Vec<String>> {
    let video = match video {
        None => None,
        Some(name) => Some(rprkin_kin::parse_choice(
            "video format",
            name,
            &VideoFormat::ALL,
            VideoFormat::name,
        )?),
    };
    let a = arm.get();
    let plan = plan_for(a, trajectory.get(), fps)?;
    let req = OutputRequest {
        dir: out_dir,
        size: match size {
            Some((w, h)) => (
                u32::try_from(w.0).unwrap_or(u32::MAX),
                u32::try_from(h.0).unwrap_or(u32::MAX),
            ),
            None => (640, 480),
        },
        outputs: Outputs {
            frames: true,
            gif,
            mcap: false,
            plot,
            video,
        },
        cancel: rprkin_app::Cancel::new(),
        start_time_ns: None,
        angles: view.parse::<ViewAngles>()?,
        zoom,
        decorations: Decorations {
            path,
            markers: path,
            triads,
            grid_label: true,
        },
        // Too large a count saturates; the renderer then names the value and the choices.
        msaa: u32::try_from(msaa.0).unwrap_or(u32::MAX),
        devices: usize::try_from(devices.0).unwrap_or(usize::MAX),
    };
    let written = py.detach(|| write_outputs(&a.robot, &plan, &req, |_, _| {}))?;
    let mut paths = Vec::new();
    for f in &written.files {
        if f.is_dir() {
            let mut frames: Vec<PathBuf> = std::fs::read_dir(f)
                .map_err(|e| Error::Input(format!("{}: {e}", f.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .collect();
            frames.sort();
            paths.extend(frames.iter().map(|p| p.display().to_string()));
        } else {
            paths.push(f.display().to_string());
        }
    }
    Ok(paths)
}

/// Writes a Foxglove-ready MCAP recording of the trajectory to `path`, with
/// the same channels and metadata as `rprkin animate`; its clock starts at
/// `start_time` (seconds since the Unix epoch; default now).
#[pyfunction]
#[pyo3(signature = (arm, trajectory, path, *, start_time=None))]
pub(crate) fn record_mcap(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: &Bound<'_, PyTrajectory>,
    path: PathBuf,
    start_time: Option<f64>,
) -> Result<()> {
    let start = match start_time {
        Some(s) if (0.0..1.8e10).contains(&s) => (s * 1e9).round() as u64,
        Some(s) => {
            return Err(Error::Input(format!(
                "start_time = {s} must be seconds since 1970 (0 to 1.8e10)"
            )));
        }
        None => rprkin_app::record::now_ns(),
    };
    let a = arm.get();
    let plan = plan_for(a, trajectory.get(), None)?;
    py.detach(|| -> rprkin_app::Result<()> {
        let (mut writer, name) = OutputWriter::for_file(&path)?;
        rprkin_app::record::write_mcap(
            &writer.stage(&name, OutputKind::File)?,
            &a.robot,
            &plan,
            start,
        )?;
        writer.commit()?;
        Ok(())
    })?;
    Ok(())
}

/// Writes the joint plot of the trajectory to `path` (a PNG): position,
/// velocity and acceleration of every joint over time in degrees or metres,
/// each joint's limits as a band — the picture `render` writes as NAME_joints.png.
#[pyfunction]
pub(crate) fn plot_joints(
    py: Python<'_>,
    arm: &Bound<'_, PyArm>,
    trajectory: &Bound<'_, PyTrajectory>,
    path: PathBuf,
) -> Result<()> {
    rprkin_app::plot::check_png_path(&path)?;
    let a = arm.get();
    let plan = plan_for(a, trajectory.get(), None)?;
    py.detach(|| -> rprkin_app::Result<()> {
        let (mut writer, name) = OutputWriter::for_file(&path)?;
        rprkin_app::plot::write_joint_plot(
            a.robot.model(),
            &plan.trajectory,
            &writer.stage(&name, OutputKind::File)?,
        )?;
        writer.commit()?;
        Ok(())
    })?;
    Ok(())
}
