//! Writing URDF text for the built-in arms.

use std::fmt::Write as _;

use crate::joint::{JointKind, JointLimits};

use crate::visual::{LinkVisual, Shape};

/// One joint of the URDF.
pub(crate) struct UrdfJoint<'a> {
    pub name: &'a str,
    pub kind: JointKind,
    pub parent: &'a str,
    pub child: &'a str,
    pub xyz: [f64; 3],
    pub axis: [f64; 3],
    pub limits: Option<JointLimits>,
}

/// Builds URDF text. Numbers are written in Rust's shortest round-trip form,
/// so a file read back gives the same `f64`s.
pub(crate) struct UrdfWriter {
    s: String,
}

/// `text` with XML's five special characters escaped, for an attribute value.
fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

impl UrdfWriter {
    pub fn new(robot: &str, comment: &str) -> Self {
        let mut s = String::new();
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        let _ = writeln!(s, "<!-- {comment} -->");
        let _ = writeln!(s, "<robot name=\"{robot}\">");
        UrdfWriter { s }
    }

    /// A link with its visuals (each with its own colour, when it has one).
    pub fn link(&mut self, name: &str, visuals: &[&LinkVisual]) {
        if visuals.is_empty() {
            let _ = writeln!(self.s, "  <link name=\"{name}\"/>");
            return;
        }
        let _ = writeln!(self.s, "  <link name=\"{name}\">");
        for (k, v) in visuals.iter().enumerate() {
            let t = v.origin.translation.vector;
            let (r, p, y) = v.origin.rotation.euler_angles();
            let geometry = match &v.shape {
                Shape::Box { size } => format!("<box size=\"{}\"/>", v3(*size)),
                Shape::Cylinder { radius, length } => {
                    format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>")
                }
                Shape::Sphere { radius } => format!("<sphere radius=\"{radius}\"/>"),
                Shape::Mesh { uri, scale } => format!(
                    "<mesh filename=\"{}\" scale=\"{}\"/>",
                    xml_escape(uri),
                    v3(*scale)
                ),
            };
            let material = v
                .rgba
                .map(|c| {
                    format!(
                        "\n      <material name=\"{name}_{k}\"><color rgba=\"{} {} {} {}\"/></material>",
                        c[0], c[1], c[2], c[3]
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(
                self.s,
                "    <visual>\n      <origin xyz=\"{}\" rpy=\"{}\"/>\n      <geometry>{geometry}</geometry>{material}\n    </visual>",
                v3([t.x, t.y, t.z]),
                v3([r, p, y]),
            );
        }
        let _ = writeln!(self.s, "  </link>");
    }

    /// Every link of `links` with the visuals of `visuals` that belong to it.
    pub fn links(&mut self, links: &[String], visuals: &[LinkVisual]) {
        for (i, name) in links.iter().enumerate() {
            let mine: Vec<&LinkVisual> = visuals.iter().filter(|b| b.link == i).collect();
            self.link(name, &mine);
        }
    }

    pub fn joint(&mut self, j: &UrdfJoint<'_>) {
        let _ = writeln!(
            self.s,
            "  <joint name=\"{}\" type=\"{}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
            j.name,
            j.kind.urdf_name(),
            j.parent,
            j.child,
            v3(j.xyz)
        );
        if j.kind != JointKind::Fixed {
            let _ = writeln!(self.s, "    <axis xyz=\"{}\"/>", v3(j.axis));
        }
        if let Some(l) = j.limits {
            // Effort and velocity are required by the URDF format but not modelled here.
            let _ = writeln!(
                self.s,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>",
                l.lower, l.upper
            );
        }
        let _ = writeln!(self.s, "  </joint>");
    }

    pub fn finish(mut self) -> String {
        self.s.push_str("</robot>\n");
        self.s
    }
}
