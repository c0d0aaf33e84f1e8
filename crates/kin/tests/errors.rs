//! One test per error variant: what it says, exactly.

use nalgebra::Point3;
use rprkin_kin::{
    Arm4, DhConvention, IkTarget, Kinematics, NumericIkOptions, Rpr, RprDimensions, SerialChain,
};

#[test]
fn joint_count() {
    let e = Rpr::default().fk(&[0.0, 1.0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint vector has 2 values, expected 3 (one per joint)"
    );
}

#[test]
fn non_finite() {
    let e = Arm4::default().fk(&[0.0, f64::NAN, 0.0, 0.0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint \"t2\" (index 1) = NaN is not a finite number"
    );
}

#[test]
fn joint_limit() {
    let e = Rpr::default().fk(&[0.0, 1.0, 1.7]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint \"theta_b\" (index 2) = 1.700 rad outside [-1.571, 1.571] rad"
    );
    let e = Rpr::default().fk(&[0.0, 2.6, 0.0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint \"s_a\" (index 1) = 2.600 m outside [0.000, 2.500] m"
    );
}

#[test]
fn non_finite_target() {
    let e = Rpr::default()
        .ik_all(&Point3::new(0.0, f64::INFINITY, 1.0))
        .unwrap_err();
    assert_eq!(e.to_string(), "target y = inf is not a finite number");
}

#[test]
fn unreachable() {
    let e = Rpr::default()
        .ik(&Point3::new(1.0, 0.0, 0.5), &[0.0; 3])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "target (1.000, 0.000, 0.500) m is unreachable: 0.500000 m outside the workspace (C can only reach heights z in [1.000, 2.000] m (l1 ± l2))"
    );
    let e = Arm4::default()
        .ik(&Point3::new(1.0, 0.0, 0.15), 0.0, &[0.0, 0.5, 0.0, 0.0])
        .unwrap_err();
    assert!(
        e.to_string().starts_with(
            "target (1.000, 0.000, 0.150) m is unreachable: 0.487900 m outside the workspace"
        ),
        "{e}"
    );
}

#[test]
fn unreachable_in_limits() {
    let e = Rpr::default()
        .ik(&Point3::new(3.5, 0.0, 1.5), &[0.0; 3])
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "target (3.500, 0.000, 1.500) m has no solution inside the joint limits: the nearest branch needs joint \"s_a\" (index 1) = 3.000 m, outside [0.000, 2.500] m"
    );
}

#[test]
fn not_converged() {
    let chain = SerialChain::from_urdf_str(&Rpr::default().to_urdf(), None).unwrap();
    let opts = NumericIkOptions {
        max_attempts: 2,
        max_iterations: 5,
        ..Default::default()
    };
    let e = chain
        .ik(&IkTarget::Position(Point3::new(0.0, 0.0, 5.0)), None, &opts)
        .unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("numeric IK did not converge after "), "{s}");
    assert!(
        s.contains("in 2 attempts: best position error 3.000e0 m (tolerance 1.0e-9 m)"),
        "{s}"
    );
}

#[test]
fn invalid_parameter() {
    let e = Rpr::new(RprDimensions {
        s_max: 0.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "parameter \"s_max\" = 0 is invalid: a length must be a finite number > 0 m"
    );
}

#[test]
fn urdf() {
    let e = SerialChain::from_urdf_str("<robot name=\"r\">\n<link name=\"a\"></robot>", None)
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("URDF <string> line 2: malformed XML: "),
        "{e}"
    );
}

#[test]
fn unsupported_joint() {
    let xml = r#"<robot name="r"><link name="a"/><link name="b"/><joint name="hip" type="spherical"><parent link="a"/><child link="b"/></joint></robot>"#;
    let e = SerialChain::from_urdf_str(xml, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint \"hip\" has type spherical, which a serial chain does not support (supported: revolute, continuous, prismatic, fixed)"
    );
}

#[test]
fn dh() {
    let e = SerialChain::from_dh(&[], DhConvention::Standard).unwrap_err();
    assert_eq!(e.to_string(), "DH row 0: the table has no rows");
}
