//! What a frame shows: posed solids (boxes, cylinders, spheres, meshes), a floor grid, world axes, a line of text; and the camera.

use std::sync::Arc;

use nalgebra::{Isometry3, Matrix4, Point3, Vector3};

use crate::error::{RenderError, Result};

/// An RGBA colour, sRGB-encoded components in [0, 1] (as a colour picker shows them).
pub type Rgba = [f32; 4];

/// A triangle mesh to draw, in its own frame (metres): a triangle list of
/// positions with a normal per vertex, and the file's own colour if it has one.
///
/// Share it with an [`Arc`]: the renderer uploads each mesh once (keyed by the
/// `Arc`'s allocation) and poses it per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    color: Option<Rgba>,
}

impl TriMesh {
    /// A mesh from vertex positions and triangles (indices into `positions`,
    /// counter-clockwise seen from outside), with `normals` per vertex when
    /// the file has them, else flat normals per triangle.
    ///
    /// # Errors
    /// [`RenderError::InvalidScene`] for an index out of range, a non-finite
    /// position, or a normal count that does not match the positions.
    pub fn new(
        positions: &[[f32; 3]],
        normals: Option<&[[f32; 3]]>,
        triangles: &[[u32; 3]],
        color: Option<Rgba>,
    ) -> Result<Self> {
        let bad = |what: &str, value: f64, allowed: &'static str| RenderError::InvalidScene {
            what: what.into(),
            value,
            allowed,
        };
        if let Some(n) = normals
            && n.len() != positions.len()
        {
            return Err(bad(
                "mesh normals",
                n.len() as f64,
                "one normal per vertex position",
            ));
        }
        if let Some(v) = positions.iter().flatten().find(|v| !v.is_finite()) {
            return Err(bad("mesh vertex", f64::from(*v), "finite numbers"));
        }
        let mut p = Vec::with_capacity(3 * triangles.len());
        let mut nrm = Vec::with_capacity(3 * triangles.len());
        for t in triangles {
            let mut corner = [[0.0f32; 3]; 3];
            for (c, &i) in corner.iter_mut().zip(t) {
                *c = *positions
                    .get(i as usize)
                    .ok_or_else(|| bad("mesh index", f64::from(i), "an index of a vertex"))?;
            }
            let [a, b, c] = corner.map(Vector3::from);
            let flat = (b - a).cross(&(c - a));
            let flat = if flat.norm() > 0.0 {
                flat.normalize()
            } else {
                Vector3::z()
            };
            for (k, &i) in t.iter().enumerate() {
                p.push(corner[k]);
                let n = normals
                    .map(|n| Vector3::from(n[i as usize]))
                    .filter(|n| n.iter().all(|v| v.is_finite()) && n.norm() > 0.0)
                    .map_or(flat, |n| n.normalize());
                nrm.push([n.x, n.y, n.z]);
            }
        }
        if let Some(c) = color
            && !c.iter().all(|v| (0.0..=1.0).contains(v))
        {
            return Err(bad("mesh colour", f64::from(c[0]), "values in [0, 1]"));
        }
        Ok(TriMesh {
            positions: p,
            normals: nrm,
            color,
        })
    }

    /// Triangles in the mesh.
    pub fn triangle_count(&self) -> usize {
        self.positions.len() / 3
    }

    /// The mesh's own colour (from its file), if it has one.
    pub fn color(&self) -> Option<Rgba> {
        self.color
    }

    /// Triangle-list corner positions (three per triangle), metres.
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    /// Lower and upper corners of the mesh's axis-aligned bounds (zeros when empty).
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        if self.positions.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }

    pub(crate) fn normals(&self) -> &[[f32; 3]] {
        &self.normals
    }
}

/// What a [`Solid`] is.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidShape {
    /// A box spanning ±size/2 along its frame's axes.
    Box,
    /// A cylinder about its frame's z axis, `size` = (2r, 2r, length).
    Cylinder,
    /// A sphere (an ellipsoid for unequal sizes), `size` = (2r, 2r, 2r).
    Sphere,
    /// A triangle mesh, `size` = its scale along x, y, z.
    Mesh(Arc<TriMesh>),
}

/// A lit solid to draw: its shape, its pose in the world, its size, its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// What to draw.
    pub shape: SolidShape,
    /// Pose of the solid's frame (a box's or cylinder's centre, a mesh's origin).
    pub pose: Isometry3<f64>,
    /// Full extents along the frame's x, y, z, metres (each > 0); for a mesh,
    /// its scale (non-zero; negative mirrors).
    pub size: [f64; 3],
    /// sRGB colour; alpha is written but solids are drawn opaque.
    pub color: Rgba,
}

impl Solid {
    /// A box with its centre at `pose`.
    pub fn cuboid(pose: Isometry3<f64>, size: [f64; 3], color: Rgba) -> Self {
        Solid {
            shape: SolidShape::Box,
            pose,
            size,
            color,
        }
    }

    /// A box from a link frame: `frame` is the link frame, `center` the box centre in it.
    pub fn in_frame(frame: &Isometry3<f64>, center: [f64; 3], size: [f64; 3], color: Rgba) -> Self {
        Solid::cuboid(
            frame * nalgebra::Translation3::new(center[0], center[1], center[2]),
            size,
            color,
        )
    }
}

/// A square floor grid in the z = 0 plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Half extent in x and y, metres: lines span [−half, half].
    pub half_extent: f64,
    /// Line spacing, metres.
    pub spacing: f64,
    /// sRGB colour of the lines.
    pub color: Rgba,
}

impl Default for Grid {
    fn default() -> Self {
        Grid {
            half_extent: 3.0,
            spacing: 0.5,
            color: [0.62, 0.64, 0.68, 1.0],
        }
    }
}

/// World axes from the origin, red x, green y, blue z, labelled at their ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Length of each axis, metres.
    pub length: f64,
    /// Thickness of the axis bars, metres.
    pub thickness: f64,
}

impl Default for Axes {
    fn default() -> Self {
        Axes {
            length: 1.0,
            thickness: 0.03,
        }
    }
}

/// One frame's content.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Lit solids.
    pub solids: Vec<Solid>,
    /// Floor grid, if any.
    pub grid: Option<Grid>,
    /// World axes, if any.
    pub axes: Option<Axes>,
    /// Overlay text at the top left, if any: wrapped onto more lines at its
    /// double spaces where it would run off the frame.
    pub overlay: Option<String>,
    /// Text labels at world points (drawn centred on the point's image, where in view).
    pub labels: Vec<(Point3<f64>, String)>,
    /// One line of text at the bottom left (for example the grid spacing), if any.
    pub footer: Option<String>,
}

impl Scene {
    /// Every text drawn at a world point: the axis labels (x, y, z) then
    /// [`Scene::labels`] — what a front end drawing its own text writes over
    /// a [`TextureRenderer`](crate::TextureRenderer) image.
    pub fn text_anchors(&self) -> Vec<(Point3<f64>, String)> {
        let mut out: Vec<(Point3<f64>, String)> = self
            .axes
            .iter()
            .flat_map(|a| crate::mesh::axis_label_points(a).map(|(c, p)| (p, c.to_string())))
            .collect();
        out.extend(self.labels.iter().cloned());
        out
    }

    /// Checks every number a user can pass: finite poses, sizes > 0, colours in [0, 1], grid and axes sizes.
    ///
    /// # Errors
    /// [`RenderError::InvalidScene`] naming the item and the value.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: String, value: f64, allowed: &'static str| RenderError::InvalidScene {
            what,
            value,
            allowed,
        };
        for (i, b) in self.solids.iter().enumerate() {
            let t = b.pose.translation.vector;
            let r = b.pose.rotation.coords;
            if let Some(v) = t.iter().chain(r.iter()).find(|v| !v.is_finite()) {
                return Err(bad(format!("solid {i} pose"), *v, "finite numbers"));
            }
            let mesh = matches!(b.shape, SolidShape::Mesh(_));
            for (k, s) in b.size.iter().enumerate() {
                let ok = s.is_finite() && if mesh { *s != 0.0 } else { *s > 0.0 };
                if !ok {
                    return Err(bad(
                        format!("solid {i} size[{k}]"),
                        *s,
                        if mesh {
                            "a finite, non-zero scale"
                        } else {
                            "a finite length > 0 m"
                        },
                    ));
                }
            }
            for (k, c) in b.color.iter().enumerate() {
                if !(0.0..=1.0).contains(c) {
                    return Err(bad(
                        format!("solid {i} color[{k}]"),
                        f64::from(*c),
                        "a value in [0, 1]",
                    ));
                }
            }
        }
        if let Some(g) = &self.grid {
            for (what, v) in [
                ("grid half_extent", g.half_extent),
                ("grid spacing", g.spacing),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(what.into(), v, "a finite length > 0 m"));
                }
            }
            if g.half_extent / g.spacing > 1000.0 {
                return Err(bad(
                    "grid spacing".into(),
                    g.spacing,
                    "at most 1000 lines each side",
                ));
            }
        }
        if let Some(a) = &self.axes {
            for (what, v) in [("axes length", a.length), ("axes thickness", a.thickness)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(what.into(), v, "a finite length > 0 m"));
                }
            }
        }
        Ok(())
    }
}

/// A perspective camera: look-at pose and vertical field of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position, metres.
    pub eye: Point3<f64>,
    /// Point looked at, metres.
    pub target: Point3<f64>,
    /// Up direction (z up by default).
    pub up: Vector3<f64>,
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// Near clipping distance, metres.
    pub near: f64,
    /// Far clipping distance, metres.
    pub far: f64,
}

impl Camera {
    /// A camera at `eye` looking at `target`, z up, 40° vertical field of view.
    pub fn look_at(eye: Point3<f64>, target: Point3<f64>) -> Self {
        let d = (eye - target).norm();
        Camera {
            eye,
            target,
            up: Vector3::z(),
            fov_y: 40f64.to_radians(),
            near: (d * 0.01).max(1e-3),
            far: d * 10.0 + 10.0,
        }
    }

    /// A camera that frames the axis-aligned view volume `[min, max]` (metres)
    /// for an image of `aspect` = width / height, seen from azimuth `azimuth`
    /// and elevation `elevation` (radians; azimuth 0 looks along −x… from +x).
    ///
    /// The camera stands as near as it can with all eight corners inside 95 % of
    /// the frame, shifted sideways so that they are centred in it. (One
    /// algorithm, bisect the distance then re-centre, four rounds; its closures
    /// share the corners and the view direction, so it stays one function.)
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use rprkin_render::Camera;
    /// let cam = Camera::framing(Point3::new(-3.0, -3.0, 0.0), Point3::new(3.0, 3.0, 3.0), 4.0 / 3.0, 0.6, 0.45);
    /// assert!(cam.validate().is_ok());
    /// ```
    pub fn framing(
        min: Point3<f64>,
        max: Point3<f64>,
        aspect: f64,
        azimuth: f64,
        elevation: f64,
    ) -> Self {
        let corners: Vec<Point3<f64>> = (0..8)
            .map(|k| {
                Point3::new(
                    if k & 1 == 0 { min.x } else { max.x },
                    if k & 2 == 0 { min.y } else { max.y },
                    if k & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        Camera::framing_points(&corners, aspect, azimuth, elevation)
    }

    /// A camera that frames every point of `points` (metres; at least one)
    /// as [`Camera::framing`] frames a box's corners: as near as it can with
    /// all of them inside 95 % of the frame, centred.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use rprkin_render::Camera;
    /// let pts = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.5, 2.0)];
    /// assert!(Camera::framing_points(&pts, 4.0 / 3.0, 0.6, 0.45).validate().is_ok());
    /// ```
    pub fn framing_points(
        points: &[Point3<f64>],
        aspect: f64,
        azimuth: f64,
        elevation: f64,
    ) -> Self {
        Camera::framing_points_in(
            points,
            aspect,
            azimuth,
            elevation,
            [-0.95, -0.95, 0.95, 0.95],
        )
    }

    /// As [`Camera::framing_points`], fitting the points into `window`
    /// instead: `[left, bottom, right, top]` in normalised device coordinates
    /// (−1 to 1; for example a top of 0.75 keeps the top eighth free for text).
    pub fn framing_points_in(
        points: &[Point3<f64>],
        aspect: f64,
        azimuth: f64,
        elevation: f64,
        window: [f64; 4],
    ) -> Self {
        let [wx0, wy0, wx1, wy1] = window;
        let (wcx, wcy) = (0.5 * (wx0 + wx1), 0.5 * (wy0 + wy1));
        let scale = (0.5 * (wx1 - wx0)).min(0.5 * (wy1 - wy0)).clamp(0.05, 1.0);
        let (mut min, mut max) = (Point3::origin(), Point3::origin());
        if let Some(first) = points.first() {
            (min, max) = (*first, *first);
        }
        for p in points {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        let radius = (0.5 * (max - min).norm()).max(1e-3);
        let dir = Vector3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        let fov_y = 40f64.to_radians();
        let at = |target: Point3<f64>, distance: f64| Camera {
            eye: target + dir * distance,
            target,
            up: Vector3::z(),
            fov_y,
            near: (distance - 2.0 * radius).max(distance * 0.02),
            far: distance + radius * 2.0,
        };
        let corners = points;
        // The corners' extent in normalised device coordinates, or None if one is behind the eye.
        let extent = |cam: &Camera| {
            let m = cam.view_proj(aspect);
            let mut e = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for p in corners {
                let c = m * p.to_homogeneous();
                if c.w <= 0.0 {
                    return None;
                }
                let (x, y) = (c.x / c.w, c.y / c.w);
                e = [e[0].min(x), e[1].min(y), e[2].max(x), e[3].max(y)];
            }
            Some(e)
        };
        let fits = |cam: &Camera| {
            extent(cam).is_some_and(|e| e[0] >= wx0 && e[1] >= wy0 && e[2] <= wx1 && e[3] <= wy1)
        };
        // The bounding sphere's fit always suffices; bisect for the nearest distance that fits,
        // then shift the target so the corners' extent is centred, and fit again.
        let fov_x = 2.0 * ((0.5 * fov_y).tan() * aspect).atan();
        let far_enough = 2.0 * radius / (0.5 * fov_y.min(fov_x)).sin() / scale;
        let right = dir.cross(&Vector3::z()).normalize() * -1.0;
        let cam_up = right.cross(&-dir).normalize();
        let mut target = nalgebra::center(&min, &max);
        let mut distance = far_enough;
        for _ in 0..4 {
            let (mut lo, mut hi) = (0.0, far_enough);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if fits(&at(target, mid)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            distance = hi;
            let Some(e) = extent(&at(target, distance)) else {
                break;
            };
            // Centre the extent on the window's centre.
            let (cx, cy) = (0.5 * (e[0] + e[2]) - wcx, 0.5 * (e[1] + e[3]) - wcy);
            let half_h = distance * (0.5 * fov_y).tan();
            target += right * (cx * half_h * aspect) + cam_up * (cy * half_h);
        }
        let cam = at(target, distance);
        if fits(&cam) {
            cam
        } else {
            at(nalgebra::center(&min, &max), far_enough)
        }
    }

    /// Projection × view, mapping world points to wgpu clip space (depth in [0, 1]).
    pub fn view_proj(&self, aspect: f64) -> Matrix4<f64> {
        let view = Matrix4::look_at_rh(&self.eye, &self.target, &self.up);
        let proj =
            nalgebra::Perspective3::new(aspect, self.fov_y, self.near, self.far).to_homogeneous();
        // OpenGL's clip z in [−w, w] to wgpu's [0, w].
        #[rustfmt::skip]
        let gl_to_wgpu = Matrix4::new(
            1.0, 0.0, 0.0, 0.0,
            0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, 0.5, 0.5,
            0.0, 0.0, 0.0, 1.0,
        );
        gl_to_wgpu * proj * view
    }

    /// Checks that the camera is usable: finite, eye ≠ target, up not along the view direction, 0 < near < far, 0 < fov < π.
    ///
    /// # Errors
    /// [`RenderError::InvalidScene`] naming the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str, value: f64, allowed: &'static str| {
            Err(RenderError::InvalidScene {
                what: format!("camera {what}"),
                value,
                allowed,
            })
        };
        for v in self
            .eye
            .iter()
            .chain(self.target.iter())
            .chain(self.up.iter())
        {
            if !v.is_finite() {
                return bad("position", *v, "finite numbers");
            }
        }
        let dir = self.target - self.eye;
        if dir.norm() < 1e-9 {
            return bad("eye-target distance", dir.norm(), "> 0 m");
        }
        if dir.normalize().cross(&self.up).norm() < 1e-9 {
            return bad("up", 0.0, "a direction not along the view direction");
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f64::consts::PI) {
            return bad("fov_y", self.fov_y, "in (0, π) rad");
        }
        if !(self.near > 0.0 && self.far > self.near && self.far.is_finite()) {
            return bad("near", self.near, "0 < near < far");
        }
        Ok(())
    }

    /// Pixel coordinates (x right, y down) of a world point in a `width` × `height` image, if in front of the camera.
    pub fn project(&self, p: &Point3<f64>, width: u32, height: u32) -> Option<(f64, f64)> {
        let m = self.view_proj(f64::from(width) / f64::from(height));
        let c = m * p.to_homogeneous();
        if c.w <= 1e-9 {
            return None;
        }
        let (nx, ny) = (c.x / c.w, c.y / c.w);
        Some((
            (nx + 1.0) * 0.5 * f64::from(width),
            (1.0 - ny) * 0.5 * f64::from(height),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_puts_the_whole_volume_in_the_image() {
        let (w, h) = (640, 480);
        let min = Point3::new(-3.0, -3.0, 0.0);
        let max = Point3::new(3.0, 3.0, 3.0);
        let cam = Camera::framing(min, max, 640.0 / 480.0, 0.65, 0.42);
        cam.validate().unwrap();
        for corner in 0..8 {
            let p = Point3::new(
                if corner & 1 == 0 { min.x } else { max.x },
                if corner & 2 == 0 { min.y } else { max.y },
                if corner & 4 == 0 { min.z } else { max.z },
            );
            let (x, y) = cam.project(&p, w, h).unwrap();
            assert!(
                (0.0..640.0).contains(&x) && (0.0..480.0).contains(&y),
                "corner {p} at ({x}, {y})"
            );
        }
    }

    #[test]
    fn target_projects_to_the_image_centre_and_depth_is_in_range() {
        let cam = Camera::look_at(Point3::new(4.0, 0.0, 2.0), Point3::new(0.0, 0.0, 1.0));
        let (x, y) = cam.project(&cam.target, 333, 250).unwrap();
        assert!((x - 166.5).abs() < 1e-9 && (y - 125.0).abs() < 1e-9);
        let c = cam.view_proj(333.0 / 250.0) * cam.target.to_homogeneous();
        let z = c.z / c.w;
        assert!((0.0..=1.0).contains(&z), "{z}");
        // Behind the camera: no projection.
        assert!(
            cam.project(&Point3::new(10.0, 0.0, 2.0), 333, 250)
                .is_none()
        );
    }

    #[test]
    fn bad_scenes_and_cameras_are_errors() {
        let mut s = Scene::default();
        s.solids.push(Solid::cuboid(
            Isometry3::identity(),
            [1.0, f64::NAN, 1.0],
            [1.0; 4],
        ));
        let e = s.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid scene: solid 0 size[1] = NaN, allowed: a finite length > 0 m"
        );
        let mut cam = Camera::look_at(Point3::new(1.0, 0.0, 0.0), Point3::origin());
        cam.up = Vector3::x();
        assert!(cam.validate().is_err());
    }
}
