//! Generic serial chains: URDF and DH loading, FK, Jacobian, URDF errors.

mod common;

use std::f64::consts::FRAC_PI_2;

use common::*;
use proptest::prelude::*;
use rprkin_kin::nalgebra::{Isometry3, Vector3};
use rprkin_kin::{
    DhConvention, DhParams, JointKind, JointLimits, KinError, Kinematics, SerialChain,
};

fn ur5_dh() -> SerialChain {
    let lim = JointLimits {
        lower: -std::f64::consts::TAU,
        upper: std::f64::consts::TAU,
    };
    let rows = [
        ("shoulder_pan_joint", 0.0, FRAC_PI_2, 0.089159),
        ("shoulder_lift_joint", -0.425, 0.0, 0.0),
        ("elbow_joint", -0.39225, 0.0, 0.0),
        ("wrist_1_joint", 0.0, FRAC_PI_2, 0.10915),
        ("wrist_2_joint", 0.0, -FRAC_PI_2, 0.09465),
        ("wrist_3_joint", 0.0, 0.0, 0.0823),
    ]
    .map(|(n, a, alpha, d)| DhParams::revolute(n, a, alpha, d, 0.0, lim));
    SerialChain::from_dh(&rows, DhConvention::Standard).expect("UR5 DH table")
}

fn ur5_urdf() -> SerialChain {
    SerialChain::from_urdf_file(data("ur5.urdf"), None).expect("ur5.urdf")
}

/// The UR5 tool position from the closed-form expressions in Universal Robots'
/// DH documentation (Hawkins, "Analytic inverse kinematics for the Universal
/// Robots UR-5/UR-10 arms"), written independently of the chain code.
fn ur5_closed_form_position(q: &[f64]) -> [f64; 3] {
    let (d1, a2, a3, d4, d5, d6) = (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823);
    let (s1, c1) = q[0].sin_cos();
    let (s5, c5) = q[4].sin_cos();
    let c2 = q[1].cos();
    let s2 = q[1].sin();
    let c23 = (q[1] + q[2]).cos();
    let s23 = (q[1] + q[2]).sin();
    let (s234, c234) = (q[1] + q[2] + q[3]).sin_cos();
    let r = a2 * c2 + a3 * c23 + d5 * s234;
    let x = c1 * r + d4 * s1 - d6 * (c1 * c234 * s5 - s1 * c5);
    let y = s1 * r - d4 * c1 - d6 * (s1 * c234 * s5 + c1 * c5);
    let z = d1 + a2 * s2 + a3 * s23 - d5 * c234 - d6 * s234 * s5;
    [x, y, z]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn ur5_dh_equals_urdf(q in in_limits(&ur5_dh())) {
        let (dh, urdf) = (ur5_dh(), ur5_urdf());
        prop_assert!(pose_diff(&dh.fk_pose(&q).unwrap(), &urdf.fk_pose(&q).unwrap()) <= CHAIN_AGREEMENT);
        prop_assert!((dh.jacobian(&q).unwrap() - urdf.jacobian(&q).unwrap()).amax() <= CHAIN_AGREEMENT);
        let f = ur5_closed_form_position(&q);
        let p = urdf.fk(&q).unwrap();
        prop_assert!((p.x - f[0]).abs() < 1e-12 && (p.y - f[1]).abs() < 1e-12 && (p.z - f[2]).abs() < 1e-12,
            "{p} vs {f:?}");
    }

    #[test]
    fn chain_jacobian_matches_finite_differences(q in in_limits(&iiwa())) {
        let arm = iiwa();
        prop_assert!((arm.jacobian(&q).unwrap() - numeric_jacobian(&arm, &q)).amax() <= FINITE_DIFF);
    }
}

/// A joint axis for the random chains: one of the directions the walk
/// treats specially or finds hard (±x, ±y, ±z, z tilted by 1e-8 rad, −z
/// tilted by 1e-9) or a random direction.
fn awkward_axis() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        Just([0.0, 0.0, 1.0]),
        Just([0.0, 0.0, -1.0]),
        Just([1.0, 0.0, 0.0]),
        Just([-1.0, 0.0, 0.0]),
        Just([0.0, 1.0, 0.0]),
        Just([0.0, -1.0, 0.0]),
        Just([1e-8, 0.0, 1.0]),
        Just([0.0, 1e-9, -1.0]),
        [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64].prop_filter("a usable axis", |a| norm(a) > 0.1),
    ]
}

/// Euclidean length.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Numbers as a URDF attribute: separated by spaces.
fn spaced(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
}

/// A URDF of one joint a link: kind 0 revolute, 1 continuous, 2 prismatic,
/// 3 fixed; each with its origin (xyz, rpy) and axis.
fn random_chain_urdf(joints: &[(u8, [f64; 6], [f64; 3])]) -> String {
    let mut s = String::from("<robot name=\"random\"><link name=\"l0\"/>");
    for (i, (kind, o, a)) in joints.iter().enumerate() {
        let kind = ["revolute", "continuous", "prismatic", "fixed"][usize::from(*kind)];
        s += &format!(
            "<link name=\"l{n}\"/><joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{i}\"/><child link=\"l{n}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>",
            spaced(&o[..3]),
            spaced(&o[3..]),
            spaced(a),
            n = i + 1,
        );
    }
    s + "</robot>"
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..config() })]

    /// The walk (turned frames, rotation columns) against the link frames'
    /// own product of each joint's origin and motion, and the Jacobian
    /// against finite differences, on chains with every joint kind and
    /// axes along, against and nearly along the frame's axes.
    #[test]
    fn random_chains_walk_like_their_link_frames(
        joints in prop::collection::vec(
            (0u8..4, [-0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64, -3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64], awkward_axis()),
            1..10,
        ),
        q in prop::collection::vec(-3.0..3.0f64, 10),
        base in [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64],
    ) {
        prop_assume!(joints.iter().any(|j| j.0 != 3));
        let urdf = random_chain_urdf(&joints);
        let chain = SerialChain::from_urdf_str(&urdf, None).unwrap();
        let at = |v: &[f64; 6]| Isometry3::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]));
        let chain = chain.with_offsets(at(&base), at(&[0.1, -0.2, 0.3, 0.4, 0.5, 0.6]));
        let q = &q[..chain.dof()];
        let frames = chain.fk_frames_unchecked(q);
        let want = frames.last().unwrap() * chain.tool();
        let got = chain.fk_pose_unchecked(q);
        prop_assert!(pose_diff(&got, &want) <= CHAIN_AGREEMENT, "{got} vs {want}");
        prop_assert!((got.rotation.coords.norm() - 1.0).abs() <= CHAIN_AGREEMENT);
        let j = chain.jacobian(q).unwrap();
        prop_assert!((j - numeric_jacobian(&chain, q)).amax() <= FINITE_DIFF);
    }
}

#[test]
fn iiwa_stands_straight_up_at_zero() {
    let arm = iiwa();
    assert_eq!(arm.dof(), 7);
    let t = arm.fk_pose(&[0.0; 7]).unwrap();
    let p = t.translation.vector;
    assert!(p.x.abs() < 1e-12 && p.y.abs() < 1e-12, "{p}");
    assert!((p.z - (0.36 + 0.42 + 0.40 + 0.126)).abs() < 1e-12, "{p}");
    assert_eq!(arm.fk_frames(&[0.0; 7]).unwrap().len(), 9);
}

#[test]
fn prismatic_and_continuous_joints_and_tip_choice() {
    let xml = r#"<robot name="t">
      <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="side"/>
      <joint name="slide" type="prismatic"><parent link="base"/><child link="a"/>
        <axis xyz="0 0 2"/><limit lower="0" upper="1" effort="0" velocity="0"/></joint>
      <joint name="spin" type="continuous"><parent link="a"/><child link="b"/>
        <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>
      <joint name="end" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/></joint>
      <joint name="branch" type="fixed"><parent link="a"/><child link="side"/></joint>
    </robot>"#;
    let err = SerialChain::from_urdf_str(xml, None).unwrap_err();
    assert!(err.to_string().contains("2 leaf links"), "{err}");
    let chain = SerialChain::from_urdf_str(xml, Some("c")).unwrap();
    assert_eq!(chain.dof(), 2);
    assert_eq!(chain.joints()[1].kind, JointKind::Continuous);
    assert!(chain.joints()[1].limits.upper.is_infinite());
    let p = chain.fk(&[0.25, FRAC_PI_2]).unwrap();
    assert!(
        (p.x - 0.5).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12 && (p.z - 0.25).abs() < 1e-12,
        "{p}"
    );
    // Continuous joints take any finite value.
    assert!(chain.fk(&[0.25, 100.0]).is_ok());
    // The prismatic axis was normalised: its Jacobian column is a unit vector.
    let j = chain.jacobian(&[0.1, 0.0]).unwrap();
    assert!((j[(2, 0)] - 1.0).abs() < 1e-15);
}

#[test]
fn urdf_errors_name_the_file_and_the_cause() {
    let missing = SerialChain::from_urdf_file("/no/such/arm.urdf", None).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("URDF /no/such/arm.urdf: cannot read the file"),
        "{missing}"
    );

    let malformed = "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n";
    let e = SerialChain::from_urdf_str(malformed, None).unwrap_err();
    assert!(matches!(e, KinError::Urdf { line: Some(3), .. }), "{e}");

    let no_limit = "<robot name=\"r\">\n<link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" type=\"revolute\">\n<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/></joint>\n</robot>";
    let e = SerialChain::from_urdf_str(no_limit, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "URDF <string> line 3: revolute joint \"j\" has no <limit lower=.. upper=..> element"
    );

    let unknown = r#"<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="ghost"/></joint></robot>"#;
    let e = SerialChain::from_urdf_str(unknown, None).unwrap_err();
    assert!(e.to_string().contains("unknown link \"ghost\""), "{e}");

    let floating = r#"<robot name="r"><link name="a"/><link name="b"/><joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
    let e = SerialChain::from_urdf_str(floating, None).unwrap_err();
    assert!(
        matches!(e, KinError::UnsupportedJoint { ref kind, .. } if kind == "floating"),
        "{e}"
    );

    let planar = floating.replace("floating", "planar");
    assert!(matches!(
        SerialChain::from_urdf_str(&planar, None),
        Err(KinError::UnsupportedJoint { .. })
    ));

    let e = SerialChain::from_urdf_str(&rprkin_kin::Rpr::default().to_urdf(), Some("nowhere"))
        .unwrap_err();
    assert!(
        e.to_string().contains("unknown tip link \"nowhere\""),
        "{e}"
    );

    let bad_type = r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint></robot>"#;
    let e = SerialChain::from_urdf_str(bad_type, None).unwrap_err();
    assert!(e.to_string().contains("hinge"), "{e}");
}

#[test]
fn dh_errors_name_the_row() {
    let lim = JointLimits {
        lower: -1.0,
        upper: 1.0,
    };
    assert!(matches!(
        SerialChain::from_dh(&[], DhConvention::Standard),
        Err(KinError::Dh { row: 0, .. })
    ));
    let rows = [
        DhParams::revolute("a", 0.1, 0.0, 0.0, 0.0, lim),
        DhParams::revolute("b", f64::NAN, 0.0, 0.0, 0.0, lim),
    ];
    let e = SerialChain::from_dh(&rows, DhConvention::Modified).unwrap_err();
    assert_eq!(e.to_string(), "DH row 1: a = NaN is not a finite number");
}

#[test]
fn modified_dh_matches_standard_for_the_same_arm() {
    // A planar 3R arm: standard rows (a_i, α_i) become modified rows (a_{i-1}, α_{i-1}) plus a tool offset.
    let lim = JointLimits {
        lower: -3.0,
        upper: 3.0,
    };
    let rows = |a: [f64; 3]| -> Vec<DhParams> {
        a.iter()
            .zip(["j1", "j2", "j3"])
            .map(|(a, name)| DhParams::revolute(name, *a, 0.0, 0.0, 0.0, lim))
            .collect()
    };
    let (std_rows, mod_rows) = (rows([0.3, 0.2, 0.1]), rows([0.0, 0.3, 0.2]));
    let s = SerialChain::from_dh(&std_rows, DhConvention::Standard).unwrap();
    let m = SerialChain::from_dh(&mod_rows, DhConvention::Modified).unwrap();
    let q = [0.3, -0.7, 1.1];
    // The modified chain ends at the last joint, 0.1 m short along its x axis.
    let ps = s.fk_pose(&q).unwrap();
    let pm = m.fk_pose(&q).unwrap() * nalgebra::Translation3::new(0.1, 0.0, 0.0);
    assert!(pose_diff(&ps, &pm) < 1e-12);
}
