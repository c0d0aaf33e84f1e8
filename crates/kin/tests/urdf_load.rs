//! URDF loading as real robot descriptions need it: every case here is a
//! minimal file reproducing what public robot packages contain.

use rprkin_kin::nalgebra::{Isometry3, Vector3};
use rprkin_kin::{JointKind, KinError, Kinematics, SerialChain, Shape};

fn revolute(name: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
  <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>{extra}</joint>"#
    )
}

/// A two-joint arm `base → l1 → l2` with `extra` after the joints.
fn two_joint(extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/><link name="l1"/><link name="l2"/>
  {}
  {}
  {extra}
</robot>"#,
        revolute(
            "j1",
            "base",
            "l1",
            r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#
        ),
        revolute(
            "j2",
            "l1",
            "l2",
            r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#
        ),
    )
}

#[test]
fn joints_named_in_transmissions_ros2_control_and_gazebo_are_not_joints() {
    let extra = r#"
  <transmission name="t1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <ros2_control name="sys" type="system">
    <joint name="j2"><command_interface name="position"/><state_interface name="position"/></joint>
  </ros2_control>
  <gazebo reference="j1"><joint name="j1"/></gazebo>"#;
    let chain = SerialChain::from_urdf_str(&two_joint(extra), None).unwrap();
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.joints()[0].limits.upper, 1.0);
    assert_eq!(chain.joints()[1].limits.lower, -2.0);
    // The error for a real joint without <limit> points at the joint's own line.
    let xml = two_joint("").replace(
        r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#,
        "",
    ) + "";
    let xml = xml.replace("</robot>", &format!("{extra}\n</robot>"));
    let err = SerialChain::from_urdf_str(&xml, None).unwrap_err();
    let line = xml
        .lines()
        .position(|l| l.contains(r#"<joint name="j2" type"#))
        .unwrap()
        + 1;
    assert!(
        err.to_string()
            .contains(&format!("line {line}: revolute joint \"j2\" has no <limit")),
        "{err}"
    );
}

#[test]
fn incomplete_visual_and_material_details_never_stop_a_load() {
    let xml = r#"<robot name="r">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <material name="textured"><texture/></material>
  <link name="base">
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="blue"/></visual>
    <visual><geometry><box size="0.1 oops 0.1"/></geometry></visual>
    <visual><geometry><mesh/></geometry></visual>
    <visual><geometry><cylinder radius="0.05" length="0.2"/></geometry>
      <material name="textured"><texture/></material></visual>
    <visual><geometry><sphere radius="0.1"/></geometry><material name="nowhere"/></visual>
    <visual><origin xyz="0 0 1"/><geometry><mesh filename="package://r/m.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="inline"><color rgba="0.5 0.5 0.5 1"/><texture filename=""/></material></visual>
  </link>
  <link name="tip"/>
  <joint name="j" type="continuous"><parent link="base"/><child link="tip"/></joint>
</robot>"#;
    let chain = SerialChain::from_urdf_str(xml, None).unwrap();
    let v = chain.link_visuals();
    assert_eq!(v.len(), 4, "{v:?}");
    assert_eq!(v[0].rgba, Some([0.0, 0.0, 1.0, 1.0]));
    assert_eq!(
        v[1].shape,
        Shape::Cylinder {
            radius: 0.05,
            length: 0.2
        }
    );
    assert_eq!(v[1].rgba, None);
    assert_eq!(v[2].shape, Shape::Sphere { radius: 0.1 });
    assert_eq!(
        v[3].shape,
        Shape::Mesh {
            uri: "package://r/m.stl".into(),
            scale: [0.001; 3]
        }
    );
    assert_eq!(v[3].rgba, Some([0.5, 0.5, 0.5, 1.0]));
    assert_eq!(v[3].origin, Isometry3::translation(0.0, 0.0, 1.0));
    let w = chain.warnings();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].contains("line 6") && w[0].contains("size=\"0.1 oops 0.1\""));
    assert!(w[1].contains("<mesh> has no filename"));
    // The joint's default axis is x (URDF), continuous joints are unbounded.
    assert_eq!(chain.joints()[0].kind, JointKind::Continuous);
    assert!(chain.joints()[0].limits.upper.is_infinite());
}

#[test]
fn a_byte_order_mark_and_leading_space_are_text() {
    let xml = format!("\u{feff}  \n\n{}", two_joint(""));
    assert_eq!(SerialChain::from_urdf_str(&xml, None).unwrap().dof(), 2);
}

#[test]
fn missing_lower_and_upper_read_as_zero_and_lock_the_joint() {
    let xml = two_joint("").replace(
        r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#,
        r#"<limit effort="1" velocity="1"/>"#,
    );
    let chain = SerialChain::from_urdf_str(&xml, None).unwrap();
    let j = &chain.joints()[1];
    assert_eq!((j.limits.lower, j.limits.upper), (0.0, 0.0));
    assert!(j.limits.is_locked());
    assert!(chain.validate(&[0.5, 0.0]).is_ok());
    let err = chain.validate(&[0.5, 0.1]).unwrap_err();
    assert!(err.to_string().contains("locked"), "{err}");
    // Only one bound given: the other is 0.
    let xml = two_joint("").replace(r#"lower="-2" upper="2""#, r#"upper="2""#);
    let chain = SerialChain::from_urdf_str(&xml, None).unwrap();
    assert_eq!(chain.joints()[1].limits.lower, 0.0);
    // Reversed bounds are still refused, with the joint named.
    let xml = two_joint("").replace(r#"lower="-2" upper="2""#, r#"lower="2" upper="-2""#);
    let err = SerialChain::from_urdf_str(&xml, None).unwrap_err();
    assert!(err.to_string().contains("joint \"j2\""), "{err}");
}

fn mimic_arm(multiplier: f64, offset: f64, follower_limits: &str) -> String {
    format!(
        r#"<robot name="gripper">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="lead" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <joint name="follow" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit {follower_limits}/>
    <mimic joint="lead" multiplier="{multiplier}" offset="{offset}"/></joint>
  <joint name="free" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2"/></joint>
</robot>"#
    )
}

#[test]
fn mimic_joints_are_coupled_not_extra_degrees_of_freedom() {
    let chain = SerialChain::from_urdf_str(&mimic_arm(-0.5, 0.25, r#"lower="-3" upper="3""#), None)
        .unwrap();
    assert_eq!(chain.dof(), 2);
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["lead", "free"]);
    let m = &chain.mimic_joints()[0];
    assert_eq!(
        (m.name.as_str(), m.index, m.multiplier, m.offset),
        ("follow", 0, -0.5, 0.25)
    );
    // FK against the planar formula.
    for &(q1, s) in &[(0.3, 0.1), (-0.9, 0.0), (1.0, 0.2)] {
        let q2 = -0.5 * q1 + 0.25;
        let p = chain.fk(&[q1, s]).unwrap();
        let x = 0.4 * q1.cos() + (0.3 + s) * (q1 + q2).cos();
        let y = 0.4 * q1.sin() + (0.3 + s) * (q1 + q2).sin();
        assert!((p.coords - Vector3::new(x, y, 0.0)).norm() < 1e-14);
    }
    // The Jacobian is the derivative through the coupling.
    let q = [0.37, 0.05];
    let j = chain.jacobian(&q).unwrap();
    let h = 1e-6;
    for k in 0..2 {
        let (mut a, mut b) = (q, q);
        a[k] += h;
        b[k] -= h;
        let d = (chain.fk(&a).unwrap() - chain.fk(&b).unwrap()) / (2.0 * h);
        for r in 0..3 {
            assert!((j[(r, k)] - d[r]).abs() < 1e-8, "column {k} row {r}");
        }
    }
    // Numeric IK respects the coupling: the answer reproduces the target.
    let target = chain.fk(&[0.6, 0.15]).unwrap();
    let sol = chain.ik_nearest(&rprkin_kin::IkTarget::Position(target), &[0.0, 0.0]);
    assert!(sol.is_ok(), "{sol:?}");
}

#[test]
fn a_mimic_joints_limits_narrow_its_leaders_range() {
    // follow = 2·lead must stay in [-1, 1], so lead ∈ [-0.5, 0.5] (inside its own [-1, 1]).
    let chain =
        SerialChain::from_urdf_str(&mimic_arm(2.0, 0.0, r#"lower="-1" upper="1""#), None).unwrap();
    let l = chain.joints()[0].limits;
    assert_eq!((l.lower, l.upper), (-0.5, 0.5));
    assert!(chain.validate(&[0.6, 0.0]).is_err());
    // No value of the leader keeps the follower inside its limits: refused, naming it.
    let err = SerialChain::from_urdf_str(&mimic_arm(1.0, 5.0, r#"lower="-1" upper="1""#), None)
        .unwrap_err();
    assert!(err.to_string().contains("mimic joint \"follow\""), "{err}");
}

#[test]
fn mimic_cycles_are_refused_and_an_outside_leader_leaves_the_joint_free() {
    let xml = mimic_arm(1.0, 0.0, r#"lower="-1" upper="1""#).replace(
        r#"<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>"#,
        r#"<axis xyz="0 0 1"/><limit lower="-1" upper="1"/><mimic joint="follow"/></joint>"#,
    );
    let err = SerialChain::from_urdf_str(&xml, None).unwrap_err();
    assert!(err.to_string().contains("cycle"), "{err}");
    let xml = mimic_arm(1.0, 0.0, r#"lower="-1" upper="1""#)
        .replace(r#"<mimic joint="lead""#, r#"<mimic joint="elsewhere""#);
    let chain = SerialChain::from_urdf_str(&xml, None).unwrap();
    assert_eq!(chain.dof(), 3);
    assert!(chain.mimic_joints().is_empty());
}

/// A star: `n` links hanging off one base, each through a revolute joint.
fn star(n: usize) -> String {
    let mut s = String::from("<robot name=\"star\"><link name=\"base\"/>\n");
    for k in 0..n {
        s.push_str(&format!(
            "<link name=\"leaf_link_number_{k}\"/><joint name=\"j{k}\" type=\"revolute\"><parent link=\"base\"/><child link=\"leaf_link_number_{k}\"/><limit lower=\"-1\" upper=\"1\"/></joint>\n"
        ));
    }
    s + "</robot>"
}

/// A chain of `n` revolute joints, each 1 mm along x.
fn long_chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"long\"><link name=\"l0\"/>\n");
    for k in 0..n {
        s.push_str(&format!(
            "<link name=\"l{}\"/><joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{k}\"/><child link=\"l{}\"/><origin xyz=\"0.001 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\"/></joint>\n",
            k + 1,
            k + 1
        ));
    }
    s + "</robot>"
}

#[test]
fn an_unknown_tip_names_the_leaf_links_in_a_bounded_message() {
    let xml = star(20_000);
    let err = SerialChain::from_urdf_str(&xml, Some("nope")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.len() < 1000, "{} bytes", msg.len());
    assert!(msg.contains("20000 leaf links") && msg.contains("leaf_link_number_0"));
    assert!(msg.contains("and 19988 more"), "{msg}");
    let err = SerialChain::from_urdf_str(&xml, None).unwrap_err();
    assert!(err.to_string().len() < 1000);
    // A huge name is cut short in messages.
    let long = "x".repeat(10_000);
    let err = SerialChain::from_urdf_str(&two_joint(""), Some(&long)).unwrap_err();
    assert!(err.to_string().len() < 1000);
}

#[test]
fn twenty_thousand_joints_load() {
    // Loading is linear in the file (see the `urdf_load` bench for its time).
    let chain = SerialChain::from_urdf_str(&long_chain(20_000), None).unwrap();
    assert_eq!(chain.dof(), 20_000);
    let p = chain.fk(&vec![0.0; 20_000]).unwrap();
    assert!((p.x - 20.0).abs() < 1e-9);
}

#[test]
fn kinematic_numbers_are_checked_with_their_line() {
    let xml = two_joint("").replace(
        r#"<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-2""#,
        r#"<origin xyz="0 0 zero"/><axis xyz="0 1 0"/><limit lower="-2""#,
    );
    let err = SerialChain::from_urdf_str(&xml, None).unwrap_err();
    assert!(
        matches!(err, KinError::Urdf { line: Some(_), .. }),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("xyz=\"0 0 zero\" must be 3 numbers"),
        "{err}"
    );
    for bad in [
        "<robot name='r'><link name='a'>",
        "<robot><link/></robot>",
        "",
        "<notrobot/>",
    ] {
        assert!(SerialChain::from_urdf_str(bad, None).is_err(), "{bad}");
    }
}
