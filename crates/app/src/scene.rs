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

/// The view volume of an arm: where the camera looks and how big grid and axes are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Lower corner of the view volume, metres.
    pub min: Point3<f64>,
    /// Upper corner, metres.
    pub max: Point3<f64>,
    /// Floor grid spacing, metres (1, 2 or 5 × 10ⁿ, about a sixth of the half-width).
    pub grid_spacing: f64,
}

impl View {
    /// The volume `[min, max]` (metres) with a grid spacing to match.
    pub fn new(min: Point3<f64>, max: Point3<f64>) -> Self {
        View {
            min,
            max,
            grid_spacing: nice_spacing(0.5 * (max.x - min.x).max(max.y - min.y) / 6.0),
        }
    }

    /// A box around the arm's reach: over 512 spread configurations, the
    /// largest distance from the base of a link frame or of a visual's
    /// bounding sphere, plus 10 %.
    pub fn around_reach(arm: &(impl Kinematics + ?Sized), visuals: &Visuals) -> View {
        let spheres: Vec<(usize, Point3<f64>, f64)> = visuals
            .parts
            .iter()
            .map(|p| {
                let (centre, radius) = bounding_sphere(&p.shape);
                (p.link, p.origin * centre, radius)
            })
            .collect();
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
        Camera::framing(self.min, self.max, aspect, VIEW_AZIMUTH, VIEW_ELEVATION)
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

/// The centre (in the part's frame) and radius of a sphere around a part, metres.
fn bounding_sphere(shape: &PartShape) -> (Point3<f64>, f64) {
    let half = |size: [f64; 3]| 0.5 * size.iter().map(|s| s * s).sum::<f64>().sqrt();
    match shape {
        PartShape::Box(size) => (Point3::origin(), half(*size)),
        PartShape::Cylinder { radius, length } => (
            Point3::origin(),
            half([2.0 * radius, 2.0 * radius, *length]),
        ),
        PartShape::Sphere(r) => (Point3::origin(), *r),
        PartShape::Mesh { mesh, scale } => {
            let (lo, hi) = mesh.mesh.bounds();
            let c = Point3::from(std::array::from_fn::<f64, 3, _>(|k| {
                0.5 * f64::from(lo[k] + hi[k]) * scale[k]
            }));
            let size = std::array::from_fn(|k| f64::from(hi[k] - lo[k]) * scale[k].abs());
            (c, half(size))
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
    Ok(Scene {
        solids,
        grid: Some(Grid {
            half_extent: 0.5 * extent,
            spacing: view.grid_spacing,
            ..Grid::default()
        }),
        axes: Some(Axes {
            length: extent / 6.0,
            thickness: extent / 200.0,
        }),
        overlay,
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

/// The scene of every sample of a trajectory, with its overlay line.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for the first bad sample.
pub fn trajectory_scenes(
    robot: &Robot,
    q: &[Vec<f64>],
    view: &View,
) -> Result<Vec<Scene>, KinError> {
    let n = q.len();
    q.iter()
        .enumerate()
        .map(|(k, qk)| arm_scene(robot, qk, view, Some(overlay(robot.model(), k, n, qk))))
        .collect()
}
