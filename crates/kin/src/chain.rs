//! Any serial arm: a chain of revolute, continuous, prismatic and fixed joints.

use nalgebra::{
    Isometry3, Matrix6xX, Quaternion, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits};
use crate::model::{JointPlacement, Kinematics};
use crate::simd::Level;
use crate::trig::sin_cos_n;
use crate::visual::LinkVisual;

/// One joint of a chain as it moves: its placement in the parent link and its motion.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Segment {
    /// Joint frame in the parent link frame (URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Kind of motion.
    pub kind: JointKind,
    /// Unit axis in the joint frame (unused for fixed joints).
    pub axis: Unit<Vector3<f64>>,
    /// URDF `<mimic>`: this joint follows another one.
    pub mimic: Option<Mimic>,
}

/// A URDF `<mimic>`: the joint's value is `multiplier · q(leader) + offset`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Mimic {
    /// The joint followed.
    pub leader: String,
    /// Factor on the leader's value.
    pub multiplier: f64,
    /// Added to the product (radians or metres).
    pub offset: f64,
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
    /// The entry of the joint vector that moves this joint (its own, or its
    /// mimic leader's), and the coupling `multiplier · q[source] + bias`.
    source: usize,
    multiplier: f64,
    bias: f64,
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
            source: 0,
            multiplier: 1.0,
            bias: 0.0,
        }
    }
}

/// A mimic joint's coupling resolved to a joint-vector entry: `q_follower = multiplier · q[source] + bias`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coupling {
    source: usize,
    multiplier: f64,
    bias: f64,
    /// Whether the segment is itself the joint-vector entry (not a follower).
    independent: bool,
}

/// For each movable segment (by position among the movable ones), the
/// coupling to the joint vector: independent joints move themselves; a mimic
/// joint follows its leader (transitively). A mimic whose leader is not on
/// the chain is independent (nothing else on the chain moves it).
fn couplings(movable: &[(String, Option<Mimic>)]) -> Result<Vec<Coupling>> {
    let position: std::collections::HashMap<&str, usize> = movable
        .iter()
        .enumerate()
        .map(|(i, (n, _))| (n.as_str(), i))
        .collect();
    // The leader of each movable segment on the chain, if it follows one.
    let leader_of = |i: usize| -> Option<(usize, f64, f64)> {
        let m = movable[i].1.as_ref()?;
        let l = *position.get(m.leader.as_str())?;
        (l != i).then_some((l, m.multiplier, m.offset))
    };
    let mut roots = Vec::with_capacity(movable.len());
    for i in 0..movable.len() {
        let (mut at, mut mult, mut bias) = (i, 1.0, 0.0);
        let mut steps = 0;
        while let Some((l, m, o)) = leader_of(at) {
            // q_at = m·q_l + o, so q_i = mult·(m·q_l + o) + bias.
            bias += mult * o;
            mult *= m;
            at = l;
            steps += 1;
            if steps > movable.len() {
                return Err(KinError::parameter(
                    format!("{}.mimic", movable[i].0),
                    f64::NAN,
                    "the mimic joints follow each other in a cycle",
                ));
            }
        }
        roots.push((at, mult, bias));
    }
    let mut index = vec![usize::MAX; movable.len()];
    let mut next = 0;
    for (i, (root, ..)) in roots.iter().enumerate() {
        if *root == i {
            index[i] = next;
            next += 1;
        }
    }
    Ok(roots
        .into_iter()
        .enumerate()
        .map(|(i, (root, multiplier, bias))| Coupling {
            source: index[root],
            multiplier,
            bias,
            independent: root == i,
        })
        .collect())
}

/// A joint that follows another one (URDF `<mimic>`), as
/// [`SerialChain::mimic_joints`] lists it: `value = multiplier · q[index] + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct MimicJoint {
    /// The mimic joint's name.
    pub name: String,
    /// Index in the joint vector of the joint it follows (through other mimic joints, if any).
    pub index: usize,
    /// Factor on that joint's value.
    pub multiplier: f64,
    /// Added to the product (radians or metres).
    pub offset: f64,
}

/// The leader's limits narrowed so that a follower `q_f = m·q + b` with
/// limits `follower` stays inside them.
fn narrowed(leader: JointLimits, follower: JointLimits, c: &Coupling) -> JointLimits {
    if !(follower.lower.is_finite() && follower.upper.is_finite()) {
        return leader;
    }
    if c.multiplier == 0.0 {
        // The follower is constant: it either always fits or never does.
        return if follower.contains(c.bias) {
            leader
        } else {
            JointLimits {
                lower: f64::INFINITY,
                upper: f64::NEG_INFINITY,
            }
        };
    }
    let a = (follower.lower - c.bias) / c.multiplier;
    let b = (follower.upper - c.bias) / c.multiplier;
    JointLimits {
        lower: leader.lower.max(a.min(b)),
        upper: leader.upper.min(a.max(b)),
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
    boxes: Vec<LinkVisual>,
    folded: Vec<Folded>,
    /// Whether any joint is a mimic joint (some `folded` entry is not `q[i]` itself).
    coupled: bool,
    mimics: Vec<MimicJoint>,
    /// The fixed joints after the last movable one, folded into one transform.
    tip: Isometry3<f64>,
    /// `tip * tool`: what the walk applies after the last movable joint (one
    /// product a call instead of two).
    end: Isometry3<f64>,
    /// Where the base link sits in the world (identity unless set).
    base: Isometry3<f64>,
    /// The tool frame in the tip link's frame (identity unless set).
    tool: Isometry3<f64>,
    warnings: Vec<String>,
}

/// Sines and cosines of half of each joint value, four at a time.
#[inline(always)]
fn half_angles<S: Level>(simd: S, q: &[f64], s: &mut [f64], c: &mut [f64]) {
    for ((qc, sc), cc) in q.chunks(4).zip(s.chunks_mut(4)).zip(c.chunks_mut(4)) {
        let mut h = [0.0; 4];
        for (hi, qi) in h.iter_mut().zip(qc) {
            *hi = 0.5 * qi;
        }
        let (hs, hc) = sin_cos_n(simd, h);
        let n = qc.len();
        sc.copy_from_slice(&hs[..n]);
        cc.copy_from_slice(&hc[..n]);
    }
}

/// A joint's Jacobian column for the tool point `p`, from its world axis
/// `a` and origin `o`: its linear rows `a × (p − o)` and angular rows `a`
/// for a revolute joint, `a` and zeros for a prismatic one.
#[inline(always)]
fn joint_column(
    kind: JointKind,
    a: &Vector3<f64>,
    o: &Vector3<f64>,
    p: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match kind {
        JointKind::Prismatic => (*a, Vector3::zeros()),
        _ => (a.cross(&(p - o)), *a),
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
        let movable: Vec<(String, Option<Mimic>)> = segments
            .iter()
            .filter(|(_, seg, _)| seg.kind != JointKind::Fixed)
            .map(|(n, seg, _)| (n.clone(), seg.mimic.clone()))
            .collect();
        let coupling = couplings(&movable)?;
        let mut joints: Vec<Joint> = Vec::new();
        let mut follower_limits = Vec::new();
        let mut mimics = Vec::new();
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
                let c = coupling[folded.len()];
                let mut f = Folded::new(pending * seg.origin, seg.kind, seg.axis);
                f.source = c.source;
                f.multiplier = c.multiplier;
                f.bias = c.bias;
                if c.independent {
                    joints.push(Joint::new(jname.clone(), seg.kind, limits));
                } else {
                    mimics.push(MimicJoint {
                        name: jname.clone(),
                        index: c.source,
                        multiplier: c.multiplier,
                        offset: c.bias,
                    });
                    follower_limits.push((jname.clone(), limits, c));
                }
                folded.push(f);
                pending = Isometry3::identity();
            } else {
                pending *= seg.origin;
            }
            segs.push(seg);
        }
        let coupled = coupling.iter().any(|c| !c.independent);
        // Followers' limits narrow their leaders' ranges (in the joint vector's terms).
        for (name, limits, c) in &follower_limits {
            let Some(leader) = joints.get_mut(c.source) else {
                continue;
            };
            if leader.kind == JointKind::Continuous {
                continue;
            }
            let l = narrowed(leader.limits, *limits, c);
            if l.lower > l.upper || l.lower.is_nan() || l.upper.is_nan() {
                return Err(KinError::parameter(
                    format!("{name}.limits"),
                    limits.lower,
                    format!(
                        "mimic joint \"{name}\" cannot stay inside [{}, {}] for any value of \"{}\" inside its limits",
                        limits.lower, limits.upper, leader.name
                    ),
                ));
            }
            leader.limits = l;
        }
        Ok(SerialChain {
            name: name.to_owned(),
            joints,
            segments: segs,
            links,
            folded,
            coupled,
            mimics,
            tip: pending,
            end: pending,
            base: Isometry3::identity(),
            tool: Isometry3::identity(),
            boxes: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// The same chain with its base link placed at `base` in the world and
    /// its tool frame at `tool` in the tip link's frame (Robotics Toolbox's
    /// `base` and `tool`). FK, the Jacobian, IK and the link frames include
    /// them; [`Kinematics::link_names`]' last frame stays the tip link, and
    /// the tool pose is that frame times `tool`.
    ///
    /// ```
    /// use rprkin_kin::{Kinematics, Rpr, SerialChain};
    /// use rprkin_kin::nalgebra::{Isometry3, Vector3};
    /// let chain = SerialChain::from_urdf_text(&Rpr::default().urdf().unwrap(), "rpr", None)?;
    /// let lifted = chain.clone().with_offsets(
    ///     Isometry3::translation(0.0, 0.0, 0.5),
    ///     Isometry3::translation(0.1, 0.0, 0.0),
    /// );
    /// let q = [0.2, 1.0, 0.3];
    /// let want = Isometry3::translation(0.0, 0.0, 0.5) * chain.fk_pose(&q)? * Isometry3::translation(0.1, 0.0, 0.0);
    /// assert!((lifted.fk_pose(&q)?.translation.vector - want.translation.vector).norm() < 1e-12);
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn with_offsets(mut self, base: Isometry3<f64>, tool: Isometry3<f64>) -> Self {
        self.base = base;
        self.tool = tool;
        self.end = self.tip * tool;
        self
    }

    /// Where the base link sits in the world.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// The tool frame in the tip link's frame.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// The same chain with these link visuals and load warnings.
    pub(crate) fn with_visuals(mut self, visuals: Vec<LinkVisual>, warnings: Vec<String>) -> Self {
        self.boxes = visuals;
        self.warnings = warnings;
        self
    }

    /// What loading left out without failing, one sentence each (a visual
    /// with a bad number, a material without a colour): URDF details that
    /// ROS tools and Pinocchio also pass over. Empty for DH chains.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The mimic joints of the chain (URDF `<mimic>`): for each, its name, the
    /// index in the joint vector of the joint it follows, and the coupling
    /// `value = multiplier · q[index] + offset`. Mimic joints are not entries
    /// of the joint vector.
    ///
    /// ```
    /// use rprkin_kin::{Kinematics, SerialChain};
    /// let urdf = r#"<robot name="g">
    ///   <link name="base"/><link name="a"/><link name="b"/>
    ///   <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    ///     <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
    ///   <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    ///     <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/>
    ///     <mimic joint="j1" multiplier="2" offset="0"/></joint>
    /// </robot>"#;
    /// let chain = SerialChain::from_urdf_str(urdf, None)?;
    /// assert_eq!(chain.dof(), 1);
    /// assert_eq!(chain.mimic_joints()[0].name, "j2");
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn mimic_joints(&self) -> &[MimicJoint] {
        &self.mimics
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
    fn walk<S: Level>(
        &self,
        simd: S,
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
        // Each segment's own value: the joint vector itself unless mimic joints couple it.
        let mut e_stack = [0.0; STACK];
        let mut e_heap = Vec::new();
        let values: &[f64] = if !self.coupled {
            &q[..n]
        } else {
            let e: &mut [f64] = if n <= STACK {
                &mut e_stack[..n]
            } else {
                e_heap.resize(n, 0.0);
                &mut e_heap
            };
            for (v, seg) in e.iter_mut().zip(&self.folded) {
                *v = seg.multiplier * q[seg.source] + seg.bias;
            }
            e
        };
        half_angles(simd, values, hs, hc);
        let mut rot = self.base.rotation;
        let mut pos = self.base.translation.vector;
        for (i, (seg, &qi)) in self.folded.iter().zip(values).enumerate() {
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
        Isometry3::from_parts(Translation3::from(pos), rot) * self.end
    }

    /// The tool pose, compiled for `simd`.
    #[inline(always)]
    pub(crate) fn pose_in<S: Level>(&self, simd: S, q: &[f64]) -> Isometry3<f64> {
        self.walk(simd, q, |_, _, _, _| {})
    }

    /// Jacobian into a preallocated 6 × dof matrix, returning the tool pose.
    fn jacobian_walk(&self, q: &[f64], j: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        simd_dispatch!(|s| self.jacobian_walk_in(s, q, j))
    }

    /// [`jacobian_walk`](SerialChain::jacobian_walk) compiled for `simd`.
    #[inline(always)]
    pub(crate) fn jacobian_walk_in<S: Level>(
        &self,
        simd: S,
        q: &[f64],
        j: &mut Matrix6xX<f64>,
    ) -> Isometry3<f64> {
        if !self.coupled {
            // Pass 1 keeps each joint's world axis in rows 3..6 of its column
            // and its world origin in rows 0..3; pass 2, with the tool point,
            // turns the origin into `axis × (p − origin)` for a revolute
            // joint (a prismatic joint's column is its axis and zeros).
            let tool = self.walk(simd, q, |i, rot, pos, seg| {
                let a = rot * seg.axis.into_inner();
                let mut c = j.column_mut(i);
                c[0] = pos.x;
                c[1] = pos.y;
                c[2] = pos.z;
                c[3] = a.x;
                c[4] = a.y;
                c[5] = a.z;
            });
            let p = tool.translation.vector;
            for (i, seg) in self.folded.iter().enumerate() {
                let mut c = j.column_mut(i);
                let o = Vector3::new(c[0], c[1], c[2]);
                let a = Vector3::new(c[3], c[4], c[5]);
                let (linear, angular) = joint_column(seg.kind, &a, &o, &p);
                c.fixed_rows_mut::<3>(0).copy_from(&linear);
                if seg.kind == JointKind::Prismatic {
                    c.fixed_rows_mut::<3>(3).copy_from(&angular);
                }
            }
            return tool;
        }
        // Mimic joints: pass 1 keeps the joint axes and origins in the
        // world; pass 2 needs the tool point, and adds each joint's column
        // into its leader's.
        j.fill(0.0);
        let mut axes = [Vector3::zeros(); 16];
        let mut origins = [Vector3::zeros(); 16];
        let mut heap_axes = Vec::new();
        let small = self.folded.len() <= 16;
        let tool = self.walk(simd, q, |i, rot, pos, seg| {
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
            let (linear, angular) = joint_column(seg.kind, &a, &o, &p);
            let col = Vector6::new(
                linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
            );
            // d(pose)/d(q[source]) sums the columns of every joint it moves, by the chain rule.
            let mut c = j.column_mut(seg.source);
            c.axpy(seg.multiplier, &col, 1.0);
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

    fn link_visuals(&self) -> &[LinkVisual] {
        &self.boxes
    }

    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        simd_dispatch!(|s| self.pose_in(s, q))
    }

    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.joints.len(), "joint vector length");
        let mut frames = Vec::with_capacity(self.links.len());
        let mut t = self.base;
        frames.push(t);
        let mut k = 0;
        for seg in &self.segments {
            t *= seg.origin;
            if seg.kind != JointKind::Fixed {
                let f = &self.folded[k];
                let value = if self.coupled {
                    f.multiplier * q[f.source] + f.bias
                } else {
                    q[k]
                };
                t *= motion(seg.kind, &seg.axis, value);
                k += 1;
            }
            frames.push(t);
        }
        frames
    }

    /// Each movable segment moves its child link (`links[i + 1]` for segment i).
    fn joint_placements(&self) -> Vec<JointPlacement> {
        self.segments
            .iter()
            .enumerate()
            .filter(|(_, seg)| seg.kind != JointKind::Fixed)
            .zip(&self.folded)
            .enumerate()
            .map(|(k, ((i, seg), f))| JointPlacement {
                frame: i + 1,
                axis: seg.axis.into_inner(),
                prismatic: seg.kind == JointKind::Prismatic,
                source: if self.coupled { f.source } else { k },
                multiplier: if self.coupled { f.multiplier } else { 1.0 },
            })
            .collect()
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
