//! Reading a serial chain from URDF: a small reader of its own on quick-xml,
//! linear in the file's size, that knows each element's line.
//!
//! What it follows (the URDF specification, and what ROS tools and Pinocchio
//! do on the same file):
//! - Only `<link>`, `<joint>` and `<material>` elements that are children of
//!   `<robot>` define anything; a `<joint name=…/>` inside `<transmission>`,
//!   `<ros2_control>` or `<gazebo>` is never read as a joint.
//! - Kinematic data (joint type, parent, child, origin, axis, limit, mimic) must
//!   be well-formed: a bad number there is an error with its line.
//! - Visual details (geometry, material, texture) never stop a load: a visual
//!   with a bad or missing number is left out with a warning
//!   ([`SerialChain::warnings`]); textures are ignored.
//! - `<limit>` is required for revolute and prismatic joints; its `lower` and
//!   `upper` default to 0, and `lower = upper` locks the joint there.
//! - `<mimic joint= multiplier= offset=>` couples a joint to another one
//!   (`q = multiplier · q_leader + offset`; defaults 1 and 0).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use quick_xml::events::{BytesStart, Event};

use crate::chain::{Mimic, Segment, SerialChain};
use crate::error::{KinError, Result, brief, name_list as listing};
use crate::joint::{JointKind, JointLimits};
use crate::visual::{LinkVisual, Shape};

/// Deepest element kept below `<robot>` (a link's `<visual><geometry><mesh>`
/// is depth 4); deeper content (plugin configuration) is skipped unread.
const MAX_DEPTH: usize = 8;

/// An XML element: its name, attributes, children and 1-based line.
#[derive(Debug, Default)]
struct El {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<El>,
    line: usize,
}

impl El {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&El> {
        self.children.iter().find(|c| c.name == name)
    }

    fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a El> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

/// Counts lines as the reader moves forward (each byte is looked at once).
struct Lines<'x> {
    xml: &'x [u8],
    at: usize,
    line: usize,
}

impl Lines<'_> {
    fn line_at(&mut self, byte: usize) -> usize {
        let end = byte.min(self.xml.len());
        if end >= self.at {
            self.line += self.xml[self.at..end]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.at = end;
            self.line
        } else {
            1 + self.xml[..end].iter().filter(|&&b| b == b'\n').count()
        }
    }
}

fn element(e: &BytesStart<'_>, line: usize) -> std::result::Result<El, String> {
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|e| format!("malformed attribute: {e}"))?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|e| format!("malformed attribute {key}: {e}"))?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(El {
        name: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        attrs,
        children: Vec::new(),
        line,
    })
}

/// Reads the XML into its root element (children deeper than [`MAX_DEPTH`] left out).
fn read_xml(xml: &str, err: &UrdfErr<'_>) -> Result<El> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut lines = Lines {
        xml: xml.as_bytes(),
        at: 0,
        line: 1,
    };
    // Open elements that are kept, and how many skipped ones are open below the last.
    let mut stack: Vec<El> = Vec::new();
    let mut skipped = 0usize;
    let mut root: Option<El> = None;
    loop {
        let pos = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => {
                let at = reader.error_position() as usize;
                return Err(err(Some(lines.line_at(at)), format!("malformed XML: {e}")));
            }
        };
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let empty = matches!(event, Event::Empty(_));
                if root.is_some() {
                    return Err(err(
                        Some(lines.line_at(pos)),
                        "malformed XML: content after the root element".into(),
                    ));
                }
                if skipped > 0 || stack.len() > MAX_DEPTH {
                    if !empty {
                        skipped += 1;
                    }
                    continue;
                }
                let line = lines.line_at(pos);
                let el = element(e, line).map_err(|m| err(Some(line), m))?;
                if empty {
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(el),
                        None => root = Some(el),
                    }
                } else {
                    stack.push(el);
                }
            }
            Event::End(_) => {
                if skipped > 0 {
                    skipped -= 1;
                    continue;
                }
                let Some(done) = stack.pop() else {
                    return Err(err(
                        Some(lines.line_at(pos)),
                        "malformed XML: a closing tag without its opening tag".into(),
                    ));
                };
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(err(
            Some(open.line),
            format!("malformed XML: <{}> is never closed", brief(&open.name)),
        ));
    }
    root.ok_or_else(|| {
        err(
            None,
            "the text has no XML element (expected <robot>)".into(),
        )
    })
}

/// Parses `N` whitespace-separated numbers.
fn numbers<const N: usize>(text: &str) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    let mut it = text.split_whitespace();
    for v in &mut out {
        *v = it.next()?.parse().ok()?;
    }
    it.next().is_none().then_some(out)
}

/// The attribute `key` of `el` as `N` numbers, `default` when absent; the
/// message names the element, the attribute and the text.
fn attr_numbers<const N: usize>(
    el: &El,
    key: &str,
    default: [f64; N],
) -> std::result::Result<[f64; N], String> {
    match el.attr(key) {
        None => Ok(default),
        Some(text) => numbers::<N>(text).ok_or_else(|| {
            format!(
                "<{}> attribute {key}=\"{}\" must be {N} number{}",
                el.name,
                brief(text),
                if N == 1 { "" } else { "s" }
            )
        }),
    }
}

fn attr_number(el: &El, key: &str, default: f64) -> std::result::Result<f64, String> {
    attr_numbers::<1>(el, key, [default]).map(|[v]| v)
}

/// The pose of an `<origin xyz= rpy=>` child (identity without one).
fn origin(el: &El) -> std::result::Result<Isometry3<f64>, String> {
    let Some(o) = el.child("origin") else {
        return Ok(Isometry3::identity());
    };
    let [x, y, z] = attr_numbers(o, "xyz", [0.0; 3])?;
    let [r, p, yaw] = attr_numbers(o, "rpy", [0.0; 3])?;
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    ))
}

/// An error of the file being read, at a line where known.
type UrdfErr<'a> = dyn Fn(Option<usize>, String) -> KinError + 'a;

/// A `<joint>` of the robot, its kinematic data read and checked.
struct JointEl<'x> {
    name: &'x str,
    kind: &'x str,
    parent: &'x str,
    child: &'x str,
    line: usize,
    el: &'x El,
}

/// The robot: its links (with their elements), joints and named materials.
struct Model<'x> {
    name: &'x str,
    links: Vec<&'x El>,
    link_index: HashMap<&'x str, usize>,
    joints: Vec<JointEl<'x>>,
    materials: HashMap<&'x str, &'x El>,
}

impl<'x> Model<'x> {
    fn new(robot: &'x El, err: &UrdfErr<'_>) -> Result<Self> {
        if robot.name != "robot" {
            return Err(err(
                Some(robot.line),
                format!(
                    "the root element is <{}>, expected <robot>",
                    brief(&robot.name)
                ),
            ));
        }
        let mut links = Vec::new();
        let mut link_index = HashMap::new();
        for l in robot.children("link") {
            let Some(name) = l.attr("name") else {
                return Err(err(Some(l.line), "<link> has no name attribute".into()));
            };
            if link_index.insert(name, links.len()).is_some() {
                return Err(err(
                    Some(l.line),
                    format!("two links are named \"{}\"", brief(name)),
                ));
            }
            links.push(l);
        }
        let mut joints = Vec::new();
        let mut joint_names = HashMap::new();
        for j in robot.children("joint") {
            let line = j.line;
            let need = |key: &str| {
                j.attr(key)
                    .ok_or_else(|| err(Some(line), format!("<joint> has no {key} attribute")))
            };
            let name = need("name")?;
            let kind = need("type")?;
            let link_of = |tag: &str| {
                j.child(tag).and_then(|c| c.attr("link")).ok_or_else(|| {
                    err(
                        Some(line),
                        format!("joint \"{}\" has no <{tag} link=\"…\"/>", brief(name)),
                    )
                })
            };
            let (parent, child) = (link_of("parent")?, link_of("child")?);
            if joint_names.insert(name, ()).is_some() {
                return Err(err(
                    Some(line),
                    format!("two joints are named \"{}\"", brief(name)),
                ));
            }
            joints.push(JointEl {
                name,
                kind,
                parent,
                child,
                line,
                el: j,
            });
        }
        let materials = robot
            .children("material")
            .filter_map(|m| Some((m.attr("name")?, m)))
            .collect();
        Ok(Model {
            name: robot.attr("name").unwrap_or("robot"),
            links,
            link_index,
            joints,
            materials,
        })
    }
}

/// The link tree: each link's parent joint, which links have children, the root.
struct Tree {
    /// For each link (by index), the joint (by index) whose child it is.
    parent_joint: Vec<Option<usize>>,
    has_children: Vec<bool>,
    root: usize,
}

impl Tree {
    fn new(model: &Model<'_>, err: &UrdfErr<'_>) -> Result<Self> {
        let n = model.links.len();
        let mut parent_joint = vec![None; n];
        let mut has_children = vec![false; n];
        for (k, j) in model.joints.iter().enumerate() {
            let index = |l: &str| {
                model.link_index.get(l).copied().ok_or_else(|| {
                    err(
                        Some(j.line),
                        format!(
                            "joint \"{}\" names unknown link \"{}\"",
                            brief(j.name),
                            brief(l)
                        ),
                    )
                })
            };
            let (p, c) = (index(j.parent)?, index(j.child)?);
            if parent_joint[c].replace(k).is_some() {
                return Err(err(
                    Some(j.line),
                    format!("link \"{}\" is the child of two joints", brief(j.child)),
                ));
            }
            has_children[p] = true;
        }
        let roots: Vec<usize> = (0..n).filter(|&l| parent_joint[l].is_none()).collect();
        let [root] = roots[..] else {
            return Err(err(
                None,
                format!(
                    "expected one root link (a link that is no joint's child), found {}: {}",
                    roots.len(),
                    listing(roots.iter().map(|&l| name_of(model.links[l])))
                ),
            ));
        };
        Ok(Tree {
            parent_joint,
            has_children,
            root,
        })
    }

    /// The tip link: the one asked for, or the only leaf.
    fn tip(&self, model: &Model<'_>, tip: Option<&str>, err: &UrdfErr<'_>) -> Result<usize> {
        let leaves: Vec<usize> = (0..model.links.len())
            .filter(|&l| !self.has_children[l])
            .collect();
        let leaf_names = || listing(leaves.iter().map(|&l| name_of(model.links[l])));
        match tip {
            Some(t) => model.link_index.get(t).copied().ok_or_else(|| {
                err(
                    None,
                    format!(
                        "unknown tip link \"{}\" (the robot has {} links; its {} leaf links, the usual tips: {})",
                        brief(t),
                        model.links.len(),
                        leaves.len(),
                        leaf_names()
                    ),
                )
            }),
            None => match leaves[..] {
                [leaf] => Ok(leaf),
                _ => Err(err(
                    None,
                    format!(
                        "the tree has {} leaf links ({}): choose the tip link",
                        leaves.len(),
                        leaf_names()
                    ),
                )),
            },
        }
    }

    /// The joints (by index) from the root down to link `tip`, in chain order.
    fn joints_to(&self, tip: usize, model: &Model<'_>, err: &UrdfErr<'_>) -> Result<Vec<usize>> {
        let mut chain = Vec::new();
        let mut link = tip;
        while link != self.root {
            let Some(j) = self.parent_joint[link] else {
                break;
            };
            if chain.len() > model.joints.len() {
                return Err(err(None, "the joints form a cycle".into()));
            }
            chain.push(j);
            link = model.link_index[model.joints[j].parent];
        }
        chain.reverse();
        Ok(chain)
    }
}

fn name_of(link: &El) -> &str {
    link.attr("name").unwrap_or("")
}

/// One joint of the chain as a segment: its kind, limits (checked), origin, axis and mimic.
fn segment(j: &JointEl<'_>, err: &UrdfErr<'_>) -> Result<(String, Segment, JointLimits)> {
    let line = Some(j.line);
    let at = |m: String| err(line, format!("joint \"{}\": {m}", brief(j.name)));
    let kind = match j.kind {
        "revolute" => JointKind::Revolute,
        "continuous" => JointKind::Continuous,
        "prismatic" => JointKind::Prismatic,
        "fixed" => JointKind::Fixed,
        other => {
            return Err(KinError::UnsupportedJoint {
                joint: brief(j.name),
                kind: brief(other),
                reason: "supported: revolute, continuous, prismatic, fixed",
            });
        }
    };
    let limits = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            let Some(limit) = j.el.child("limit") else {
                return Err(err(
                    line,
                    format!(
                        "{} joint \"{}\" has no <limit lower=.. upper=..> element",
                        kind.urdf_name(),
                        brief(j.name)
                    ),
                ));
            };
            // The specification's defaults: a missing bound is 0.
            let lower = attr_number(limit, "lower", 0.0).map_err(at)?;
            let upper = attr_number(limit, "upper", 0.0).map_err(at)?;
            JointLimits::new(j.name, lower, upper).map_err(|e| at(e.to_string()))?
        }
        _ => JointLimits::UNBOUNDED,
    };
    let axis = match j.el.child("axis") {
        Some(a) => attr_numbers(a, "xyz", [1.0, 0.0, 0.0]).map_err(at)?,
        None => [1.0, 0.0, 0.0],
    };
    let mimic = match j.el.child("mimic") {
        Some(m) if kind != JointKind::Fixed => Some(Mimic {
            leader: m
                .attr("joint")
                .ok_or_else(|| at("<mimic> has no joint attribute".into()))?
                .to_owned(),
            multiplier: attr_number(m, "multiplier", 1.0).map_err(at)?,
            offset: attr_number(m, "offset", 0.0).map_err(at)?,
        }),
        _ => None,
    };
    if let Some(m) = &mimic
        && !(m.multiplier.is_finite() && m.offset.is_finite())
    {
        return Err(at("<mimic> multiplier and offset must be finite".into()));
    }
    Ok((
        j.name.to_owned(),
        Segment {
            origin: origin(j.el).map_err(at)?,
            kind,
            axis: Unit::new_unchecked(Vector3::new(axis[0], axis[1], axis[2])),
            mimic,
        },
        limits,
    ))
}

/// The colour of a `<material>`: inline `<color rgba>` or the named material's.
fn material_color(
    m: &El,
    materials: &HashMap<&str, &El>,
    warn: &mut dyn FnMut(String),
) -> Option<[f64; 4]> {
    let from = |el: &El, warn: &mut dyn FnMut(String)| {
        let c = el.child("color")?;
        match attr_numbers::<4>(c, "rgba", [0.0; 4]) {
            Ok(rgba) if rgba.iter().all(|v| (0.0..=1.0).contains(v)) => Some(rgba),
            Ok(_) => {
                warn(format!(
                    "line {}: <color> rgba must be four numbers in [0, 1]; colour ignored",
                    c.line
                ));
                None
            }
            Err(m) => {
                warn(format!("line {}: {m}; colour ignored", c.line));
                None
            }
        }
    };
    from(m, warn).or_else(|| {
        let named = materials.get(m.attr("name")?)?;
        from(named, warn)
    })
}

/// The shape of a `<geometry>`, or why it is left out.
fn shape(g: &El) -> std::result::Result<Shape, String> {
    let positive = |v: f64, what: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!("{what} = {v} must be a finite number > 0"))
        }
    };
    let Some(s) = g.children.first() else {
        return Err("<geometry> is empty".into());
    };
    Ok(match s.name.as_str() {
        "box" => {
            let size = attr_numbers::<3>(s, "size", [f64::NAN; 3])?;
            for v in size {
                positive(v, "box size")?;
            }
            Shape::Box { size }
        }
        "cylinder" | "capsule" => {
            let radius = positive(attr_number(s, "radius", f64::NAN)?, "radius")?;
            let mut length = positive(attr_number(s, "length", f64::NAN)?, "length")?;
            if s.name == "capsule" {
                length += 2.0 * radius;
            }
            Shape::Cylinder { radius, length }
        }
        "sphere" => Shape::Sphere {
            radius: positive(attr_number(s, "radius", f64::NAN)?, "radius")?,
        },
        "mesh" => {
            let uri = s
                .attr("filename")
                .ok_or("<mesh> has no filename attribute")?
                .to_owned();
            let scale = match s.attr("scale").map(numbers::<1>) {
                // One number is a uniform scale (what some exporters write).
                Some(Some([k])) => [k; 3],
                _ => attr_numbers::<3>(s, "scale", [1.0; 3])?,
            };
            if !scale.iter().all(|k| k.is_finite() && *k != 0.0) {
                return Err("mesh scale must be finite and non-zero".into());
            }
            Shape::Mesh { uri, scale }
        }
        other => return Err(format!("<{}> is not a URDF geometry", brief(other))),
    })
}

/// The visuals of the chain's links, with a warning for each one left out.
fn link_visuals(model: &Model<'_>, links: &[usize], warnings: &mut Vec<String>) -> Vec<LinkVisual> {
    let mut out = Vec::new();
    for (index, &l) in links.iter().enumerate() {
        let link = model.links[l];
        for v in link.children("visual") {
            let mut warn = |m: String| {
                warnings.push(format!("link \"{}\": {m}", brief(name_of(link))));
            };
            let shape = v
                .child("geometry")
                .ok_or_else(|| "<visual> has no <geometry>".to_owned())
                .and_then(shape);
            let origin = origin(v);
            let (shape, origin) = match (shape, origin) {
                (Ok(s), Ok(o)) => (s, o),
                (Err(m), _) | (_, Err(m)) => {
                    warn(format!("line {}: visual left out: {m}", v.line));
                    continue;
                }
            };
            let rgba = v
                .child("material")
                .and_then(|m| material_color(m, &model.materials, &mut warn));
            out.push(LinkVisual {
                link: index,
                origin,
                shape,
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
    /// What is read, and what is passed over with a warning
    /// ([`SerialChain::warnings`]), is described in the crate's
    /// `docs/conventions.md` ("URDF").
    ///
    /// # Errors
    /// [`KinError::Urdf`] naming the file (and line, where known) for an
    /// unreadable or malformed file, an unknown link, a revolute or prismatic
    /// joint without `<limit>`, a bad number in a joint, or a tree with no
    /// single root or leaf; [`KinError::UnsupportedJoint`] for floating,
    /// planar or other joints on the chain.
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
        let root = read_xml(xml.trim_start_matches('\u{feff}'), &err)?;
        let model = Model::new(&root, &err)?;
        if model.links.is_empty() {
            return Err(err(None, "the robot has no <link>".into()));
        }
        let tree = Tree::new(&model, &err)?;
        let tip = tree.tip(&model, tip, &err)?;
        let chain = tree.joints_to(tip, &model, &err)?;
        let mut links = vec![tree.root];
        let mut segments = Vec::with_capacity(chain.len());
        for &j in &chain {
            let joint = &model.joints[j];
            segments.push(segment(joint, &err)?);
            links.push(model.link_index[joint.child]);
        }
        let mut warnings = Vec::new();
        let visuals = link_visuals(&model, &links, &mut warnings);
        let names = links
            .iter()
            .map(|&l| name_of(model.links[l]).to_owned())
            .collect();
        let chain =
            SerialChain::from_segments(model.name, names, segments).map_err(|e| match e {
                KinError::InvalidParameter { .. } => err(None, e.to_string()),
                other => other,
            })?;
        Ok(chain.with_visuals(visuals, warnings))
    }
}
