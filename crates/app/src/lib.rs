//! The rprkin application library: what every front end (the `rprkin`
//! program, the Python package, the window) runs.
//!
//! One pipeline, in four steps, each a module:
//!
//! * [`robot`]: an arm to work on — a built-in arm, a URDF file, or any type
//!   implementing [`Kinematics`](rprkin_kin::Kinematics) — with the URDF text
//!   that recordings attach, its default motion and view.
//! * [`plan`](mod@plan): a [`MotionRequest`] (forward or inverse mode, joint or
//!   Cartesian path, profile, timing) into a validated [`Plan`]; every timing
//!   default and check lives here.
//! * [`scene`]: a pose into the solids (boxes, cylinders, spheres, meshes),
//!   grid, axes and text the renderer draws, and the camera that frames them;
//!   [`visuals`] finds and loads the robot's mesh files for it.
//! * [`outputs`]: frames, GIF, MCAP ([`record`]) and the joint plot ([`plot`](mod@plot)) written into staging and
//!   committed at one point by the [`OutputWriter`] ([`writer`]).
//!
//! [`animate`] runs them all. The library takes typed values only: parsing
//! command lines or Python arguments is the front ends' job.
//!
//! ```no_run
//! use rprkin_app::{BuiltinArm, MotionRequest, OutputRequest, Robot, animate};
//!
//! let robot = Robot::builtin(BuiltinArm::Rpr);
//! let request = MotionRequest::default_for(&robot)?;
//! let report = animate(&robot, &request, &OutputRequest::new("out"), |_, _| {})?;
//! assert_eq!(report.samples, 60);
//! # Ok::<(), rprkin_app::AppError>(())
//! ```
#![warn(missing_docs)]

mod error;
pub mod gcode;
#[cfg(feature = "live")]
pub mod live;
pub mod outputs;
pub mod plan;
pub mod plot;
pub mod record;
pub mod robot;
pub mod scene;
pub mod visuals;
pub mod workspace;
pub mod writer;

pub use error::{AppError, Result};
pub use gcode::{GcodeOptions, GcodeRun};
pub use outputs::{
    AnimateReport, Cancel, OutputRequest, Outputs, animate, animate_plan, file_stem, write_outputs,
};
pub use plan::{
    MAX_FPS, MAX_SAMPLES, MIN_FPS, Motion, MotionRequest, PathKind, Plan, TimingRequest,
    concatenate, plan, plan_pose, plan_samples, plan_via, resample,
};
pub use robot::{BuiltinArm, Model, Robot};
pub use visuals::{PackagePaths, Visuals};
pub use workspace::{WorkspaceReport, workspace};
pub use writer::{OutputKind, OutputWriter};

/// Video formats (`Outputs::video`).
pub use rprkin_render::VideoFormat;

/// Largest image side, pixels.
pub use rprkin_render::MAX_SIDE as MAX_IMAGE_SIDE;

/// A size typed as `WIDTHxHEIGHT` (or `WIDTHXHEIGHT`), each side from
/// `min` to `max` (in `unit`, named in the messages): what the front ends'
/// `--size` takes.
///
/// ```
/// assert_eq!(rprkin_app::parse_size("640x480", (1, 4096), "px"), Ok((640, 480)));
/// assert!(rprkin_app::parse_size("0x480", (1, 4096), "px").is_err());
/// ```
///
/// # Errors
/// A message naming the text and what is wrong with it.
pub fn parse_size(s: &str, (min, max): (u32, u32), unit: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size \"{s}\" is not WIDTHxHEIGHT"))?;
    let side = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("size \"{s}\": \"{v}\" is not a whole number"))
    };
    let (w, h) = (side(w)?, side(h)?);
    if w < min || h < min || w > max || h > max {
        return Err(format!(
            "size {w}x{h} {unit}: each side must be {min} to {max} {unit}"
        ));
    }
    Ok((w, h))
}
