//! Jacobians of every link frame: against central finite differences of the
//! link frames themselves, and at the tool against each arm's own Jacobian.

mod common;

use common::*;
use nalgebra::{Isometry3, Matrix6xX, Vector3};
use proptest::prelude::*;
use rprkin_kin::{Arm4, Kinematics, Reference, Rpr, SerialChain, frame_jacobian, jacobian_in};

/// Central differences of frame `k`'s origin and orientation: the
/// world-aligned velocity of its origin and its angular velocity.
fn finite_difference(arm: &dyn Kinematics, q: &[f64], k: usize) -> Matrix6xX<f64> {
    let h = 1e-6;
    let mut j = Matrix6xX::zeros(arm.dof());
    for c in 0..arm.dof() {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[c] += h;
        b[c] -= h;
        let (fa, fb): (Isometry3<f64>, Isometry3<f64>) = (
            arm.fk_frames_unchecked(&a)[k],
            arm.fk_frames_unchecked(&b)[k],
        );
        let v = (fa.translation.vector - fb.translation.vector) / (2.0 * h);
        let w: Vector3<f64> = (fa.rotation * fb.rotation.inverse()).scaled_axis() / (2.0 * h);
        j.column_mut(c)
            .copy_from_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
    }
    j
}

/// A chain with a fixed joint, a mimic joint and a prismatic joint.
fn coupled_chain() -> SerialChain {
    let xml = r#"<robot name="coupled">
  <link name="base"/><link name="a"/><link name="flange"/><link name="b"/><link name="c"/>
  <joint name="lead" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <joint name="bolt" type="fixed"><parent link="a"/><child link="flange"/>
    <origin xyz="0.1 0 0.05" rpy="0 0.3 0"/></joint>
  <joint name="follow" type="revolute"><parent link="flange"/><child link="b"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3"/>
    <mimic joint="lead" multiplier="-0.5" offset="0.25"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0"/><axis xyz="0.6 0 0.8"/><limit lower="0" upper="0.2"/></joint>
</robot>"#;
    SerialChain::from_urdf_str(xml, None).expect("the coupled chain loads")
}

fn check_every_frame(arm: &dyn Kinematics, q: &[f64]) -> Result<(), TestCaseError> {
    for k in 0..arm.link_names().len() {
        let j = frame_jacobian(arm, q, k, Reference::LocalWorldAligned).expect("in-limit q");
        let fd = finite_difference(arm, q, k);
        let d = (&j - &fd).amax();
        prop_assert!(d < FINITE_DIFF, "{} frame {k}: {d:e}\n{j}{fd}", arm.name());
    }
    // At the tool (the last frame: no tool offset here) it is the arm's own Jacobian.
    let last = arm.link_names().len() - 1;
    for r in [
        Reference::LocalWorldAligned,
        Reference::World,
        Reference::Local,
    ] {
        let frame = frame_jacobian(arm, q, last, r).expect("in-limit q");
        let d = (frame - jacobian_in(arm, q, r).expect("in-limit q")).amax();
        prop_assert!(d < CHAIN_AGREEMENT, "{} tool, {r}: {d:e}", arm.name());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..config() })]

    #[test]
    fn rpr_frames(q in in_limits(&Rpr::default())) {
        check_every_frame(&Rpr::default(), &q)?;
    }

    #[test]
    fn arm4_frames(q in in_limits(&Arm4::default())) {
        check_every_frame(&Arm4::default(), &q)?;
    }

    #[test]
    fn iiwa_frames(q in in_limits(&iiwa())) {
        check_every_frame(&iiwa(), &q)?;
    }

    #[test]
    fn frames_through_fixed_mimic_and_prismatic_joints(q in in_limits(&coupled_chain())) {
        check_every_frame(&coupled_chain(), &q)?;
    }
}

#[test]
fn a_frame_before_a_joint_does_not_move_with_it() {
    let arm = Arm4::default();
    let j = frame_jacobian(&arm, &[0.2, 0.3, 0.4, 0.5], 2, Reference::LocalWorldAligned).unwrap();
    // link2 moves with t1 and t2 only.
    assert!(j.column(0).amax() > 0.0 && j.column(1).amax() > 0.0);
    assert_eq!(j.column(2).amax(), 0.0);
    assert_eq!(j.column(3).amax(), 0.0);
    // The base frame never moves.
    let base = frame_jacobian(&arm, &[0.2, 0.3, 0.4, 0.5], 0, Reference::World).unwrap();
    assert_eq!(base.amax(), 0.0);
}

#[test]
fn a_frame_past_the_last_and_a_bad_q_are_errors() {
    let arm = Rpr::default();
    let e = frame_jacobian(&arm, &[0.0, 1.0, 0.0], 5, Reference::Local).unwrap_err();
    assert!(e.to_string().contains("indices 0 to 4"), "{e}");
    let e = frame_jacobian(&arm, &[0.0, 1.0, 9.0], 1, Reference::Local).unwrap_err();
    assert!(e.to_string().contains("theta_b"), "{e}");
}
