//! The rprkin window: the labs' GUIs done properly.
//!
//! A slider and a typed field per joint with live tool readouts; inverse mode
//! with every IK branch listed; an animation with a timeline; export of the
//! same files `rprkin animate` writes. The 3-D view is drawn by
//! `rprkin-render` on the window's wgpu device into a texture egui shows.
//! Everything that is not a widget is `rprkin-app` (planning, scenes,
//! outputs) and `rprkin-kin` (FK, IK, validation): the window keeps no
//! kinematics of its own.
//!
//! Start it with `cargo run --release -p rprkin-gui`; `--screenshot FILE`
//! saves the whole window once the arm is drawn and exits.
#![warn(missing_docs)]

pub mod app;
pub mod bench;
pub mod dialog;
pub mod export;
pub mod session;
pub mod viewport;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use clap::Parser;
use clap::builder::TypedValueParser;
use rprkin_app::{BuiltinArm, PackagePaths, Robot};

pub use app::GuiApp;
pub use session::{Mode, Session};

/// Window width and height when none is given, points.
pub const DEFAULT_SIZE: (u32, u32) = (1280, 720);

/// The command line of `rprkin-gui`.
#[derive(Parser, Debug, Clone)]
#[command(
    name = "rprkin-gui",
    version,
    about = "The rprkin window: joint sliders with live readouts, every IK branch, animation with a timeline, and export of frames, GIF and MCAP."
)]
pub struct Args {
    /// Built-in arm to open (default rpr).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(BuiltinArm::NAMES).try_map(|s| s.parse::<BuiltinArm>()), conflicts_with = "urdf")]
    pub arm: Option<BuiltinArm>,
    /// URDF file to open instead of a built-in arm.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// URDF: the link the chain ends at (default: the only leaf link).
    #[arg(long, requires = "urdf", value_name = "LINK")]
    pub tip: Option<String>,
    /// URDF: where `package://NAME/...` meshes are (repeatable).
    #[arg(long = "package-path", value_name = "NAME=DIR", value_parser = PackagePaths::parse_spec)]
    pub package_paths: Vec<(String, PathBuf)>,
    /// Window size in points, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Save a PNG of the whole window once the arm is drawn, then exit.
    #[arg(long, value_name = "FILE")]
    pub screenshot: Option<PathBuf>,
    /// Measure frame rate and latency for this many seconds while a slider
    /// is dragged and while the animation plays, print them as JSON, exit.
    #[arg(long, value_name = "SECONDS")]
    pub bench: Option<f64>,
}

/// `WIDTHxHEIGHT`, each side 200 to 8192 points.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    rprkin_app::parse_size(s, (200, 8192), "points")
}

impl Args {
    /// The robot the window opens.
    ///
    /// # Errors
    /// The URDF's load error (file, line, what is wrong).
    pub fn robot(&self) -> Result<Robot, String> {
        match &self.urdf {
            Some(path) => Robot::from_urdf_file(path, self.tip.as_deref())
                .map(|r| r.with_packages(&self.package_paths))
                .map_err(|e| e.to_string()),
            None => Ok(Robot::builtin(self.arm.unwrap_or(BuiltinArm::Rpr))),
        }
    }
}

/// Opens the window and runs it until it closes. With `--screenshot` or
/// `--bench`, returns what they produced (the saved file, the JSON figures).
///
/// # Errors
/// The robot's load error; no window or no wgpu adapter (with the remedy);
/// a screenshot or benchmark that could not finish.
pub fn run(args: &Args) -> Result<Option<String>, String> {
    let robot = args.robot()?;
    let outcome: Arc<Mutex<Option<Result<String, String>>>> = Arc::new(Mutex::new(None));
    let mut app = GuiApp::new(robot).with_packages(args.package_paths.clone());
    if let Some(path) = &args.screenshot {
        app = app.with_screenshot(path.clone(), Arc::clone(&outcome));
    }
    if let Some(seconds) = args.bench {
        if !(seconds.is_finite() && seconds > 0.0 && seconds <= 600.0) {
            return Err(format!("--bench {seconds}: give 0 to 600 seconds"));
        }
        app = app.with_bench(seconds, Arc::clone(&outcome));
    }
    let (w, h) = args.size;
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([w as f32, h as f32])
            .with_title(format!("rprkin — {}", app.session.robot().name())),
        ..Default::default()
    };
    eframe::run_native("rprkin", options, Box::new(|_cc| Ok(Box::new(app))))
        .map_err(|e| window_error(&e.to_string()))?;
    let taken = outcome.lock().map(|mut o| o.take()).unwrap_or(None);
    match taken {
        Some(Ok(s)) => Ok(Some(s)),
        Some(Err(e)) => Err(e),
        None if args.screenshot.is_some() || args.bench.is_some() => {
            Err("the window closed before it was done".into())
        }
        None => Ok(None),
    }
}

/// A window-system or adapter failure with what to do about it.
fn window_error(cause: &str) -> String {
    format!(
        "cannot open the window: {}. rprkin-gui needs an X11 display (DISPLAY; on Wayland, \
         XWayland) and a wgpu adapter: a GPU driver, or Mesa's software drivers \
         (apt-get install mesa-vulkan-drivers libegl-mesa0). Without a display, run it under \
         xvfb-run, or use `rprkin animate` to write files.",
        cause.trim_end_matches('.')
    )
}
