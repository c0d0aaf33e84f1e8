//! What an arm looks like: box visuals attached to its links (as in URDF `<visual>`).

use nalgebra::Isometry3;

/// A box-shaped visual of a link, as URDF describes one.
///
/// Pure geometry: where the box sits on its link, how big it is and its
/// colour. A renderer poses it with the link frame from
/// [`Kinematics::fk_frames`](crate::Kinematics::fk_frames).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkBox {
    /// Index of the link in [`Kinematics::link_names`](crate::Kinematics::link_names) and `fk_frames`.
    pub link: usize,
    /// Pose of the box centre in the link frame.
    pub origin: Isometry3<f64>,
    /// Full edge lengths along the box's x, y, z, metres.
    pub size: [f64; 3],
    /// sRGB colour and alpha, each in [0, 1].
    pub rgba: [f64; 4],
}

impl LinkBox {
    /// A box centred at `center` (metres, link frame), axis-aligned with the link frame.
    pub fn new(link: usize, center: [f64; 3], size: [f64; 3], rgba: [f64; 4]) -> Self {
        LinkBox {
            link,
            origin: Isometry3::translation(center[0], center[1], center[2]),
            size,
            rgba,
        }
    }
}

/// The colours the built-in arms use, link by link.
pub(crate) const PALETTE: [[f64; 4]; 4] = [
    [0.20, 0.45, 0.80, 1.0],
    [0.95, 0.55, 0.15, 1.0],
    [0.25, 0.70, 0.35, 1.0],
    [0.60, 0.35, 0.75, 1.0],
];
