//! From an arm and a joint vector to a scene the renderer draws, and the camera that frames it.

use rprkin_kin::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rprkin_kin::{KinError, Kinematics};
use rprkin_render::{Axes, Camera, Grid, RenderOptions, Renderer, Scene, Solid, SolidShape};

use crate::robot::Robot;
use crate::visuals::{PartShape, Visuals};

/// Azimuth of the three-quarter view, radians (the lab report's view, from the front right).
pub const VIEW_AZIMUTH: f64 = -0.55;
/// Elevation of the three-quarter view, radians.
pub const VIEW_ELEVATION: f64 = 0.45;

/// Where the camera looks from: azimuth and elevation, radians (see
/// [`Camera::framing`]); the presets and `AZ,EL` in degrees parse from text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewAngles {
    /// Azimuth of the eye about z from +x, radians.
    pub azimuth: f64,
    /// Elevation of the eye above the floor, radians (within ±89°).
    pub elevation: f64,
}

impl ViewAngles {
    /// The three-quarter view, from the front right and above (the lab report's).
    pub const ISO: ViewAngles = ViewAngles {
        azimuth: VIEW_AZIMUTH,
        elevation: VIEW_ELEVATION,
    };
    /// From −y, level: the x–z plane, x to the right, z up.
    pub const FRONT: ViewAngles = ViewAngles {
        azimuth: -std::f64::consts::FRAC_PI_2,
        elevation: 0.0,
    };
    /// From +x, level: the y–z plane, y to the right, z up.
    pub const SIDE: ViewAngles = ViewAngles {
        azimuth: 0.0,
        elevation: 0.0,
    };
    /// From above (89°, so that "up" stays defined): x to the right, y up.
    pub const TOP: ViewAngles = ViewAngles {
        azimuth: -std::f64::consts::FRAC_PI_2,
        elevation: 89f64.to_radians(),
    };
    /// The names [`FromStr`](std::str::FromStr) accepts besides `AZ,EL`.
    pub const NAMES: [&'static str; 4] = ["iso", "front", "side", "top"];
}

impl Default for ViewAngles {
    fn default() -> Self {
        ViewAngles::ISO
    }
}

impl std::str::FromStr for ViewAngles {
    type Err = KinError;

    /// `iso`, `front`, `side`, `top`, or `AZ,EL` in degrees (elevation within ±89°).
    ///
    /// ```
    /// use rprkin_app::scene::ViewAngles;
    /// assert_eq!("front".parse::<ViewAngles>()?, ViewAngles::FRONT);
    /// let v: ViewAngles = "30,20".parse()?;
    /// assert!((v.azimuth - 30f64.to_radians()).abs() < 1e-15);
    /// assert!("30,95".parse::<ViewAngles>().is_err());
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    fn from_str(s: &str) -> Result<Self, KinError> {
        match s {
            "iso" => return Ok(ViewAngles::ISO),
            "front" => return Ok(ViewAngles::FRONT),
            "side" => return Ok(ViewAngles::SIDE),
            "top" => return Ok(ViewAngles::TOP),
            _ => {}
        }
        let bad = || KinError::UnknownName {
            what: "view",
            name: s.to_owned(),
            allowed: "iso, front, side, top, or AZ,EL in degrees".into(),
        };
        let (az, el) = s.split_once(',').ok_or_else(bad)?;
        let az: f64 = az.trim().parse().map_err(|_| bad())?;
        let el: f64 = el.trim().parse().map_err(|_| bad())?;
        if !(az.is_finite() && el.is_finite()) {
            return Err(bad());
        }
        if el.abs() > 89.0 {
            return Err(KinError::InvalidParameter {
                name: "view elevation".into(),
                value: el,
                reason: "must lie within ±89° (straight down or up has no \"up\" direction)".into(),
            });
        }
        Ok(ViewAngles {
            azimuth: az.to_radians(),
            elevation: el.to_radians(),
        })
    }
}

/// Where an animation's swept points are fitted, `[left, bottom, right, top]`
/// in normalised device coordinates: the top eighth free for the overlay.
pub const MOTION_WINDOW: [f64; 4] = [-0.95, -0.92, 0.95, 0.78];

/// Smallest and largest camera zoom (1 frames the view volume).
pub const ZOOM_RANGE: (f64, f64) = (0.1, 10.0);

/// The view volume of an arm: where the camera looks and how big grid and axes are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Lower corner of the view volume, metres.
    pub min: Point3<f64>,
    /// Upper corner, metres.
    pub max: Point3<f64>,
    /// Floor grid spacing, metres (1, 2 or 5 × 10ⁿ, about a sixth of the half-width).
    pub grid_spacing: f64,
    /// Where the camera looks from.
    pub angles: ViewAngles,
    /// Zoom: the camera's distance is divided by it (1 frames the volume).
    pub zoom: f64,
}

impl View {
    /// The volume `[min, max]` (metres) with a grid spacing to match, seen from the three-quarter view.
    pub fn new(min: Point3<f64>, max: Point3<f64>) -> Self {
        View {
            min,
            max,
            grid_spacing: nice_spacing(0.5 * (max.x - min.x).max(max.y - min.y) / 6.0),
            angles: ViewAngles::ISO,
            zoom: 1.0,
        }
    }

    /// The same volume seen from `angles` with `zoom`.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for a zoom outside [`ZOOM_RANGE`].
    pub fn looking(mut self, angles: ViewAngles, zoom: f64) -> Result<Self, KinError> {
        if !(zoom.is_finite() && zoom >= ZOOM_RANGE.0 && zoom <= ZOOM_RANGE.1) {
            return Err(KinError::InvalidParameter {
                name: "zoom".into(),
                value: zoom,
                reason: format!("must lie in [{}, {}]", ZOOM_RANGE.0, ZOOM_RANGE.1),
            });
        }
        self.angles = angles;
        self.zoom = zoom;
        Ok(self)
    }

    /// A box around everything the robot sweeps through over the joint
    /// vectors `qs` (every link frame and every visual's bounding sphere, at
    /// up to 400 samples spread over them) and its base, plus a 5 % margin:
    /// the camera then fits the motion, not the arm's full reach.
    pub fn around_motion(robot: &Robot, qs: &[Vec<f64>]) -> View {
        let arm = robot.model();
        let spheres = part_spheres(robot.visuals());
        let mut lo: Point3<f64> = Point3::origin();
        let mut hi: Point3<f64> = Point3::origin();
        let mut grow = |p: Point3<f64>, r: f64| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k] - r);
                hi[k] = hi[k].max(p[k] + r);
            }
        };
        let step = qs.len().div_ceil(400).max(1);
        for q in qs.iter().step_by(step).chain(qs.last()) {
            let frames = arm.fk_frames_unchecked(q);
            for f in &frames {
                grow(Point3::from(f.translation.vector), 0.0);
            }
            for (link, centre, radius) in &spheres {
                if let Some(f) = frames.get(*link) {
                    grow(f * centre, *radius);
                }
            }
        }
        let size = (hi - lo).norm().max(0.1);
        let pad = Vector3::repeat(0.05 * size);
        let min = lo - pad;
        let mut max = hi + pad;
        // A motion in a plane still gets a volume to look at.
        for k in 0..3 {
            if max[k] - min[k] < 0.02 * size {
                max[k] = min[k] + 0.02 * size;
            }
        }
        View::new(Point3::new(min.x, min.y, min.z.max(lo.z.min(0.0))), max)
    }

    /// A box around the arm's reach: over 512 spread configurations, the
    /// largest distance from the base of a link frame or of a visual's
    /// bounding sphere, plus 10 %.
    pub fn around_reach(arm: &(impl Kinematics + ?Sized), visuals: &Visuals) -> View {
        let spheres = part_spheres(visuals);
        let mut reach: f64 = 0.0;
        for q in sample_configurations(arm, 512) {
            let frames = arm.fk_frames_unchecked(&q);
            for f in &frames {
                reach = reach.max(f.translation.vector.norm());
            }
            for (link, centre, radius) in &spheres {
                if let Some(f) = frames.get(*link) {
                    reach = reach.max((f * centre).coords.norm() + radius);
                }
            }
        }
        let r = (reach * 1.1).max(0.1);
        View::new(Point3::new(-r, -r, 0.0), Point3::new(r, r, r))
    }

    /// The three-quarter camera on this view for an image of `aspect` = width / height.
    pub fn camera(&self, aspect: f64) -> Camera {
        let cam = Camera::framing(
            self.min,
            self.max,
            aspect,
            self.angles.azimuth,
            self.angles.elevation,
        );
        self.zoomed(cam)
    }

    /// The camera for an animation of `robot` through `qs`: it fits what the
    /// arm actually sweeps (every link frame and the corners of every
    /// visual's bounding box, at up to 60 samples spread over the motion, and
    /// the base) rather than this view's box, from this view's angles and
    /// zoom, for an image of `aspect` = width / height.
    pub fn motion_camera(&self, robot: &Robot, qs: &[Vec<f64>], aspect: f64) -> Camera {
        let arm = robot.model();
        let boxes: Vec<(usize, [Point3<f64>; 8])> = robot
            .visuals()
            .parts
            .iter()
            .map(|p| {
                let (c, h) = local_box(&p.shape);
                let corners = std::array::from_fn(|k| {
                    let s = Vector3::new(
                        if k & 1 == 0 { -h[0] } else { h[0] },
                        if k & 2 == 0 { -h[1] } else { h[1] },
                        if k & 4 == 0 { -h[2] } else { h[2] },
                    );
                    p.origin * (c + s)
                });
                (p.link, corners)
            })
            .collect();
        let mut points = vec![Point3::origin()];
        let step = qs.len().div_ceil(60).max(1);
        for q in qs.iter().step_by(step).chain(qs.last()) {
            let frames = arm.fk_frames_unchecked(q);
            points.extend(frames.iter().map(|f| Point3::from(f.translation.vector)));
            for (link, corners) in &boxes {
                if let Some(f) = frames.get(*link) {
                    points.extend(corners.iter().map(|c| f * c));
                }
            }
        }
        // The top eighth stays free for the overlay, a sliver at the bottom for the grid label.
        let cam = Camera::framing_points_in(
            &points,
            aspect,
            self.angles.azimuth,
            self.angles.elevation,
            MOTION_WINDOW,
        );
        self.zoomed(cam)
    }

    /// `cam` moved toward its target by this view's zoom.
    fn zoomed(&self, mut cam: Camera) -> Camera {
        if self.zoom != 1.0 {
            let d = cam.eye - cam.target;
            cam.eye = cam.target + d / self.zoom;
            cam.near /= self.zoom;
        }
        cam
    }

    /// The larger horizontal side of the volume, metres.
    fn extent(&self) -> f64 {
        (self.max.x - self.min.x).max(self.max.y - self.min.y)
    }
}

/// A renderer for images of `(width, height)` pixels, the robot's view and the camera on it.
///
/// # Errors
/// The errors of [`Renderer::new`] (no adapter, a bad size).
pub fn open_view(
    robot: &Robot,
    (width, height): (u32, u32),
) -> rprkin_render::Result<(Renderer, View, Camera)> {
    let renderer = Renderer::new(RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    })?;
    let view = robot.view();
    let camera = view.camera(f64::from(width) / f64::from(height));
    Ok((renderer, view, camera))
}

/// The centre and half-extents of a part's bounding box in the part's frame, metres.
fn local_box(shape: &PartShape) -> (Point3<f64>, [f64; 3]) {
    match shape {
        PartShape::Box(size) => (Point3::origin(), size.map(|s| 0.5 * s)),
        PartShape::Cylinder { radius, length } => {
            (Point3::origin(), [*radius, *radius, 0.5 * length])
        }
        PartShape::Sphere(r) => (Point3::origin(), [*r; 3]),
        PartShape::Mesh { mesh, scale } => {
            let (lo, hi) = mesh.mesh.bounds();
            (
                Point3::from(std::array::from_fn::<f64, 3, _>(|k| {
                    0.5 * f64::from(lo[k] + hi[k]) * scale[k]
                })),
                std::array::from_fn(|k| 0.5 * f64::from(hi[k] - lo[k]) * scale[k].abs()),
            )
        }
    }
}

/// Each part's link and bounding sphere (centre in the link frame, radius), metres.
fn part_spheres(visuals: &Visuals) -> Vec<(usize, Point3<f64>, f64)> {
    visuals
        .parts
        .iter()
        .map(|p| {
            let (centre, radius) = bounding_sphere(&p.shape);
            (p.link, p.origin * centre, radius)
        })
        .collect()
}

/// The centre (in the part's frame) and radius of a sphere around a part,
/// metres: the sphere itself, or the one through the corners of its box.
fn bounding_sphere(shape: &PartShape) -> (Point3<f64>, f64) {
    match shape {
        PartShape::Sphere(r) => (Point3::origin(), *r),
        _ => {
            let (centre, half) = local_box(shape);
            (centre, half.iter().map(|h| h * h).sum::<f64>().sqrt())
        }
    }
}

/// `n` joint vectors spread over the joint space, deterministically: a Weyl
/// sequence (joint i steps by the fractional part of √(i-th prime)) over
/// [`Joint::sampling_range`](rprkin_kin::Joint::sampling_range) (the limits;
/// [−π, π] for joints without finite limits).
pub fn sample_configurations(arm: &(impl Kinematics + ?Sized), n: usize) -> Vec<Vec<f64>> {
    const STEPS: [f64; 8] = [2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0];
    (0..n)
        .map(|k| {
            arm.joints()
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let (lo, hi) = j.sampling_range();
                    let t = (k as f64 * STEPS[i % 8].sqrt()).fract();
                    lo + t * (hi - lo)
                })
                .collect()
        })
        .collect()
}

/// 1, 2 or 5 times a power of ten, at least `x`.
fn nice_spacing(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= x)
        .unwrap_or(10.0 * p)
}

/// The bars [`arm_scene`] draws for links without a visual, fixed in their
/// link's frame: for link `i`, the box (its pose in link `i`'s frame and
/// size, metres) from the frame's origin to link `i + 1`'s, where that offset
/// does not move with the joints (it does for a prismatic joint, whose bar
/// is then left out). For recordings, whose shapes are frame-locked.
pub fn link_bars(robot: &Robot, view: &View) -> Vec<(usize, Isometry3<f64>, [f64; 3])> {
    let arm = robot.model();
    let visuals = robot.visuals();
    let width = view.extent() / 80.0;
    let configs = sample_configurations(arm, 3);
    let relative = |q: &[f64]| {
        let f = arm.fk_frames_unchecked(q);
        f.windows(2)
            .map(|w| w[0].inverse() * w[1])
            .collect::<Vec<_>>()
    };
    let mid = relative(&arm.mid_configuration());
    let others: Vec<Vec<Isometry3<f64>>> = configs.iter().map(|q| relative(q)).collect();
    let mut out = Vec::new();
    for (i, rel) in mid.iter().enumerate() {
        if visuals.link_has_parts(i) {
            continue;
        }
        let d = rel.translation.vector;
        let fixed = others
            .iter()
            .all(|o| (o[i].translation.vector - d).norm() < 1e-9);
        let len = d.norm();
        if !fixed || len < 1e-9 {
            continue;
        }
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        });
        out.push((
            i,
            Isometry3::from_parts(Translation3::from(0.5 * d), rot),
            [len, width, width],
        ));
    }
    out
}

/// For links without a drawable visual (a DH table, a URDF link without
/// `<visual>`, a mesh that was not found): a bar of `width` metres from the
/// link frame's origin to the next frame, in turning colours.
fn skeleton(frames: &[Isometry3<f64>], width: f64, bare: impl Fn(usize) -> bool) -> Vec<Solid> {
    const COLORS: [[f32; 4]; 4] = [
        [0.2, 0.45, 0.8, 1.0],
        [0.95, 0.55, 0.15, 1.0],
        [0.25, 0.7, 0.35, 1.0],
        [0.6, 0.35, 0.75, 1.0],
    ];
    frames
        .windows(2)
        .enumerate()
        .filter_map(|(k, w)| {
            let (a, b) = (w[0].translation.vector, w[1].translation.vector);
            let d = b - a;
            let len = d.norm();
            (len > 1e-9 && bare(k)).then_some((k, a, d, len))
        })
        .map(|(k, a, d, len)| {
            let rot = UnitQuaternion::rotation_between(&Vector3::x(), &d).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            });
            Solid::cuboid(
                Isometry3::from_parts(Translation3::from(a + 0.5 * d), rot),
                [len, width, width],
                COLORS[k % 4],
            )
        })
        .collect()
}

/// The scene of `robot` at `q`: its visuals (boxes, cylinders, spheres,
/// meshes) posed by forward kinematics, a bar for each link without one, the
/// floor grid and world axes of `view`, and `overlay` as the text line.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for `q`.
pub fn arm_scene(
    robot: &Robot,
    q: &[f64],
    view: &View,
    overlay: Option<String>,
) -> Result<Scene, KinError> {
    let arm = robot.model();
    let visuals = robot.visuals();
    let frames = arm.fk_frames(q)?;
    let extent = view.extent();
    let mut solids = skeleton(&frames, extent / 80.0, |k| !visuals.link_has_parts(k));
    solids.extend(visuals.parts.iter().filter_map(|p| {
        let pose = frames.get(p.link)? * p.origin;
        let (shape, size) = match &p.shape {
            PartShape::Box(size) => (SolidShape::Box, *size),
            PartShape::Cylinder { radius, length } => {
                (SolidShape::Cylinder, [2.0 * radius, 2.0 * radius, *length])
            }
            PartShape::Sphere(r) => (SolidShape::Sphere, [2.0 * r; 3]),
            PartShape::Mesh { mesh, scale } => (SolidShape::Mesh(mesh.mesh.clone()), *scale),
        };
        Some(Solid {
            shape,
            pose,
            size,
            color: p.rgba,
        })
    }));
    // The grid covers the view volume (centred on the base, as the floor is).
    let half = [view.min.x, view.max.x, view.min.y, view.max.y]
        .iter()
        .fold(0.5 * extent, |h, v| h.max(v.abs()));
    let half = (half / view.grid_spacing).ceil() * view.grid_spacing;
    Ok(Scene {
        solids,
        grid: Some(Grid {
            half_extent: half,
            spacing: view.grid_spacing,
            ..Grid::default()
        }),
        axes: Some(Axes {
            length: extent / 6.0,
            thickness: extent / 200.0,
        }),
        overlay,
        labels: Vec::new(),
        footer: None,
    })
}

/// A number with a true minus sign (U+2212), as the pictures print it.
fn signed(text: String) -> String {
    text.replace('-', "−")
}

/// One line of frame text: frame number, each joint by its display name in
/// display units (degrees, metres), and the tool point.
pub fn overlay(arm: &(impl Kinematics + ?Sized), k: usize, n: usize, q: &[f64]) -> String {
    let mut s = format!("frame {}/{n}", k + 1);
    for (j, v) in arm.joints().iter().zip(q) {
        let unit = j.display_unit();
        let digits = if j.kind.is_rotational() { 1 } else { 2 };
        let value = signed(format!("{:.digits$}", unit.from_si(*v)));
        s.push_str(&format!("  {} {value}{}", j.display_name(), unit.suffix()));
    }
    let c = arm.fk_point_unchecked(q);
    s.push_str(&signed(format!(
        "  C ({:.2}, {:.2}, {:.2}) m",
        c.x, c.y, c.z
    )));
    s
}

/// What an animation's frames show besides the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decorations {
    /// The tool's path as a polyline, the part already travelled brighter. Default on.
    pub path: bool,
    /// The start and target tool points as markers (labelled Ps and Pf in inverse mode). Default on.
    pub markers: bool,
    /// Every link frame's x, y, z axes (red, green, blue). Default off.
    pub triads: bool,
    /// The grid spacing written at the bottom left. Default on.
    pub grid_label: bool,
}

impl Default for Decorations {
    fn default() -> Self {
        Decorations {
            path: true,
            markers: true,
            triads: false,
            grid_label: true,
        }
    }
}

/// Most segments of a drawn tool path (longer paths are drawn through every k-th sample).
const MAX_PATH_SEGMENTS: usize = 100;

const TRAVELLED: [f32; 4] = [0.95, 0.42, 0.08, 1.0];
const AHEAD: [f32; 4] = [0.62, 0.66, 0.74, 1.0];
const START: [f32; 4] = [0.15, 0.65, 0.3, 1.0];
const TARGET: [f32; 4] = [0.85, 0.18, 0.18, 1.0];

/// A marker sphere at `p` sized for `view`, in the colour of an animation's
/// target marker (a window's IK target).
pub fn target_marker(view: &View, p: Point3<f64>) -> Solid {
    marker(view, p, TARGET)
}

/// A marker sphere at `p`, `view`'s extent / 45 across.
fn marker(view: &View, p: Point3<f64>, color: [f32; 4]) -> Solid {
    Solid {
        shape: SolidShape::Sphere,
        pose: Isometry3::translation(p.x, p.y, p.z),
        size: [view.extent() / 45.0; 3],
        color,
    }
}

/// A thin bar (a box: 12 triangles, where a cylinder has 384 and a path has
/// hundreds of segments) from `a` to `b`, `width` across.
fn segment(a: Point3<f64>, b: Point3<f64>, width: f64, color: [f32; 4]) -> Option<Solid> {
    let d = b - a;
    let len = d.norm();
    (len > 1e-12).then(|| {
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        Solid {
            shape: SolidShape::Box,
            pose: Isometry3::from_parts(Translation3::from(a.coords + 0.5 * d), rot),
            size: [width, width, len],
            color,
        }
    })
}

/// A grid spacing for people: `grid 0.5 m`, `grid 20 mm`.
fn spacing_text(s: f64) -> String {
    if s >= 1.0 {
        format!("grid {} m", s)
    } else if s >= 0.01 {
        format!("grid {} cm", (s * 100.0 * 1e6).round() / 1e6)
    } else {
        format!("grid {} mm", (s * 1000.0 * 1e6).round() / 1e6)
    }
}

/// The frames of an animation: the arm at every sample of `q` with its
/// overlay, and the `decorations` (tool path, start and target markers, link
/// triads, grid label). `motion` gives the markers' labels.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for the first bad sample.
pub fn animation_scenes(
    robot: &Robot,
    q: &[Vec<f64>],
    motion: Option<&crate::plan::Motion>,
    view: &View,
    decorations: &Decorations,
) -> Result<Vec<Scene>, KinError> {
    let anim = Animation::new(robot, q, motion, view, decorations);
    (0..q.len()).map(|k| anim.scene(k)).collect()
}

/// An animation's frames made one at a time (see [`animation_scenes`]): the
/// tool path is computed once, each scene on demand.
pub struct Animation<'a> {
    robot: &'a Robot,
    q: &'a [Vec<f64>],
    view: &'a View,
    decorations: Decorations,
    points: Vec<Point3<f64>>,
    stops: Vec<usize>,
    inverse: bool,
}

impl<'a> Animation<'a> {
    /// The animation of `robot` through `q` (see [`animation_scenes`]).
    pub fn new(
        robot: &'a Robot,
        q: &'a [Vec<f64>],
        motion: Option<&crate::plan::Motion>,
        view: &'a View,
        decorations: &Decorations,
    ) -> Self {
        let arm = robot.model();
        let n = q.len();
        let points: Vec<Point3<f64>> = q.iter().map(|qk| arm.fk_point_unchecked(qk)).collect();
        let step = n.div_ceil(MAX_PATH_SEGMENTS).max(1);
        let mut stops: Vec<usize> = (0..n).step_by(step).collect();
        if n > 0 && stops.last() != Some(&(n - 1)) {
            stops.push(n - 1);
        }
        Animation {
            robot,
            q,
            view,
            decorations: *decorations,
            points,
            stops,
            inverse: matches!(motion, Some(crate::plan::Motion::Inverse { .. })),
        }
    }

    /// Frames in the animation.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// Whether it has no frames.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Frame `k`'s scene.
    ///
    /// # Errors
    /// The errors of [`Kinematics::validate`] for sample `k`.
    ///
    /// # Panics
    /// If `k` is not below [`len`](Animation::len).
    pub fn scene(&self, k: usize) -> Result<Scene, KinError> {
        let (arm, view, n) = (self.robot.model(), self.view, self.q.len());
        let extent = view.extent();
        let width = extent / 300.0;
        let marker = extent / 45.0;
        let qk = &self.q[k];
        let mut scene = arm_scene(self.robot, qk, view, Some(overlay(arm, k, n, qk)))?;
        let points = &self.points;
        if self.decorations.path {
            for w in self.stops.windows(2) {
                let color = if w[1] <= k { TRAVELLED } else { AHEAD };
                scene
                    .solids
                    .extend(segment(points[w[0]], points[w[1]], width, color));
            }
        }
        if self.decorations.markers && n > 0 {
            for (p, color, label) in [(points[0], START, "Ps"), (points[n - 1], TARGET, "Pf")] {
                scene.solids.push(self::marker(view, p, color));
                if self.inverse {
                    scene
                        .labels
                        .push((p + Vector3::new(0.0, 0.0, 1.6 * marker), label.to_owned()));
                }
            }
        }
        if self.decorations.triads {
            let len = extent / 14.0;
            for f in arm.fk_frames_unchecked(qk) {
                let o = Point3::from(f.translation.vector);
                for (axis, color) in [
                    (Vector3::x(), [0.85, 0.15, 0.15, 1.0]),
                    (Vector3::y(), [0.15, 0.65, 0.2, 1.0]),
                    (Vector3::z(), [0.15, 0.3, 0.9, 1.0]),
                ] {
                    scene.solids.extend(segment(
                        o,
                        o + f.rotation * axis * len,
                        width * 1.5,
                        color,
                    ));
                }
            }
        }
        if self.decorations.grid_label {
            scene.footer = Some(spacing_text(view.grid_spacing));
        }
        Ok(scene)
    }
}
