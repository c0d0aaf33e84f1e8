//! Any serial arm: a chain of revolute, continuous, prismatic and fixed joints.

use nalgebra::{
    Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use crate::error::{KinError, Result};
use crate::joint::{Joint, JointKind, JointLimits};
use crate::model::{JointPlacement, Kinematics};
use crate::simd::{Lanes, Level};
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
/// The walk carries the frame of each joint turned by a fixed rotation `B`
/// that takes z onto the joint's axis, so that every joint turns (or slides)
/// about z: link frame `T_i = T'_i · B_iᵀ`, and
/// `T'_i = T'_(i−1) · (B_(i−1)ᵀ · O_i · B_i) · Rz(q_i)` with `O_i` the
/// joint's origin. The turned origin's rotation `P_i = B_(i−1)ᵀ R_o B_i` and
/// translation `B_(i−1)ᵀ t_o` are kept here; the joint's world axis is then
/// the third column of the turned frame, with no product.
#[derive(Debug, Clone, PartialEq)]
struct Folded {
    /// `P_i` and the turned translation, as [`Columns`].
    turned: Columns,
    kind: JointKind,
    /// The entry of the joint vector that moves this joint (its own, or its
    /// mimic leader's), and the coupling `multiplier · q[source] + bias`.
    source: usize,
    multiplier: f64,
    bias: f64,
}

impl Folded {
    /// The joint at `origin` in its parent link's frame (the fixed joints
    /// before it folded in), moving along or about the unit `axis`, after a
    /// joint turned by `before`; with its own turn `B`.
    fn new(
        origin: &Isometry3<f64>,
        kind: JointKind,
        axis: &Unit<Vector3<f64>>,
        before: &Rotation3<f64>,
    ) -> (Self, Rotation3<f64>) {
        let b = onto_z(axis);
        let folded = Folded {
            turned: turned(before, origin, &b),
            kind,
            source: 0,
            multiplier: 1.0,
            bias: 0.0,
        };
        (folded, b)
    }
}

/// A rotation's three columns and a translation, each as lanes (x, y, z, 0).
type Columns = ([[f64; 4]; 3], [f64; 4]);

/// `col · v`: a rotation's columns times a vector's first three entries.
#[inline(always)]
fn times<L: Lanes>(col: [L; 3], v: &[f64; 4]) -> L {
    col[0] * col[0].splat(v[0]) + col[1] * col[1].splat(v[1]) + col[2] * col[2].splat(v[2])
}

/// A rotation whose third column is the unit `axis`, so that it takes z
/// onto the axis: the orthonormal basis of Duff et al. (2017, "Building an
/// orthonormal basis, revisited"), with no square root or angle and so no
/// loss of precision near any direction (z itself gives the identity).
fn onto_z(axis: &Unit<Vector3<f64>>) -> Rotation3<f64> {
    let n = axis.into_inner();
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let x = Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let y = Vector3::new(b, sign + n.y * n.y * a, -n.y);
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, n]))
}

/// `t` seen between two turned frames, as [`Columns`]: rotation
/// `beforeᵀ · R_t · after`, translation `beforeᵀ · t_t`.
fn turned(before: &Rotation3<f64>, t: &Isometry3<f64>, after: &Rotation3<f64>) -> Columns {
    let r = before.inverse() * t.rotation.to_rotation_matrix() * after;
    let v = before.inverse() * t.translation.vector;
    let m = r.matrix();
    (
        [0, 1, 2].map(|c| [m[(0, c)], m[(1, c)], m[(2, c)], 0.0]),
        [v.x, v.y, v.z, 0.0],
    )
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
    /// The last joint's `B` (see [`Folded`]).
    last_turn: Rotation3<f64>,
    /// `base`: where the walk starts.
    start: Columns,
    /// `B_nᵀ · tip · tool`: what the walk applies after the last movable
    /// joint, in its turned frame.
    end: Columns,
    /// Where the base link sits in the world (identity unless set).
    base: Isometry3<f64>,
    /// The tool frame in the tip link's frame (identity unless set).
    tool: Isometry3<f64>,
    warnings: Vec<String>,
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
        // The turn `B` of the last movable joint so far (see `Folded`).
        let mut last_turn = Rotation3::identity();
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
                let (mut f, turn) =
                    Folded::new(&(pending * seg.origin), seg.kind, &seg.axis, &last_turn);
                last_turn = turn;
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
        let identity = Rotation3::identity();
        Ok(SerialChain {
            name: name.to_owned(),
            joints,
            segments: segs,
            links,
            folded,
            coupled,
            mimics,
            tip: pending,
            last_turn,
            start: turned(&identity, &Isometry3::identity(), &identity),
            end: turned(&last_turn, &pending, &identity),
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
        let identity = Rotation3::identity();
        self.start = turned(&identity, &base, &identity);
        self.end = turned(&self.last_turn, &(self.tip * tool), &identity);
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
    /// Calls `f(i, axis, origin)` for every movable joint, with the joint's
    /// axis and origin in the world as lanes (x, y, z, 0), and returns the
    /// tool pose.
    ///
    /// The frame is carried as the three columns of its rotation and its
    /// origin, each in one group of lanes (see [`Folded`]); the joints go
    /// four at a time, with one batch of sines and cosines for the four
    /// values (a mimic joint's from its leader's).
    #[inline(always)]
    fn walk<S: Level>(
        &self,
        simd: S,
        q: &[f64],
        mut f: impl FnMut(usize, S::F, S::F),
    ) -> Isometry3<f64> {
        let (b, base_t) = &self.start;
        // No `array::map` on lanes here: its closure is compiled out of
        // line, without the AVX2 features (every lane operation a call).
        let mut col = [simd.lanes(b[0]), simd.lanes(b[1]), simd.lanes(b[2])];
        let mut pos = simd.lanes(*base_t);
        for (g, segs) in self.folded.chunks(4).enumerate() {
            let at = 4 * g;
            let value = |k: usize| -> f64 {
                match segs.get(k) {
                    Some(seg) if self.coupled => seg.multiplier * q[seg.source] + seg.bias,
                    Some(_) => q[at + k],
                    None => 0.0,
                }
            };
            let values = [value(0), value(1), value(2), value(3)];
            let (sin, cos) = sin_cos_n(simd, values);
            for (k, seg) in segs.iter().enumerate() {
                let (turn, shift) = &seg.turned;
                pos = pos + times(col, shift);
                let m = [
                    times(col, &turn[0]),
                    times(col, &turn[1]),
                    times(col, &turn[2]),
                ];
                col = m;
                // Turning about z (or sliding along it) leaves the third
                // column: the joint's world axis.
                f(at + k, m[2], pos);
                match seg.kind {
                    JointKind::Prismatic => pos = pos + m[2] * pos.splat(values[k]),
                    _ => {
                        let (s, c) = (pos.splat(sin[k]), pos.splat(cos[k]));
                        col = [m[0] * c + m[1] * s, m[1] * c - m[0] * s, m[2]];
                    }
                }
            }
        }
        let (end_cols, end_t) = &self.end;
        pos = pos + times(col, end_t);
        let r = [
            times(col, &end_cols[0]).to_array(),
            times(col, &end_cols[1]).to_array(),
            times(col, &end_cols[2]).to_array(),
        ];
        let m = Matrix3::new(
            r[0][0], r[1][0], r[2][0], r[0][1], r[1][1], r[2][1], r[0][2], r[1][2], r[2][2],
        );
        let p = pos.to_array();
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)),
        )
    }

    /// The tool pose, compiled for `simd`.
    #[inline(always)]
    pub(crate) fn pose_in<S: Level>(&self, simd: S, q: &[f64]) -> Isometry3<f64> {
        self.walk(simd, q, |_, _, _| {})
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
            let cols = j.as_mut_slice();
            let tool = self.walk(simd, q, |i, a, o| {
                let (a, o) = (a.to_array(), o.to_array());
                if let Some(c) = cols.get_mut(6 * i..6 * i + 6) {
                    c.copy_from_slice(&[o[0], o[1], o[2], a[0], a[1], a[2]]);
                }
            });
            let p = tool.translation.vector;
            for (c, seg) in j.as_mut_slice().chunks_exact_mut(6).zip(&self.folded) {
                let o = Vector3::new(c[0], c[1], c[2]);
                let a = Vector3::new(c[3], c[4], c[5]);
                let (linear, angular) = joint_column(seg.kind, &a, &o, &p);
                c[..3].copy_from_slice(linear.as_slice());
                if seg.kind == JointKind::Prismatic {
                    c[3..].copy_from_slice(angular.as_slice());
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
        let tool = self.walk(simd, q, |i, a, o| {
            let (a, o) = (a.to_array(), o.to_array());
            let a = Vector3::new(a[0], a[1], a[2]);
            let o = Vector3::new(o[0], o[1], o[2]);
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
