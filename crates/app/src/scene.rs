//! From an arm and a joint vector to a scene the renderer draws, and the camera that frames it.

use rprkin_kin::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rprkin_kin::{KinError, Kinematics};
use rprkin_render::{Axes, BoxInstance, Camera, Grid, RenderOptions, Renderer, Scene};

use crate::robot::Robot;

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

    /// A box around the arm's reach: the largest distance of a link frame from
    /// the base at 512 spread configurations, plus every box's half-diagonal, plus 10 %.
    pub fn around_reach(arm: &(impl Kinematics + ?Sized)) -> View {
        let mut reach: f64 = 0.0;
        for q in sample_configurations(arm, 512) {
            for f in arm.fk_frames_unchecked(&q) {
                reach = reach.max(f.translation.vector.norm());
            }
        }
        let pad = arm
            .link_boxes()
            .iter()
            .map(|b| 0.5 * b.size.iter().map(|s| s * s).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        let r = ((reach + pad) * 1.1).max(0.1);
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

/// `n` joint vectors spread over the joint space, deterministically: a Weyl
/// sequence (joint i steps by the fractional part of √(i-th prime)) over the
/// limits, rotational joints over at most [−π, π].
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

/// For arms without visuals (a DH table, a URDF without `<visual>`): a bar of
/// `width` metres from each link frame's origin to the next, in turning colours.
fn skeleton(frames: &[Isometry3<f64>], width: f64) -> Vec<BoxInstance> {
    const COLORS: [[f32; 4]; 4] = [
        [0.2, 0.45, 0.8, 1.0],
        [0.95, 0.55, 0.15, 1.0],
        [0.25, 0.7, 0.35, 1.0],
        [0.6, 0.35, 0.75, 1.0],
    ];
    frames
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (w[0].translation.vector, w[1].translation.vector);
            let d = b - a;
            let len = d.norm();
            (len > 1e-9).then_some((a, d, len))
        })
        .enumerate()
        .map(|(k, (a, d, len))| {
            let rot = UnitQuaternion::rotation_between(&Vector3::x(), &d).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            });
            BoxInstance {
                pose: Isometry3::from_parts(Translation3::from(a + 0.5 * d), rot),
                size: [len, width, width],
                color: COLORS[k % 4],
            }
        })
        .collect()
}

/// The scene of `arm` at `q`: its link boxes posed by forward kinematics (or a
/// skeleton of bars between link frames when it has none), the floor grid and
/// world axes of `view`, and `overlay` as the text line.
///
/// # Errors
/// The errors of [`Kinematics::validate`] for `q`.
pub fn arm_scene(
    arm: &(impl Kinematics + ?Sized),
    q: &[f64],
    view: &View,
    overlay: Option<String>,
) -> Result<Scene, KinError> {
    let frames = arm.fk_frames(q)?;
    let extent = view.extent();
    let boxes = if arm.link_boxes().is_empty() {
        skeleton(&frames, extent / 80.0)
    } else {
        arm.link_boxes()
            .iter()
            .filter_map(|b| {
                let frame = frames.get(b.link)?;
                Some(BoxInstance {
                    pose: frame * b.origin,
                    size: b.size,
                    color: b.rgba.map(|c| c as f32),
                })
            })
            .collect()
    };
    Ok(Scene {
        boxes,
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
    arm: &(impl Kinematics + ?Sized),
    q: &[Vec<f64>],
    view: &View,
) -> Result<Vec<Scene>, KinError> {
    let n = q.len();
    q.iter()
        .enumerate()
        .map(|(k, qk)| arm_scene(arm, qk, view, Some(overlay(arm, k, n, qk))))
        .collect()
}
