//! CPU-side geometry: the unit cube, per-box instance data, grid and axes lines. No GPU calls here.

use bytemuck::{Pod, Zeroable};
use nalgebra::{Isometry3, Matrix4, Vector3};

use crate::scene::{Axes, BoxInstance, Grid, Rgba, Scene};

/// A vertex of the unit cube: position in [−½, ½]³ and the face normal.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct CubeVertex {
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
pub(crate) fn cube() -> Vec<CubeVertex> {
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
                CubeVertex { pos: p, normal: n }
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

/// The instance data of every box of the scene, axes included (as thin unlit boxes).
pub(crate) fn instances(scene: &Scene) -> Vec<Instance> {
    let mut out: Vec<Instance> = scene
        .boxes
        .iter()
        .map(|b: &BoxInstance| instance(&b.pose, b.size, b.color, true))
        .collect();
    if let Some(a) = &scene.axes {
        out.extend(axes_instances(a));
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
