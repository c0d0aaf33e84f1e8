//! The arm to work on: a model behind the [`Kinematics`] trait, with what the
//! front ends need beside it (URDF text for recordings, a default motion, a view).

use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::sync::{Arc, OnceLock};

use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{Arm4, KinError, Kinematics, Rpr, SerialChain};

use crate::error::Result;
use crate::plan::Motion;
use crate::scene::View;
use crate::visuals::{PackagePaths, Visuals, load_visuals};

/// A kinematic model the application can share between threads.
pub type Model = dyn Kinematics + Send + Sync;

/// An arm with the URDF text recordings attach, its default motion and view.
///
/// Any type implementing [`Kinematics`] becomes one with [`Robot::new`]; the
/// built-in arms come from [`Robot::builtin`], URDF files from
/// [`Robot::from_urdf_file`]. Cheap to clone (the model is shared).
#[derive(Clone)]
pub struct Robot {
    model: Arc<Model>,
    urdf: Option<String>,
    default_motion: Option<Motion>,
    view: Option<View>,
    package_paths: PackagePaths,
    /// What loading the model passed over ([`SerialChain::warnings`]).
    load_warnings: Vec<String>,
    /// The drawable visuals, loaded (meshes read) on first use.
    visuals: Arc<OnceLock<Visuals>>,
}

impl fmt::Debug for Robot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Robot")
            .field("name", &self.model.name())
            .field("joints", &self.model.joint_names())
            .field("default_motion", &self.default_motion)
            .finish_non_exhaustive()
    }
}

/// The arms that ship with rprkin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BuiltinArm {
    /// The three-joint RPR arm of the first lab report.
    Rpr,
    /// The four-joint arm of the second lab report.
    Arm4,
}

impl BuiltinArm {
    /// The names [`FromStr`] accepts: `rpr`, `arm4`.
    pub const NAMES: [&'static str; 2] = ["rpr", "arm4"];

    /// The arm's name.
    pub fn name(self) -> &'static str {
        match self {
            BuiltinArm::Rpr => "rpr",
            BuiltinArm::Arm4 => "arm4",
        }
    }
}

impl fmt::Display for BuiltinArm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BuiltinArm {
    type Err = KinError;

    fn from_str(s: &str) -> std::result::Result<Self, KinError> {
        rprkin_kin::parse_choice(
            "arm",
            s,
            &[BuiltinArm::Rpr, BuiltinArm::Arm4],
            BuiltinArm::name,
        )
    }
}

/// The default demo's start point Ps and final point Pf of the RPR arm
/// (metres): together they move all three joints.
pub const RPR_DEMO: ([f64; 3], [f64; 3]) = ([1.5, 0.0, 1.5], [0.0, 2.0, 1.2]);
/// The four-joint arm's default motion (metres), with tool pitch 0.
pub const ARM4_DEMO: ([f64; 3], [f64; 3]) = ([0.35, 0.0, 0.25], [0.1, 0.3, 0.35]);

impl Robot {
    /// A robot from any model; its URDF is what the model writes ([`Kinematics::urdf`]).
    pub fn new(model: impl Kinematics + Send + Sync + 'static) -> Self {
        Robot::from_shared(Arc::new(model))
    }

    /// A robot from a shared model.
    pub fn from_shared(model: Arc<Model>) -> Self {
        Robot {
            urdf: model.urdf(),
            model,
            default_motion: None,
            view: None,
            package_paths: PackagePaths::from_env(),
            load_warnings: Vec::new(),
            visuals: Arc::new(OnceLock::new()),
        }
    }

    /// A built-in arm with its default dimensions (see [`Robot::rpr`], [`Robot::arm4`]).
    pub fn builtin(kind: BuiltinArm) -> Self {
        match kind {
            BuiltinArm::Rpr => Robot::rpr(Rpr::default()),
            BuiltinArm::Arm4 => Robot::arm4(Arm4::default()),
        }
    }

    /// An RPR arm with its demo motion and the lab report's view volume,
    /// scaled with its dimensions: x, y ∈ [−(s_max + l2), s_max + l2] m,
    /// z ∈ [0, 1.5 (l1 + l2)] m ([−3, 3] and [0, 3] m by default).
    pub fn rpr(arm: Rpr) -> Self {
        let d = arm.dimensions();
        let r = d.s_max + d.l2;
        let view = View::new(
            Point3::new(-r, -r, 0.0),
            Point3::new(r, r, 1.5 * (d.l1 + d.l2)),
        );
        Robot::new(arm)
            .with_default_motion(Motion::inverse(RPR_DEMO.0, RPR_DEMO.1, None))
            .with_view(view)
    }

    /// A four-joint arm with its demo motion (tool pitch 0).
    pub fn arm4(arm: Arm4) -> Self {
        Robot::new(arm).with_default_motion(Motion::inverse(
            ARM4_DEMO.0,
            ARM4_DEMO.1,
            Some((0.0, 0.0)),
        ))
    }

    /// A serial chain from a URDF file, root link to `tip` (default: its only
    /// leaf); recordings attach the file's text. Its meshes are looked for
    /// with the environment's package paths and the folders above the file
    /// (see [`visuals`](crate::visuals)); add packages with
    /// [`with_package_paths`](Robot::with_package_paths).
    ///
    /// # Errors
    /// [`AppError::Kin`](crate::AppError::Kin) with [`KinError::Urdf`] naming
    /// the file (and line) for an unreadable or unsupported URDF.
    pub fn from_urdf_file(path: &Path, tip: Option<&str>) -> Result<Self> {
        let text = rprkin_kin::read_urdf_file(path)?;
        let chain = SerialChain::from_urdf_text(&text, &path.display().to_string(), tip)?;
        let paths = PackagePaths::from_env().with_urdf_file(path);
        let warnings = chain.warnings().to_vec();
        let mut robot = Robot::new(chain).with_urdf(text).with_package_paths(paths);
        robot.load_warnings = warnings;
        Ok(robot)
    }

    /// The same robot with meshes looked for with `paths`.
    pub fn with_package_paths(mut self, paths: PackagePaths) -> Self {
        self.package_paths = paths;
        self.visuals = Arc::new(OnceLock::new());
        self
    }

    /// The same robot with meshes also looked for in these packages
    /// (`--package-path NAME=DIR`), ahead of the ones it has.
    pub fn with_packages(self, packages: &[(String, std::path::PathBuf)]) -> Self {
        let paths = packages
            .iter()
            .fold(self.package_paths.clone(), |p, (name, dir)| {
                p.with_package(name.clone(), dir.clone())
            });
        self.with_package_paths(paths)
    }

    /// The same robot with these model load warnings (what
    /// [`SerialChain::warnings`] reported), listed in [`visuals`](Robot::visuals).
    pub fn with_load_warnings(mut self, warnings: Vec<String>) -> Self {
        self.load_warnings = warnings;
        self.visuals = Arc::new(OnceLock::new());
        self
    }

    /// Where this robot's meshes are looked for.
    pub fn package_paths(&self) -> &PackagePaths {
        &self.package_paths
    }

    /// The robot's drawable visuals: its URDF visuals with meshes found and
    /// read (on the first call; later calls and clones share them), with a
    /// warning for each visual that cannot be drawn.
    pub fn visuals(&self) -> &Visuals {
        self.visuals.get_or_init(|| {
            let mut v = load_visuals(self.model(), &self.package_paths);
            v.warnings.extend(self.load_warnings.iter().cloned());
            v
        })
    }

    /// A serial chain from URDF text (see [`from_urdf_file`](Robot::from_urdf_file)).
    ///
    /// # Errors
    /// As [`from_urdf_file`](Robot::from_urdf_file), with `<string>` as the source.
    pub fn from_urdf_str(xml: &str, tip: Option<&str>) -> Result<Self> {
        let chain = SerialChain::from_urdf_str(xml, tip)?;
        let warnings = chain.warnings().to_vec();
        let mut robot = Robot::new(chain).with_urdf(xml.to_owned());
        robot.load_warnings = warnings;
        Ok(robot)
    }

    /// The same robot with this URDF text for recordings.
    pub fn with_urdf(mut self, urdf: String) -> Self {
        self.urdf = Some(urdf);
        self
    }

    /// The same robot with a default motion (what a run without a motion animates).
    pub fn with_default_motion(mut self, motion: Motion) -> Self {
        self.default_motion = Some(motion);
        self
    }

    /// The same robot with a fixed view volume instead of one around its reach.
    pub fn with_view(mut self, view: View) -> Self {
        self.view = Some(view);
        self
    }

    /// The kinematic model.
    pub fn model(&self) -> &Model {
        &*self.model
    }

    /// The shared model.
    pub fn shared_model(&self) -> Arc<Model> {
        Arc::clone(&self.model)
    }

    /// The arm's name ([`Kinematics::name`]).
    pub fn name(&self) -> &str {
        self.model.name()
    }

    /// URDF text for recordings: the file it came from, or what the model writes.
    pub fn urdf(&self) -> Option<&str> {
        self.urdf.as_deref()
    }

    /// The motion a run without one animates, if the robot has one.
    pub fn default_motion(&self) -> Option<&Motion> {
        self.default_motion.as_ref()
    }

    /// The view volume: the fixed one, or a box around the arm's reach.
    pub fn view(&self) -> View {
        self.view
            .unwrap_or_else(|| View::around_reach(self.model(), self.visuals()))
    }
}
