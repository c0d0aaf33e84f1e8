//! Reading a serial chain from URDF (with urdf-rs, plus a scan for line numbers).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use quick_xml::events::Event;

use crate::chain::{Segment, SerialChain};
use crate::error::{KinError, Result};
use crate::joint::{JointKind, JointLimits};
use crate::visual::LinkBox;

/// What the XML scan learns about each `<joint>`: its line and whether it has a `<limit>`.
struct JointScan {
    line: usize,
    has_limit: bool,
}

fn line_of(xml: &str, byte: u64) -> usize {
    let end = (byte as usize).min(xml.len());
    xml.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Scans the XML: reports malformed XML with its line, and finds each joint's line and `<limit>`.
fn scan(xml: &str, source: &str) -> Result<HashMap<String, JointScan>> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut joints = HashMap::new();
    let mut current: Option<String> = None;
    let mut depth_in_joint = 0usize;
    loop {
        let pos = reader.buffer_position();
        let event = reader.read_event().map_err(|e| KinError::Urdf {
            source_name: source.to_owned(),
            line: Some(line_of(xml, reader.error_position())),
            message: format!("malformed XML: {e}"),
        })?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let is_empty = matches!(event, Event::Empty(_));
                let name = e.name();
                if name.as_ref() == b"joint" && current.is_none() {
                    let jname = e
                        .try_get_attribute("name")
                        .ok()
                        .flatten()
                        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
                        .unwrap_or_default();
                    joints.insert(
                        jname.clone(),
                        JointScan {
                            line: line_of(xml, pos),
                            has_limit: false,
                        },
                    );
                    if !is_empty {
                        current = Some(jname);
                        depth_in_joint = 0;
                    }
                } else if let Some(j) = &current {
                    if name.as_ref() == b"limit"
                        && depth_in_joint == 0
                        && let Some(s) = joints.get_mut(j)
                    {
                        s.has_limit = true;
                    }
                    if !is_empty {
                        depth_in_joint += 1;
                    }
                }
            }
            Event::End(_) if current.is_some() => {
                if depth_in_joint == 0 {
                    current = None;
                } else {
                    depth_in_joint -= 1;
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(joints)
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, yaw] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, yaw),
    )
}

/// Box visuals of the chain's links. Cylinders, capsules and spheres become
/// their bounding boxes; meshes are left out (no mesh loading here).
fn link_boxes(robot: &urdf_rs::Robot, links: &[String]) -> Vec<LinkBox> {
    let named = |name: &str| {
        robot
            .materials
            .iter()
            .find(|m| m.name == name)
            .and_then(|m| m.color.as_ref())
            .map(|c| c.rgba.0)
    };
    let mut out = Vec::new();
    for (index, name) in links.iter().enumerate() {
        let Some(link) = robot.links.iter().find(|l| &l.name == name) else {
            continue;
        };
        for v in &link.visual {
            let size = match &v.geometry {
                urdf_rs::Geometry::Box { size } => size.0,
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    [2.0 * radius, 2.0 * radius, *length]
                }
                urdf_rs::Geometry::Capsule { radius, length } => {
                    [2.0 * radius, 2.0 * radius, length + 2.0 * radius]
                }
                urdf_rs::Geometry::Sphere { radius } => [2.0 * radius; 3],
                urdf_rs::Geometry::Mesh { .. } => continue,
            };
            if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                continue;
            }
            let rgba = v
                .material
                .as_ref()
                .and_then(|m| {
                    m.color
                        .as_ref()
                        .map(|c| c.rgba.0)
                        .or_else(|| named(&m.name))
                })
                .unwrap_or([0.6, 0.6, 0.65, 1.0]);
            out.push(LinkBox {
                link: index,
                origin: pose(&v.origin),
                size,
                rgba,
            });
        }
    }
    out
}

/// The largest URDF file read, bytes (64 MiB; the largest public robot
/// descriptions are a few MB).
pub const MAX_URDF_BYTES: u64 = 64 << 20;

/// Reads a URDF file's text: a regular file of at most [`MAX_URDF_BYTES`].
///
/// # Errors
/// [`KinError::Urdf`] naming the file for a missing, unreadable, non-regular
/// (a device, a pipe, a folder) or too large file.
pub fn read_urdf_file(path: &Path) -> Result<String> {
    let err = |message: String| KinError::Urdf {
        source_name: path.display().to_string(),
        line: None,
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    if !meta.is_file() {
        return Err(err("not a regular file".into()));
    }
    if meta.len() > MAX_URDF_BYTES {
        return Err(err(format!(
            "the file has {} bytes, more than the {MAX_URDF_BYTES} bytes a URDF may have",
            meta.len()
        )));
    }
    std::fs::read_to_string(path).map_err(|e| err(format!("cannot read the file: {e}")))
}

/// # URDF
impl SerialChain {
    /// Reads a URDF file and builds the chain from its root link to `tip`
    /// (or to its only leaf link when `tip` is `None`).
    ///
    /// # Errors
    /// [`KinError::Urdf`] naming the file (and line, where known) for an
    /// unreadable or malformed file, an unknown link, a revolute or prismatic
    /// joint without `<limit>`, or a tree with no single root or leaf;
    /// [`KinError::UnsupportedJoint`] for floating, planar or spherical joints.
    pub fn from_urdf_file(path: impl AsRef<Path>, tip: Option<&str>) -> Result<Self> {
        let path = path.as_ref();
        let xml = read_urdf_file(path)?;
        Self::parse_urdf(&xml, &path.display().to_string(), tip)
    }

    /// As [`from_urdf_str`](SerialChain::from_urdf_str), naming `source`
    /// (a file name) in errors: for callers that read the file themselves.
    ///
    /// # Errors
    /// As [`from_urdf_file`](SerialChain::from_urdf_file).
    pub fn from_urdf_text(xml: &str, source: &str, tip: Option<&str>) -> Result<Self> {
        Self::parse_urdf(xml, source, tip)
    }

    /// As [`from_urdf_file`](SerialChain::from_urdf_file), from URDF text.
    ///
    /// # Errors
    /// As [`from_urdf_file`](SerialChain::from_urdf_file), with `<string>` as the source.
    ///
    /// ```
    /// use rprkin_kin::{Arm4, Kinematics, SerialChain};
    /// let chain = SerialChain::from_urdf_str(&Arm4::default().to_urdf(), Some("tool"))?;
    /// assert_eq!(chain.dof(), 4);
    /// let err = SerialChain::from_urdf_str("<robot name='r'><link name='a'/>", None).unwrap_err();
    /// assert!(err.to_string().starts_with("URDF <string>"));
    /// # Ok::<(), rprkin_kin::KinError>(())
    /// ```
    pub fn from_urdf_str(xml: &str, tip: Option<&str>) -> Result<Self> {
        Self::parse_urdf(xml, "<string>", tip)
    }

    fn parse_urdf(xml: &str, source: &str, tip: Option<&str>) -> Result<Self> {
        let err = |line: Option<usize>, message: String| KinError::Urdf {
            source_name: source.to_owned(),
            line,
            message,
        };
        let scanned = scan(xml, source)?;
        let robot = urdf_rs::read_from_string(xml).map_err(|e| err(None, e.to_string()))?;
        if robot.links.is_empty() {
            return Err(err(None, "the robot has no <link>".into()));
        }
        let tree = Tree::new(&robot, &scanned, &err)?;
        let tip = tree.tip(tip, &err)?;
        let chain = tree.joints_to(tip, &err)?;
        let mut links = vec![tree.root.to_owned()];
        let mut segments = Vec::with_capacity(chain.len());
        for j in chain {
            segments.push(segment(j, &scanned, &err)?);
            links.push(j.child.link.clone());
        }
        let boxes = link_boxes(&robot, &links);
        let chain =
            SerialChain::from_segments(&robot.name, links, segments).map_err(|e| match e {
                KinError::InvalidParameter { .. } => err(None, e.to_string()),
                other => other,
            })?;
        Ok(chain.with_boxes(boxes))
    }
}

/// An error of the file being read, at a line where known.
type UrdfErr<'a> = dyn Fn(Option<usize>, String) -> KinError + 'a;

/// The link tree of a URDF: each link's parent joint, which links have children, the root.
struct Tree<'r> {
    links: Vec<&'r str>,
    parent_joint: HashMap<&'r str, &'r urdf_rs::Joint>,
    has_children: HashMap<&'r str, bool>,
    root: &'r str,
    joint_count: usize,
}

impl<'r> Tree<'r> {
    fn new(
        robot: &'r urdf_rs::Robot,
        scanned: &HashMap<String, JointScan>,
        err: &UrdfErr<'_>,
    ) -> Result<Self> {
        let line_of_joint = |name: &str| scanned.get(name).map(|s| s.line);
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        let mut has_children: HashMap<&str, bool> = HashMap::new();
        let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        for j in &robot.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains(&l.as_str()) {
                    return Err(err(
                        line_of_joint(&j.name),
                        format!("joint \"{}\" names unknown link \"{l}\"", j.name),
                    ));
                }
            }
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(err(
                    line_of_joint(&j.name),
                    format!("link \"{}\" is the child of two joints", j.child.link),
                ));
            }
            has_children.insert(j.parent.link.as_str(), true);
        }
        let roots: Vec<&str> = links
            .iter()
            .copied()
            .filter(|l| !parent_joint.contains_key(l))
            .collect();
        let [root] = roots[..] else {
            return Err(err(
                None,
                format!(
                    "expected one root link (a link that is no joint's child), found {}: {}",
                    roots.len(),
                    roots.join(", ")
                ),
            ));
        };
        Ok(Tree {
            links,
            parent_joint,
            has_children,
            root,
            joint_count: robot.joints.len(),
        })
    }

    /// The tip link: the one asked for, or the only leaf.
    fn tip<'t>(&self, tip: Option<&'t str>, err: &UrdfErr<'_>) -> Result<&'t str>
    where
        'r: 't,
    {
        match tip {
            Some(t) if self.links.contains(&t) => Ok(t),
            Some(t) => Err(err(
                None,
                format!(
                    "unknown tip link \"{t}\" (links: {})",
                    self.links.join(", ")
                ),
            )),
            None => {
                let leaves: Vec<&str> = self
                    .links
                    .iter()
                    .copied()
                    .filter(|l| !self.has_children.contains_key(l))
                    .collect();
                match leaves[..] {
                    [leaf] => Ok(leaf),
                    _ => Err(err(
                        None,
                        format!(
                            "the tree has {} leaf links ({}): choose the tip link",
                            leaves.len(),
                            leaves.join(", ")
                        ),
                    )),
                }
            }
        }
    }

    /// The joints from the root down to `tip`, in chain order.
    fn joints_to(&self, tip: &str, err: &UrdfErr<'_>) -> Result<Vec<&'r urdf_rs::Joint>> {
        let mut chain = Vec::new();
        let mut link = tip;
        while link != self.root {
            let Some(j) = self.parent_joint.get(link) else {
                break;
            };
            if chain.len() > self.joint_count {
                return Err(err(None, "the joints form a cycle".into()));
            }
            chain.push(*j);
            link = j.parent.link.as_str();
        }
        chain.reverse();
        Ok(chain)
    }
}

/// One joint of the chain as a segment: its kind, limits (checked), origin and axis.
fn segment(
    j: &urdf_rs::Joint,
    scanned: &HashMap<String, JointScan>,
    err: &UrdfErr<'_>,
) -> Result<(String, Segment, JointLimits)> {
    let line = scanned.get(&j.name).map(|s| s.line);
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(KinError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
                reason: "supported: revolute, continuous, prismatic, fixed",
            });
        }
    };
    let limits = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            if !scanned.get(&j.name).is_some_and(|s| s.has_limit) {
                return Err(err(
                    line,
                    format!(
                        "{} joint \"{}\" has no <limit lower=.. upper=..> element",
                        kind.urdf_name(),
                        j.name
                    ),
                ));
            }
            JointLimits::new(&j.name, j.limit.lower, j.limit.upper)
                .map_err(|e| err(line, format!("joint \"{}\": {e}", j.name)))?
        }
        _ => JointLimits::UNBOUNDED,
    };
    let [ax, ay, az] = j.axis.xyz.0;
    Ok((
        j.name.clone(),
        Segment {
            origin: pose(&j.origin),
            kind,
            axis: Unit::new_unchecked(Vector3::new(ax, ay, az)),
        },
        limits,
    ))
}
