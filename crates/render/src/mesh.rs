//! CPU-side geometry: the unit cube, cylinder and sphere, per-solid instance
//! data grouped by geometry, grid and axes lines. No GPU calls here.

use bytemuck::{Pod, Zeroable};
use nalgebra::{Isometry3, Matrix4, Point3, Vector3};

use std::ops::Range;
use std::sync::Arc;

use crate::scene::{Axes, Camera, Grid, Rgba, Scene, Solid, SolidShape, TriMesh};

/// A vertex of a lit solid: position in the solid's unit frame and its normal.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
}

/// Per-box data: model matrix columns (scale included), linear colour, and whether it is lit.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct Instance {
    pub model: [[f32; 4]; 4],
    pub color: [f32; 4],
    /// 1 for lit boxes, 0 for unlit (axes).
    pub lit: f32,
    pub _pad: [f32; 3],
}

/// A vertex of the line geometry (grid).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct LineVertex {
    pub pos: [f32; 3],
    pub color: [f32; 4],
}

/// The 36 vertices (12 triangles, counter-clockwise seen from outside) of the unit cube.
pub(crate) fn cube() -> Vec<Vertex> {
    let mut v = Vec::with_capacity(36);
    // For each axis and sign: the face's normal and two tangents with t1 × t2 = normal.
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = [0.0f32; 3];
            n[axis] = sign;
            let mut t1 = [0.0f32; 3];
            let mut t2 = [0.0f32; 3];
            t1[(axis + 1) % 3] = 1.0;
            t2[(axis + 2) % 3] = sign;
            let corner = |a: f32, b: f32| {
                let mut p = [0.0f32; 3];
                for k in 0..3 {
                    p[k] = 0.5 * n[k] + a * 0.5 * t1[k] + b * 0.5 * t2[k];
                }
                Vertex { pos: p, normal: n }
            };
            let (c00, c10, c11, c01) = (
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            );
            v.extend_from_slice(&[c00, c10, c11, c00, c11, c01]);
        }
    }
    v
}

/// Sides of the unit cylinder and meridians of the unit sphere.
const ROUND_SEGMENTS: usize = 32;
/// Parallels of the unit sphere (pole to pole).
const SPHERE_RINGS: usize = 16;
/// Sides and meridians of the coarse cylinder and sphere, drawn for round
/// solids under [`COARSE_BELOW_PX`] across.
const COARSE_SEGMENTS: usize = 16;
/// Parallels of the coarse sphere.
const COARSE_RINGS: usize = 8;
/// Round solids whose bounding sphere shows under this many pixels across
/// are drawn with [`COARSE_SEGMENTS`]: the 16-gon inscribed in a circle
/// `D` pixels across strays at most `D/2 · (1 − cos(π/16))` = 0.0096 `D`
/// from it, under 0.25 pixel on the view axis (off it, see
/// [`Footprint::is_small`]); a sphere's 1024 triangles, in a marker 15
/// pixels across, cost llvmpipe more than the arm's boxes.
const COARSE_BELOW_PX: f64 = 24.0;

/// The unit cylinder with `n` sides: radius ½ about z, z in [−½, ½], with caps.
pub(crate) fn cylinder(n: usize) -> Vec<Vertex> {
    let at = |k: usize| {
        let a = std::f32::consts::TAU * k as f32 / n as f32;
        (a.cos(), a.sin())
    };
    let mut v = Vec::with_capacity(12 * n);
    for k in 0..n {
        let (c0, s0) = at(k);
        let (c1, s1) = at(k + 1);
        let side = |c: f32, s: f32, z: f32| Vertex {
            pos: [0.5 * c, 0.5 * s, z],
            normal: [c, s, 0.0],
        };
        v.extend_from_slice(&[
            side(c0, s0, -0.5),
            side(c1, s1, -0.5),
            side(c1, s1, 0.5),
            side(c0, s0, -0.5),
            side(c1, s1, 0.5),
            side(c0, s0, 0.5),
        ]);
        for (z, nz) in [(0.5f32, 1.0f32), (-0.5, -1.0)] {
            let cap = |c: f32, s: f32| Vertex {
                pos: [0.5 * c, 0.5 * s, z],
                normal: [0.0, 0.0, nz],
            };
            let centre = Vertex {
                pos: [0.0, 0.0, z],
                normal: [0.0, 0.0, nz],
            };
            if nz > 0.0 {
                v.extend_from_slice(&[centre, cap(c0, s0), cap(c1, s1)]);
            } else {
                v.extend_from_slice(&[centre, cap(c1, s1), cap(c0, s0)]);
            }
        }
    }
    v
}

/// The unit sphere with `rings` parallels and `segments` meridians: radius ½ about the origin, smooth normals.
pub(crate) fn sphere(rings: usize, segments: usize) -> Vec<Vertex> {
    let point = |ring: usize, k: usize| {
        let theta = std::f32::consts::PI * ring as f32 / rings as f32;
        let phi = std::f32::consts::TAU * k as f32 / segments as f32;
        // The poles exactly (sin π is not 0 in f32).
        let n = match ring {
            0 => [0.0, 0.0, 1.0],
            r if r == rings => [0.0, 0.0, -1.0],
            _ => [
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ],
        };
        Vertex {
            pos: n.map(|c| 0.5 * c),
            normal: n,
        }
    };
    let mut v = Vec::with_capacity(6 * rings * segments);
    for ring in 0..rings {
        for k in 0..segments {
            let (a, b) = (point(ring, k), point(ring, k + 1));
            let (c, d) = (point(ring + 1, k), point(ring + 1, k + 1));
            // Counter-clockwise seen from outside: down the meridian, then along
            // the parallel; the triangles that would be points at the poles are left out.
            if ring + 1 < rings {
                v.extend_from_slice(&[a, c, d]);
            }
            if ring > 0 {
                v.extend_from_slice(&[a, d, b]);
            }
        }
    }
    v
}

/// A mesh's triangle list as vertices.
pub(crate) fn mesh_vertices(mesh: &TriMesh) -> Vec<Vertex> {
    mesh.positions()
        .iter()
        .zip(mesh.normals())
        .map(|(p, n)| Vertex {
            pos: *p,
            normal: *n,
        })
        .collect()
}

/// Which geometry an instance is drawn with.
#[derive(Debug, Clone)]
pub(crate) enum Geometry<'a> {
    /// One of the built-in unit solids: [`CUBE`], cylinder, sphere, coarse
    /// cylinder, coarse sphere (the order of [`builtins`]).
    Builtin(usize),
    /// A scene mesh.
    Mesh(&'a Arc<TriMesh>),
}

impl PartialEq for Geometry<'_> {
    /// Meshes are the same geometry when they are the same allocation.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Geometry::Builtin(a), Geometry::Builtin(b)) => a == b,
            (Geometry::Mesh(a), Geometry::Mesh(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

/// Index of the built-in unit cube among the built-in geometries.
pub(crate) const CUBE: usize = 0;
const CYLINDER: usize = 1;
const SPHERE: usize = 2;
const COARSE_CYLINDER: usize = 3;
const COARSE_SPHERE: usize = 4;
/// How many built-in solids there are: meshes are keyed after them.
const BUILTINS: usize = 5;

/// The built-in unit solids, labelled, in the order of [`Geometry::Builtin`]'s index.
pub(crate) fn builtins() -> [(&'static str, Vec<Vertex>); BUILTINS] {
    [
        ("cube", cube()),
        ("cylinder", cylinder(ROUND_SEGMENTS)),
        ("sphere", sphere(SPHERE_RINGS, ROUND_SEGMENTS)),
        ("coarse cylinder", cylinder(COARSE_SEGMENTS)),
        ("coarse sphere", sphere(COARSE_RINGS, COARSE_SEGMENTS)),
    ]
}

/// How large solids show in an image: enough of the camera to tell a round
/// solid's size in pixels.
pub(crate) struct Footprint {
    eye: Point3<f64>,
    forward: Vector3<f64>,
    near: f64,
    /// Pixels that one metre spans at a depth of one metre.
    px_per_m: f64,
}

impl Footprint {
    /// For `camera` (valid) and an image `height` pixels high.
    pub(crate) fn new(camera: &Camera, height: u32) -> Self {
        Footprint {
            eye: camera.eye,
            forward: (camera.target - camera.eye).normalize(),
            near: camera.near,
            px_per_m: f64::from(height) / (2.0 * (0.5 * camera.fov_y).tan()),
        }
    }

    /// Whether `s` (round) shows under [`COARSE_BELOW_PX`] pixels across:
    /// its bounding sphere, at the depth of its point nearest the camera,
    /// spans fewer. A solid at an angle θ off the view axis shows 1/cos θ
    /// wider along the radius (the image is flat): at the corner of the
    /// default 40° field of view, 4:3, that is 1.18 ×, which keeps the
    /// polygon within 0.3 pixel of the circle.
    pub(crate) fn is_small(&self, s: &Solid) -> bool {
        let diameter = s.size.iter().map(|x| x * x).sum::<f64>().sqrt();
        let centre = Point3::from(s.pose.translation.vector);
        let depth = (centre - self.eye).dot(&self.forward) - 0.5 * diameter;
        depth > self.near && diameter * self.px_per_m < COARSE_BELOW_PX * depth
    }
}

/// A frame's instances, grouped so that each geometry is drawn in one call.
#[derive(Debug, Default)]
pub(crate) struct Batches<'a> {
    pub instances: Vec<Instance>,
    pub ranges: Vec<(Geometry<'a>, Range<u32>)>,
}

/// sRGB-encoded component to linear light.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear(color: Rgba) -> [f32; 4] {
    [
        srgb_to_linear(color[0]),
        srgb_to_linear(color[1]),
        srgb_to_linear(color[2]),
        color[3],
    ]
}

fn instance(pose: &Isometry3<f64>, size: [f64; 3], color: Rgba, lit: bool) -> Instance {
    let m: Matrix4<f64> =
        pose.to_homogeneous() * Matrix4::new_nonuniform_scaling(&Vector3::from(size));
    let mut model = [[0.0f32; 4]; 4];
    for (c, col) in model.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = m[(r, c)] as f32;
        }
    }
    Instance {
        model,
        color: linear(color),
        lit: if lit { 1.0 } else { 0.0 },
        _pad: [0.0; 3],
    }
}

/// The instance data of every solid of the scene, axes included (as thin
/// unlit boxes), grouped by geometry (built-ins first, then meshes in
/// order); round solids that `footprint` finds small get the coarse shapes.
pub(crate) fn batches<'a>(scene: &'a Scene, footprint: &Footprint) -> Batches<'a> {
    let mut keyed: Vec<(usize, Geometry<'_>, Instance)> =
        Vec::with_capacity(scene.solids.len() + 3);
    let mut mesh_slot: Vec<*const TriMesh> = Vec::new();
    for s in &scene.solids {
        let (key, geometry) = match &s.shape {
            SolidShape::Box => (CUBE, Geometry::Builtin(CUBE)),
            SolidShape::Cylinder if footprint.is_small(s) => {
                (COARSE_CYLINDER, Geometry::Builtin(COARSE_CYLINDER))
            }
            SolidShape::Cylinder => (CYLINDER, Geometry::Builtin(CYLINDER)),
            SolidShape::Sphere if footprint.is_small(s) => {
                (COARSE_SPHERE, Geometry::Builtin(COARSE_SPHERE))
            }
            SolidShape::Sphere => (SPHERE, Geometry::Builtin(SPHERE)),
            SolidShape::Mesh(m) => {
                if m.triangle_count() == 0 {
                    continue;
                }
                let ptr = Arc::as_ptr(m);
                let slot = mesh_slot.iter().position(|p| *p == ptr).unwrap_or_else(|| {
                    mesh_slot.push(ptr);
                    mesh_slot.len() - 1
                });
                (BUILTINS + slot, Geometry::Mesh(m))
            }
        };
        keyed.push((key, geometry, instance(&s.pose, s.size, s.color, true)));
    }
    if let Some(a) = &scene.axes {
        keyed.extend(
            axes_instances(a)
                .into_iter()
                .map(|i| (CUBE, Geometry::Builtin(CUBE), i)),
        );
    }
    keyed.sort_by_key(|(k, ..)| *k);
    let mut out = Batches::default();
    for (_, geometry, inst) in keyed {
        let n = out.instances.len() as u32;
        match out.ranges.last_mut() {
            Some((g, r)) if *g == geometry => r.end = n + 1,
            _ => out.ranges.push((geometry, n..n + 1)),
        }
        out.instances.push(inst);
    }
    out
}

/// Red x, green y, blue z bars from the origin.
fn axes_instances(a: &Axes) -> Vec<Instance> {
    let colors = [
        [0.85, 0.15, 0.15, 1.0],
        [0.15, 0.65, 0.2, 1.0],
        [0.15, 0.3, 0.9, 1.0],
    ];
    (0..3)
        .map(|axis| {
            let mut center = [0.0; 3];
            center[axis] = 0.5 * a.length;
            let mut size = [a.thickness; 3];
            size[axis] = a.length;
            let pose = Isometry3::translation(center[0], center[1], center[2]);
            instance(&pose, size, colors[axis], false)
        })
        .collect()
}

/// World points at the ends of the axes, where the labels x, y, z go.
pub(crate) fn axis_label_points(a: &Axes) -> [(char, nalgebra::Point3<f64>); 3] {
    let l = a.length * 1.08;
    [
        ('x', nalgebra::Point3::new(l, 0.0, 0.0)),
        ('y', nalgebra::Point3::new(0.0, l, 0.0)),
        ('z', nalgebra::Point3::new(0.0, 0.0, l)),
    ]
}

/// Line-list vertices of the floor grid.
pub(crate) fn grid_lines(g: &Grid) -> Vec<LineVertex> {
    let color = linear(g.color);
    let n = (g.half_extent / g.spacing).floor() as i64;
    let h = g.half_extent as f32;
    let mut v = Vec::with_capacity((4 * (2 * n + 1)) as usize);
    for i in -n..=n {
        let c = (i as f64 * g.spacing) as f32;
        v.push(LineVertex {
            pos: [c, -h, 0.0],
            color,
        });
        v.push(LineVertex {
            pos: [c, h, 0.0],
            color,
        });
        v.push(LineVertex {
            pos: [-h, c, 0.0],
            color,
        });
        v.push(LineVertex {
            pos: [h, c, 0.0],
            color,
        });
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in shapes are drawn with back faces culled: each of their
    /// triangles must wind counter-clockwise seen from outside.
    #[test]
    fn built_in_triangles_face_outwards() {
        for (name, v) in builtins() {
            for tri in v.chunks(3) {
                let p: Vec<Vector3<f32>> = tri.iter().map(|v| Vector3::from(v.pos)).collect();
                let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
                if n.norm() < 1e-9 {
                    continue; // the degenerate triangles at the sphere's poles
                }
                let centroid = (p[0] + p[1] + p[2]) / 3.0;
                assert!(n.dot(&centroid) > 0.0, "{name} triangle winds inwards");
                assert!(p.iter().all(|q| q.iter().all(|x| x.abs() <= 0.5 + 1e-6)));
            }
        }
    }

    #[test]
    fn round_solids_get_the_coarse_shapes_only_when_small() {
        // 40° field of view, 480 pixels high: 659 pixels a metre at a depth of one metre;
        // near plane at 0.04 m.
        let camera = Camera::look_at(Point3::new(4.0, 0.0, 0.0), Point3::origin());
        let footprint = Footprint::new(&camera, 480);
        let forward = (camera.target - camera.eye).normalize();
        let sphere = |depth: f64, d: f64| Solid {
            shape: SolidShape::Sphere,
            pose: Isometry3::from(camera.eye + depth * forward),
            size: [d; 3],
            color: [0.5, 0.5, 0.5, 1.0],
        };
        let px = |depth: f64, d: f64| d * 3f64.sqrt() * 659.4 / (depth - 0.5 * d * 3f64.sqrt());
        // About 19 pixels across at 3 m, 60 at 1 m.
        assert!(px(3.0, 0.05) < COARSE_BELOW_PX && footprint.is_small(&sphere(3.0, 0.05)));
        assert!(px(1.0, 0.05) > COARSE_BELOW_PX && !footprint.is_small(&sphere(1.0, 0.05)));
        // Behind the camera, or reaching in front of the near plane: full detail.
        assert!(!footprint.is_small(&sphere(-3.0, 0.05)));
        assert!(!footprint.is_small(&sphere(0.03, 0.05)));
        let scene = Scene {
            solids: vec![sphere(3.0, 0.05), sphere(1.0, 0.05)],
            ..Scene::default()
        };
        let b = batches(&scene, &footprint);
        let kinds: Vec<_> = b.ranges.iter().map(|(g, _)| g.clone()).collect();
        assert_eq!(
            kinds,
            vec![Geometry::Builtin(SPHERE), Geometry::Builtin(COARSE_SPHERE)]
        );
        let coarse = builtins()[COARSE_SPHERE].1.len() / 3;
        assert!(
            coarse * 4 < builtins()[SPHERE].1.len() / 3,
            "{coarse} triangles"
        );
    }

    #[test]
    fn batches_group_instances_by_geometry() {
        use crate::scene::Solid;
        let mesh = Arc::new(
            TriMesh::new(
                &[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                None,
                &[[0, 1, 2]],
                None,
            )
            .unwrap(),
        );
        let id = Isometry3::identity();
        let c = [0.5; 4];
        let scene = Scene {
            solids: vec![
                Solid {
                    shape: SolidShape::Mesh(mesh.clone()),
                    pose: id,
                    size: [1.0; 3],
                    color: c,
                },
                Solid::cuboid(id, [1.0; 3], c),
                Solid {
                    shape: SolidShape::Sphere,
                    pose: id,
                    size: [1.0; 3],
                    color: c,
                },
                Solid::cuboid(id, [1.0; 3], c),
                Solid {
                    shape: SolidShape::Mesh(mesh.clone()),
                    pose: id,
                    size: [1.0; 3],
                    color: c,
                },
            ],
            ..Scene::default()
        };
        let b = batches(
            &scene,
            &Footprint::new(
                &Camera::look_at(Point3::new(4.0, 0.0, 0.0), Point3::origin()),
                480,
            ),
        );
        assert_eq!(b.instances.len(), 5);
        let ranges: Vec<_> = b.ranges.iter().map(|(_, r)| r.clone()).collect();
        assert_eq!(ranges, vec![0..2, 2..3, 3..5]);
        assert_eq!(b.ranges[0].0, Geometry::Builtin(CUBE));
        assert!(matches!(b.ranges[2].0, Geometry::Mesh(_)));
    }

    #[test]
    fn cube_triangles_face_outwards_and_cover_the_unit_cube() {
        let c = cube();
        assert_eq!(c.len(), 36);
        for tri in c.chunks(3) {
            let p: Vec<Vector3<f32>> = tri.iter().map(|v| Vector3::from(v.pos)).collect();
            let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
            let normal = Vector3::from(tri[0].normal);
            assert!(n.dot(&normal) > 0.0, "triangle winds inwards");
            assert!(p.iter().all(|q| q.iter().all(|x| x.abs() == 0.5)));
        }
    }

    #[test]
    fn instance_matrix_scales_then_poses() {
        let pose = Isometry3::translation(1.0, 2.0, 3.0);
        let inst = instance(&pose, [2.0, 4.0, 6.0], [1.0, 0.5, 0.0, 1.0], true);
        // Column-major: the x column carries the x size, the last column the translation.
        assert_eq!(inst.model[0], [2.0, 0.0, 0.0, 0.0]);
        assert_eq!(inst.model[3], [1.0, 2.0, 3.0, 1.0]);
        assert!((inst.color[1] - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn grid_has_two_lines_per_step() {
        let v = grid_lines(&Grid {
            half_extent: 3.0,
            spacing: 0.5,
            color: [0.5; 4],
        });
        assert_eq!(v.len(), 4 * 13);
    }
}
