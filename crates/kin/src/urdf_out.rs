//! Writing URDF text for the built-in arms.

use std::fmt::Write as _;

use crate::joint::{JointKind, JointLimits};

/// A box visual of a link: size and centre in the link frame (metres) and a material name.
pub(crate) struct BoxVisual<'a> {
    pub size: [f64; 3],
    pub xyz: [f64; 3],
    pub material: &'a str,
}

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

    pub fn material(&mut self, name: &str, rgba: [f64; 4]) {
        let _ = writeln!(
            self.s,
            "  <material name=\"{name}\"><color rgba=\"{} {} {} {}\"/></material>",
            rgba[0], rgba[1], rgba[2], rgba[3]
        );
    }

    pub fn link(&mut self, name: &str, visuals: &[BoxVisual<'_>]) {
        if visuals.is_empty() {
            let _ = writeln!(self.s, "  <link name=\"{name}\"/>");
            return;
        }
        let _ = writeln!(self.s, "  <link name=\"{name}\">");
        for v in visuals {
            let _ = writeln!(
                self.s,
                "    <visual>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"{}\"/></geometry>\n      <material name=\"{}\"/>\n    </visual>",
                v3(v.xyz),
                v3(v.size),
                v.material
            );
        }
        let _ = writeln!(self.s, "  </link>");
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
