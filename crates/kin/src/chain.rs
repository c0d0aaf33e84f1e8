//! Any serial arm: a chain of revolute, continuous, prismatic and fixed joints.

use nalgebra::{
    Isometry3, Matrix6xX, Quaternion, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits};
use crate::model::Kinematics;
use crate::trig::sin_cos_n;
use crate::visual::LinkBox;

/// One joint of a chain as it moves: its placement in the parent link and its motion.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Segment {
    /// Joint frame in the parent link frame (URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Kind of motion.
    pub kind: JointKind,
    /// Unit axis in the joint frame (unused for fixed joints).
    pub axis: Unit<Vector3<f64>>,
}

/// A movable joint with the fixed transforms before it folded into its origin,
/// prepared for the hot loop.
///
/// For a revolute joint the joint's local rotation `R_o ⊗ R_axis(q)` equals
/// `cos(q/2)·a + sin(q/2)·b` with `a = R_o` and `b = R_o ⊗ (0, axis)`, so
/// FK needs one quaternion product per joint on its dependency chain.
#[derive(Debug, Clone, PartialEq)]
struct Folded {
    /// Origin translation in the parent frame.
    offset: Vector3<f64>,
    /// `R_o`, the origin's rotation.
    a: Quaternion<f64>,
    /// `R_o ⊗ (0, axis)`.
    b: Quaternion<f64>,
    kind: JointKind,
    axis: Unit<Vector3<f64>>,
}

impl Folded {
    fn new(origin: Isometry3<f64>, kind: JointKind, axis: Unit<Vector3<f64>>) -> Self {
        let a = *origin.rotation.quaternion();
        Folded {
            offset: origin.translation.vector,
            a,
            b: a * Quaternion::from_parts(0.0, axis.into_inner()),
            kind,
            axis,
        }
    }
}

/// A serial kinematic chain, base link to tip link.
///
/// Built from URDF ([`SerialChain::from_urdf_file`],
/// [`SerialChain::from_urdf_str`]), from a DH table
/// ([`SerialChain::from_dh`]), or from segments. Immutable: every method takes
/// the joint vector as an argument and returns its answer.
///
/// ```
/// use rprkin_kin::{Kinematics, Rpr, SerialChain};
/// let arm = Rpr::default();
/// let chain = SerialChain::from_urdf_str(&arm.to_urdf(), None)?;
/// let q = [0.5, 1.0, 0.3];
/// let d = (chain.fk(&q)? - arm.fk(&q)?).norm();
/// assert!(d < 1e-12);
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SerialChain {
    name: String,
    joints: Vec<Joint>,
    /// Every joint, fixed ones included, base to tip; `links[i + 1]` is segment i's child.
    segments: Vec<Segment>,
    links: Vec<String>,
    boxes: Vec<LinkBox>,
    folded: Vec<Folded>,
    tip: Isometry3<f64>,
}

/// Sines and cosines of half of each joint value, four at a time.
#[inline(always)]
fn half_angles(q: &[f64], s: &mut [f64], c: &mut [f64]) {
    for ((qc, sc), cc) in q.chunks(4).zip(s.chunks_mut(4)).zip(c.chunks_mut(4)) {
        let mut h = [0.0; 4];
        for (hi, qi) in h.iter_mut().zip(qc) {
            *hi = 0.5 * qi;
        }
        let (hs, hc) = sin_cos_n(h);
        let n = qc.len();
        sc.copy_from_slice(&hs[..n]);
        cc.copy_from_slice(&hc[..n]);
    }
}

/// The motion of a joint by `q` as an isometry of its frame.
fn motion(kind: JointKind, axis: &Unit<Vector3<f64>>, q: f64) -> Isometry3<f64> {
    match kind {
        JointKind::Prismatic => Isometry3::from_parts(
            Translation3::from(axis.into_inner() * q),
            UnitQuaternion::identity(),
        ),
        JointKind::Fixed => Isometry3::identity(),
        JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, q),
        ),
    }
}

/// # Construction
impl SerialChain {
    /// A chain from its joints in base-to-tip order.
    ///
    /// `links` names the base link and then each segment's child link (one
    /// more name than segments). `joint_names` and `limits` describe the
    /// movable segments in order. Axes are normalised here.
    ///
    /// # Errors
    /// [`KinError::InvalidParameter`] for a zero or non-finite axis, a
    /// non-finite origin, mismatched counts, or bad limits.
    pub(crate) fn from_segments(
        name: &str,
        links: Vec<String>,
        segments: Vec<(String, Segment, JointLimits)>,
    ) -> Result<Self> {
        if links.len() != segments.len() + 1 {
            return Err(KinError::parameter(
                "links",
                links.len() as f64,
                format!(
                    "a chain of {} joints needs {} link names",
                    segments.len(),
                    segments.len() + 1
                ),
            ));
        }
        let mut seen = std::collections::HashSet::new();
        if let Some((dup, ..)) = segments.iter().find(|(n, ..)| !seen.insert(n.as_str())) {
            return Err(KinError::parameter(
                format!("{dup}.name"),
                f64::NAN,
                "two joints of the chain have this name; joint names must be unique",
            ));
        }
        let mut joints = Vec::new();
        let mut segs = Vec::with_capacity(segments.len());
        let mut folded = Vec::new();
        let mut pending = Isometry3::identity();
        for (jname, mut seg, limits) in segments {
            let t = seg.origin.translation.vector;
            let r = seg.origin.rotation.coords;
            if !(t.iter().chain(r.iter()).all(|v| v.is_finite())) {
                return Err(KinError::parameter(
                    format!("{jname}.origin"),
                    f64::NAN,
                    "the joint origin must be finite",
                ));
            }
            if seg.kind != JointKind::Fixed {
                let a = seg.axis.into_inner();
                let n = a.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(KinError::parameter(
                        format!("{jname}.axis"),
                        n,
                        "the joint axis must be a finite, non-zero vector",
                    ));
                }
                seg.axis = Unit::new_normalize(a);
                let limits = match seg.kind {
                    JointKind::Continuous => JointLimits::UNBOUNDED,
                    _ => JointLimits::new(&jname, limits.lower, limits.upper)?,
                };
                joints.push(Joint::new(jname, seg.kind, limits));
                folded.push(Folded::new(pending * seg.origin, seg.kind, seg.axis));
                pending = Isometry3::identity();
            } else {
                pending *= seg.origin;
            }
            segs.push(seg);
        }
        Ok(SerialChain {
            name: name.to_owned(),
            joints,
            segments: segs,
            links,
            folded,
            tip: pending,
            boxes: Vec::new(),
        })
    }

    /// The same chain with these link visuals.
    pub(crate) fn with_boxes(mut self, boxes: Vec<LinkBox>) -> Self {
        self.boxes = boxes;
        self
    }

    /// Names of all links, base to tip (the frames of [`Kinematics::fk_frames`]).
    pub fn links(&self) -> &[String] {
        &self.links
    }
}

/// # Forward kinematics
impl SerialChain {
    /// Calls `f(i, rotation, origin)` for every movable joint, with a rotation
    /// that maps the joint's axis into the world and the joint's origin in the
    /// world, and returns the tool pose.
    #[inline(always)]
    fn walk(
        &self,
        q: &[f64],
        mut f: impl FnMut(usize, &UnitQuaternion<f64>, &Vector3<f64>, &Folded),
    ) -> Isometry3<f64> {
        const STACK: usize = 16;
        let n = self.folded.len();
        let (mut s_stack, mut c_stack) = ([0.0; STACK], [0.0; STACK]);
        let (mut s_heap, mut c_heap) = (Vec::new(), Vec::new());
        let (hs, hc): (&mut [f64], &mut [f64]) = if n <= STACK {
            (&mut s_stack[..n], &mut c_stack[..n])
        } else {
            s_heap.resize(n, 0.0);
            c_heap.resize(n, 0.0);
            (&mut s_heap, &mut c_heap)
        };
        half_angles(&q[..n], hs, hc);
        let mut rot = UnitQuaternion::identity();
        let mut pos = Vector3::zeros();
        for (i, (seg, &qi)) in self.folded.iter().zip(q).enumerate() {
            pos += rot * seg.offset;
            match seg.kind {
                JointKind::Prismatic => {
                    rot = UnitQuaternion::new_unchecked(rot.quaternion() * seg.a);
                    f(i, &rot, &pos, seg);
                    pos += rot * (seg.axis.into_inner() * qi);
                }
                _ => {
                    let local = seg.a * hc[i] + seg.b * hs[i];
                    rot = UnitQuaternion::new_unchecked(rot.quaternion() * local);
                    // The axis is unchanged by turning about it: `rot * axis` is the joint's world axis.
                    f(i, &rot, &pos, seg);
                }
            }
        }
        Isometry3::from_parts(Translation3::from(pos), rot) * self.tip
    }

    /// Jacobian into a preallocated 6 × dof matrix, returning the tool pose.
    fn jacobian_walk(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        // Pass 1: joint axes and origins in the world; pass 2 needs the tool point.
        let mut axes = [Vector3::zeros(); 16];
        let mut origins = [Vector3::zeros(); 16];
        let mut heap_axes = Vec::new();
        let small = self.folded.len() <= 16;
        let tool = self.walk(q, |i, rot, pos, seg| {
            let a = rot * seg.axis.into_inner();
            let o = *pos;
            if small {
                axes[i] = a;
                origins[i] = o;
            } else {
                heap_axes.push((a, o));
            }
        });
        let p = tool.translation.vector;
        for (i, seg) in self.folded.iter().enumerate() {
            let (a, o) = if small {
                (axes[i], origins[i])
            } else {
                heap_axes[i]
            };
            let col = match seg.kind {
                JointKind::Prismatic => Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
                _ => {
                    let v = a.cross(&(p - o));
                    Vector6::new(v.x, v.y, v.z, a.x, a.y, a.z)
                }
            };
            j.set_column(i, &col);
        }
        tool
    }
}

impl Kinematics for SerialChain {
    fn name(&self) -> &str {
        &self.name
    }

    fn joints(&self) -> &[Joint] {
        &self.joints
    }

    fn link_names(&self) -> &[String] {
        &self.links
    }

    fn link_boxes(&self) -> &[LinkBox] {
        &self.boxes
    }

    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        self.walk(q, |_, _, _, _| {})
    }

    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        let mut frames = Vec::with_capacity(self.links.len());
        let mut t = Isometry3::identity();
        frames.push(t);
        let mut k = 0;
        for seg in &self.segments {
            t *= seg.origin;
            if seg.kind != JointKind::Fixed {
                t *= motion(seg.kind, &seg.axis, q[k]);
                k += 1;
            }
            frames.push(t);
        }
        frames
    }

    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        let mut j = Matrix6xX::zeros(self.joints.len());
        self.jacobian_walk(q, &mut j);
        j
    }

    fn jacobian_into(&self, q: &[f64], out: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        self.jacobian_walk(q, out)
    }
}
