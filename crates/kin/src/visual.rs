//! What an arm looks like: visuals attached to its links (as in URDF `<visual>`).

use nalgebra::Isometry3;

/// The shape of a link visual, as URDF's `<geometry>` describes it.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box centred on the visual's origin: full edge lengths along x, y, z, metres.
    Box {
        /// Full edge lengths, metres.
        size: [f64; 3],
    },
    /// A cylinder about the visual's z axis, centred on its origin.
    /// (URDF capsules are read as cylinders of their full length.)
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Length along z, metres.
        length: f64,
    },
    /// A sphere centred on the visual's origin.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A mesh file, as written in the URDF (`package://…`, `file://…` or a
    /// path); loading it is up to the caller (`rprkin-app` resolves and loads meshes).
    Mesh {
        /// The `filename` attribute, unchanged.
        uri: String,
        /// Scale along the mesh's x, y, z (URDF `scale`, default 1 1 1).
        scale: [f64; 3],
    },
}

impl Shape {
    /// Full edge lengths of the shape's bounding box in its own frame, metres
    /// (`None` for meshes, whose size is in their file).
    pub fn bounding_size(&self) -> Option<[f64; 3]> {
        match *self {
            Shape::Box { size } => Some(size),
            Shape::Cylinder { radius, length } => Some([2.0 * radius, 2.0 * radius, length]),
            Shape::Sphere { radius } => Some([2.0 * radius; 3]),
            Shape::Mesh { .. } => None,
        }
    }
}

/// A visual of a link, as URDF describes one.
///
/// Pure geometry: where the shape sits on its link, what it is and its
/// colour. A renderer poses it with the link frame from
/// [`Kinematics::fk_frames`](crate::Kinematics::fk_frames).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    /// Index of the link in [`Kinematics::link_names`](crate::Kinematics::link_names) and `fk_frames`.
    pub link: usize,
    /// Pose of the shape's frame in the link frame (URDF `<visual><origin>`).
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
    /// sRGB colour and alpha, each in [0, 1], from the URDF `<material>`
    /// (inline or by name); `None` when the URDF gives none (a mesh's own
    /// colours or a palette apply then).
    pub rgba: Option<[f64; 4]>,
}

impl LinkVisual {
    /// A box centred at `center` (metres, link frame), axis-aligned with the link frame.
    pub fn new_box(link: usize, center: [f64; 3], size: [f64; 3], rgba: [f64; 4]) -> Self {
        LinkVisual {
            link,
            origin: Isometry3::translation(center[0], center[1], center[2]),
            shape: Shape::Box { size },
            rgba: Some(rgba),
        }
    }
}

/// The colours the built-in arms use, link by link; also the fallback for
/// visuals without a colour.
pub const PALETTE: [[f64; 4]; 4] = [
    [0.20, 0.45, 0.80, 1.0],
    [0.95, 0.55, 0.15, 1.0],
    [0.25, 0.70, 0.35, 1.0],
    [0.60, 0.35, 0.75, 1.0],
];
