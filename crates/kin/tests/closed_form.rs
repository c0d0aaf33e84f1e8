//! The two closed-form arms: FK against independent formulas and the generic
//! chain, IK round trips over random in-limit configurations, edge cases.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::*;
use nalgebra::Point3;
use proptest::prelude::*;
use rprkin_kin::{Arm4, JointKind, JointLimits, KinError, Kinematics, Rpr, SerialChain};

/// The RPR formula of docs/conventions.md, written out independently of the crate.
fn rpr_formula(q: &[f64]) -> [f64; 3] {
    let (l1, l2) = (1.5, 0.5);
    let reach = q[1] + l2 * q[2].cos();
    [q[0].cos() * reach, q[0].sin() * reach, l1 - l2 * q[2].sin()]
}

/// The four-joint formula of docs/conventions.md, written out independently of the crate.
fn arm4_formula(q: &[f64]) -> [f64; 3] {
    let (d1, l1, l2, l3, l4) = (0.15, 0.05, 0.20, 0.30, 0.0621);
    let r = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos() + l4 * (q[1] + q[2] + q[3]).cos();
    [
        q[0].cos() * r - l1,
        q[0].sin() * r,
        d1 + l2 * q[1].sin() + l3 * (q[1] + q[2]).sin() + l4 * (q[1] + q[2] + q[3]).sin(),
    ]
}

fn close3(p: &Point3<f64>, f: [f64; 3], tol: f64) -> bool {
    (p.x - f[0]).abs() <= tol && (p.y - f[1]).abs() <= tol && (p.z - f[2]).abs() <= tol
}

fn same_angle(a: f64, b: f64) -> f64 {
    rprkin_kin::wrap_to_pi(a - b).abs()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn rpr_ik_all_reproduces_target_and_contains_q(q in in_limits(&Rpr::default())) {
        let arm = Rpr::default();
        let c = arm.fk(&q).unwrap();
        prop_assert!(close3(&c, rpr_formula(&q), 1e-14));
        let all = arm.ik_all(&c).unwrap();
        prop_assert!(!all.is_empty());
        for s in &all.solutions {
            arm.validate(s).unwrap();
            prop_assert!((arm.tool_point(s) - c).norm() <= ROUND_TRIP_M, "{s:?} misses {c}");
        }
        prop_assert!(all.solutions.iter().any(|s| {
            same_angle(s[0], q[0]) <= JOINT_MATCH && (s[1] - q[1]).abs() <= JOINT_MATCH && (s[2] - q[2]).abs() <= JOINT_MATCH
        }), "{q:?} not among {:?}", all.solutions);
    }

    #[test]
    fn arm4_ik_all_reproduces_target_and_contains_q(q in in_limits(&Arm4::default())) {
        let arm = Arm4::default();
        let p = arm.fk(&q).unwrap();
        prop_assert!(close3(&p, arm4_formula(&q), 1e-14));
        let phi = q[1] + q[2] + q[3];
        let all = arm.ik_all(&p, phi).unwrap();
        for s in &all.solutions {
            arm.validate(s).unwrap();
            prop_assert!((arm.tool_point(s) - p).norm() <= ROUND_TRIP_M);
            prop_assert!(same_angle(Arm4::pitch(s), phi) <= 1e-9);
        }
        prop_assert!(all.solutions.iter().any(|s| s.iter().zip(&q).all(|(a, b)| same_angle(*a, *b) <= JOINT_MATCH)),
            "{q:?} not among {:?}", all.solutions);
    }

    #[test]
    fn rpr_closed_form_equals_generic_chain(q in in_limits(&Rpr::default())) {
        let arm = Rpr::default();
        let chain = SerialChain::from_urdf_str(&arm.to_urdf(), None).unwrap();
        prop_assert!(pose_diff(&arm.fk_pose(&q).unwrap(), &chain.fk_pose(&q).unwrap()) <= CHAIN_AGREEMENT);
        for (a, b) in arm.fk_frames(&q).unwrap().iter().zip(&chain.fk_frames(&q).unwrap()) {
            prop_assert!(pose_diff(a, b) <= CHAIN_AGREEMENT);
        }
        prop_assert!((arm.jacobian(&q).unwrap() - chain.jacobian(&q).unwrap()).amax() <= CHAIN_AGREEMENT);
    }

    #[test]
    fn arm4_closed_form_equals_generic_chain(q in in_limits(&Arm4::default())) {
        let arm = Arm4::default();
        let chain = SerialChain::from_urdf_str(&arm.to_urdf(), None).unwrap();
        prop_assert!(pose_diff(&arm.fk_pose(&q).unwrap(), &chain.fk_pose(&q).unwrap()) <= CHAIN_AGREEMENT);
        for (a, b) in arm.fk_frames(&q).unwrap().iter().zip(&chain.fk_frames(&q).unwrap()) {
            prop_assert!(pose_diff(a, b) <= CHAIN_AGREEMENT);
        }
        prop_assert!((arm.jacobian(&q).unwrap() - chain.jacobian(&q).unwrap()).amax() <= CHAIN_AGREEMENT);
    }

    #[test]
    fn closed_form_jacobians_match_finite_differences(q3 in in_limits(&Rpr::default()), q4 in in_limits(&Arm4::default())) {
        let rpr = Rpr::default();
        prop_assert!((rpr.jacobian(&q3).unwrap() - numeric_jacobian(&rpr, &q3)).amax() <= FINITE_DIFF);
        let arm4 = Arm4::default();
        prop_assert!((arm4.jacobian(&q4).unwrap() - numeric_jacobian(&arm4, &q4)).amax() <= FINITE_DIFF);
    }

    /// The batch works on rows eight at a time, the rest one by one: each
    /// row's point is the one-call point to the bit, whatever the row count.
    #[test]
    fn arm4_batch_fk_is_row_by_row_fk(rows in proptest::collection::vec(in_limits(&Arm4::default()), 0..40)) {
        let arm = Arm4::default();
        assert_batch_is_row_by_row(&arm, &rows, |q| arm.tool_point(&[q[0], q[1], q[2], q[3]]));
    }

    /// The same for the RPR arm's batch, also eight rows at a time.
    #[test]
    fn rpr_batch_fk_is_row_by_row_fk(rows in proptest::collection::vec(in_limits(&Rpr::default()), 0..40)) {
        let arm = Rpr::default();
        assert_batch_is_row_by_row(&arm, &rows, |q| arm.tool_point(&[q[0], q[1], q[2]]));
    }

    /// `jacobian_into` (the batch path: one pass for both) gives
    /// `jacobian_unchecked`'s matrix and `fk_pose_unchecked`'s pose to the
    /// bit, and the pose's position is `tool_point`'s.
    #[test]
    fn jacobian_into_and_pose_keep_the_one_call_bits(q3 in in_limits(&Rpr::default()), q4 in in_limits(&Arm4::default())) {
        let (rpr, arm4) = (Rpr::default(), Arm4::default());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let cases: [(&dyn Kinematics, &[f64], Point3<f64>); 2] = [
            (&rpr, &q3, rpr.tool_point(&[q3[0], q3[1], q3[2]])),
            (&arm4, &q4, arm4.tool_point(&[q4[0], q4[1], q4[2], q4[3]])),
        ];
        for (arm, q, point) in cases {
            let mut j = nalgebra::Matrix6xX::zeros(arm.dof());
            let pose = arm.jacobian_into(q, &mut j);
            prop_assert_eq!(bits(j.as_slice()), bits(arm.jacobian_unchecked(q).as_slice()));
            let alone = arm.fk_pose_unchecked(q).to_homogeneous();
            prop_assert_eq!(bits(pose.to_homogeneous().as_slice()), bits(alone.as_slice()));
            prop_assert_eq!(bits(pose.translation.vector.as_slice()), bits(point.coords.as_slice()));
        }
    }

    #[test]
    fn tool_frame_is_last_link_frame(q in in_limits(&Arm4::default())) {
        let arm = Arm4::default();
        let frames = arm.fk_frames(&q).unwrap();
        prop_assert!(pose_diff(frames.last().unwrap(), &arm.fk_pose(&q).unwrap()) <= CHAIN_AGREEMENT);
    }
}

/// Name, kind and limits of each joint (URDF has no place for the display labels).
fn kinematic_joints(arm: &impl Kinematics) -> Vec<(String, JointKind, JointLimits)> {
    arm.joints()
        .iter()
        .map(|j| (j.name.clone(), j.kind, j.limits))
        .collect()
}

#[test]
fn urdf_round_trip_keeps_joints_and_limits() {
    let rpr = Rpr::default();
    let chain = SerialChain::from_urdf_str(&rpr.to_urdf(), None).unwrap();
    assert_eq!(kinematic_joints(&chain), kinematic_joints(&rpr));
    assert_eq!(chain.link_names(), rpr.link_names());
    assert_eq!(chain.link_visuals(), rpr.link_visuals());
    let arm4 = Arm4::default();
    let chain = SerialChain::from_urdf_str(&arm4.to_urdf(), None).unwrap();
    assert_eq!(kinematic_joints(&chain), kinematic_joints(&arm4));
    assert_eq!(chain.link_names(), arm4.link_names());
    assert_eq!(chain.link_visuals(), arm4.link_visuals());
}

#[test]
fn rpr_theta_b_sign_tilts_down() {
    let c = Rpr::default().tool_point(&[0.0, 1.0, 0.3]);
    assert!(c.z < 1.5, "positive theta_b must lower C, got z = {}", c.z);
}

#[test]
fn arm4_positive_pitch_raises_the_link() {
    let arm = Arm4::default();
    let up = arm.tool_point(&[0.0, 0.2, 0.0, 0.0]);
    let flat = arm.tool_point(&[0.0, 0.0, 0.0, 0.0]);
    assert!(up.z > flat.z);
    assert!((flat.x - (0.2 + 0.3 + 0.0621 - 0.05)).abs() < 1e-15);
}

#[test]
fn rpr_on_the_axis_reports_a_free_theta_a_and_keeps_the_current_one() {
    let arm = Rpr::default();
    // On the axis, C can only sit there with the link hanging straight down: θB = π/2, S_A = 0.
    let target = Point3::new(0.0, 0.0, 1.0);
    let all = arm.ik_all(&target).unwrap();
    assert_eq!(all.free_joint, Some(0));
    assert!(!all.is_empty());
    let sol = arm.ik(&target, &[0.7, 0.5, 0.0]).unwrap();
    assert_eq!(sol.free_joint, Some(0));
    assert_eq!(sol.q[0], 0.7);
    assert!((sol.q[1]).abs() < 1e-12 && (sol.q[2] - FRAC_PI_2).abs() < 1e-12);
    assert!((arm.tool_point(&sol.q) - target).norm() < ROUND_TRIP_M);
    // Off the axis but inside the column height band, nothing reaches it.
    assert!(arm.ik(&Point3::new(0.0, 0.0, 1.5), &[0.0; 3]).is_err());
}

#[test]
fn rpr_theta_a_at_pi_gives_both_representations() {
    let arm = Rpr::default();
    let c = arm.tool_point(&[PI, 1.0, 0.2]);
    let all = arm.ik_all(&c).unwrap();
    let thetas: Vec<f64> = all.solutions.iter().map(|s| s[0]).collect();
    assert!(thetas.iter().any(|&t| (t - PI).abs() < 1e-9), "{thetas:?}");
    assert!(thetas.iter().any(|&t| (t + PI).abs() < 1e-9), "{thetas:?}");
}

#[test]
fn rpr_no_division_at_theta_a_half_pi() {
    let arm = Rpr::default();
    for t in [FRAC_PI_2, -FRAC_PI_2] {
        let q = [t, 1.3, -0.4];
        let c = arm.tool_point(&q);
        let sol = arm.ik(&c, &[t, 1.0, 0.0]).unwrap();
        assert!(sol.q.iter().all(|v| v.is_finite()));
        assert!((sol.q[1] - 1.3).abs() < 1e-12 && (sol.q[2] + 0.4).abs() < 1e-12);
    }
}

#[test]
fn rpr_workspace_boundary_on_and_just_outside() {
    let arm = Rpr::default();
    // Top of the band: z = l1 + l2 (θB = -π/2), and at full slider extension.
    for q in [
        [0.3, 1.0, -FRAC_PI_2],
        [0.3, 2.5, 0.0],
        [0.3, 0.0, FRAC_PI_2],
        [-PI, 2.5, FRAC_PI_2],
    ] {
        let c = arm.tool_point(&q);
        let sol = arm.ik(&c, &q).unwrap();
        assert!((arm.tool_point(&sol.q) - c).norm() < ROUND_TRIP_M, "{q:?}");
    }
    // Just above the band.
    let err = arm
        .ik(&Point3::new(1.0, 0.0, 2.0 + 1e-6), &[0.0; 3])
        .unwrap_err();
    match err {
        KinError::Unreachable { distance, .. } => assert!((distance - 1e-6).abs() < 1e-12),
        other => panic!("{other}"),
    }
    // Just beyond the slider's reach: r = s_max + l2 + 1 mm at the slider's height.
    let err = arm
        .ik(&Point3::new(3.001, 0.0, 1.5), &[0.0; 3])
        .unwrap_err();
    match err {
        KinError::UnreachableInLimits {
            joint,
            value,
            upper,
            distance,
            ..
        } => {
            assert_eq!(joint, "s_a");
            assert!((value - upper - 0.001).abs() < 1e-9, "{value}");
            // The branch clamped to s_max lands 1 mm short.
            assert!((distance - 0.001).abs() < 1e-9, "{distance}");
        }
        other => panic!("{other}"),
    }
}

#[test]
fn arm4_reaches_backwards_over_the_top() {
    let arm = Arm4::default();
    // t2 > 90° throws the arm back over joint 1: only the t1 + π branch reaches such points.
    let q = [0.3, 2.4, 0.2, -0.5];
    let p = arm.tool_point(&q);
    let all = arm.ik_all(&p, Arm4::pitch(&q)).unwrap();
    assert!(
        all.solutions
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)),
        "{:?}",
        all.solutions
    );
    // A point behind joint 1, whose forward branch would need t2 < 0.
    let p = Point3::new(-0.35, 0.0, 0.2);
    let sol = arm.ik(&p, 0.0, &[0.0, 1.0, 0.0, 0.0]).unwrap();
    assert!(sol.q[1] > FRAC_PI_2, "{:?}", sol.q);
    assert!((arm.tool_point(&sol.q) - p).norm() < ROUND_TRIP_M);
}

#[test]
fn arm4_unreachable_says_by_how_much() {
    let arm = Arm4::default();
    // Straight out at the height of joint 2 and pitch 0: reach is l2 + l3 + l4 from the axis.
    let reach = 0.2 + 0.3 + 0.0621;
    let p = Point3::new(reach - 0.05 + 0.01, 0.0, 0.15);
    let err = arm.ik(&p, 0.0, &[0.0, 0.5, 0.0, 0.0]).unwrap_err();
    match err {
        KinError::Unreachable { distance, .. } => {
            assert!((distance - 0.01).abs() < 1e-12, "{distance}")
        }
        other => panic!("{other}"),
    }
    // Exactly at full stretch: solvable, t2 = t3 = t4 = 0.
    let p = Point3::new(reach - 0.05, 0.0, 0.15);
    let sol = arm.ik(&p, 0.0, &[0.0, 0.5, 0.0, 0.0]).unwrap();
    assert!(sol.q.iter().all(|v| v.abs() < 1e-6), "{:?}", sol.q);
}

#[test]
fn joint_values_exactly_at_limits_are_valid_and_solved() {
    let arm = Arm4::default();
    let lim = arm.joints().iter().map(|j| j.limits).collect::<Vec<_>>();
    let q = [lim[0].upper, lim[1].lower, lim[2].upper, lim[3].lower];
    arm.validate(&q).unwrap();
    let p = arm.tool_point(&q);
    let all = arm.ik_all(&p, Arm4::pitch(&q)).unwrap();
    assert!(
        all.solutions
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < JOINT_MATCH)),
        "{:?}",
        all.solutions
    );
    // t1 = π is also t1 = -π: both are returned.
    assert!(all.solutions.iter().any(|s| (s[0] + PI).abs() < 1e-9));
}

#[test]
fn nan_and_infinity_are_errors_everywhere() {
    let rpr = Rpr::default();
    let arm4 = Arm4::default();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            rpr.fk(&[0.0, bad, 0.0]),
            Err(KinError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            arm4.jacobian(&[0.0, 0.1, bad, 0.0]),
            Err(KinError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            rpr.ik_all(&Point3::new(bad, 0.0, 1.0)),
            Err(KinError::NonFiniteTarget { what: "x", .. })
        ));
        assert!(matches!(
            arm4.ik_all(&Point3::new(0.1, 0.0, 0.2), bad),
            Err(KinError::NonFiniteTarget { what: "pitch", .. })
        ));
        assert!(matches!(
            arm4.ik_all(&Point3::new(0.1, 0.0, bad), 0.3),
            Err(KinError::NonFiniteTarget { what: "z", .. })
        ));
        assert!(matches!(
            arm4.ik_all_with_free(&Point3::new(0.1, 0.0, 0.2), 0.3, bad),
            Err(KinError::NonFiniteTarget {
                what: "free t1",
                ..
            })
        ));
        assert!(
            rpr.ik(&Point3::new(1.0, 0.0, 1.5), &[bad, 0.0, 0.0])
                .is_err()
        );
    }
}

#[test]
fn bad_dimensions_and_limits_are_rejected() {
    use rprkin_kin::{Arm4Dimensions, JointLimits, RprDimensions};
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            Rpr::new(RprDimensions {
                l2: bad,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            Arm4::new(Arm4Dimensions {
                l3: bad,
                ..Default::default()
            })
            .is_err()
        );
    }
    let l = |a, b| JointLimits { lower: a, upper: b };
    assert!(
        Rpr::default()
            .with_limits([l(1.0, 0.5), l(0.0, 1.0), l(-1.0, 1.0)])
            .is_err()
    );
    assert!(
        Rpr::default()
            .with_limits([l(-1.0, 1.0), l(0.0, f64::NAN), l(-1.0, 1.0)])
            .is_err()
    );
    assert!(
        Arm4::default()
            .with_limits([l(-4.0, 4.0), l(0.0, 1.0), l(-1.0, 1.0), l(-1.0, 1.0)])
            .is_err()
    );
}

#[test]
fn custom_limits_change_what_is_returned() {
    use rprkin_kin::JointLimits;
    let l = |a, b| JointLimits { lower: a, upper: b };
    let arm = Rpr::default()
        .with_limits([l(-PI, PI), l(0.0, 2.5), l(-0.1, 0.1)])
        .unwrap();
    let err = arm
        .ik(
            &Rpr::default().tool_point(&[0.0, 1.0, 0.5]),
            &[0.0, 1.0, 0.0],
        )
        .unwrap_err();
    assert!(
        matches!(err, KinError::UnreachableInLimits { ref joint, .. } if joint == "theta_b"),
        "{err}"
    );
}

#[test]
fn every_returned_solution_reaches_its_target() {
    // A value clamped onto a limit moves the tool on a long lever: such a
    // "solution" must not be returned.
    let arm = Rpr::default();
    for q in [
        [PI - 1e-9, 2.5, 0.0],
        [-PI + 1e-9, 2.5, 0.3],
        [PI, 2.5, -0.2],
        [PI - 3e-10, 2.4, 1.0],
    ] {
        let c = arm.fk(&q).unwrap();
        let all = arm.ik_all(&c).unwrap();
        assert!(!all.is_empty(), "{q:?}");
        for s in &all.solutions {
            let miss = (arm.tool_point(s) - c).norm();
            assert!(miss <= 1e-9 + 1e-14, "{q:?}: {s:?} misses by {miss:e} m");
        }
    }
    let arm4 = Arm4::default();
    for q in [[PI - 1e-9, 1.0, -0.5, 0.2], [PI, 0.3, 0.4, -0.6]] {
        let c = arm4.tool_point(&q);
        let all = arm4.ik_all(&c, Arm4::pitch(&q)).unwrap();
        assert!(!all.is_empty(), "{q:?}");
        for s in &all.solutions {
            assert!(
                (arm4.tool_point(s) - c).norm() <= 1e-9 + 1e-14,
                "{q:?}: {s:?}"
            );
        }
    }
}

#[test]
fn a_straight_elbow_is_one_posture_not_two() {
    let arm = Arm4::default();
    for t3 in [0.0, 1e-9, -3e-8, 4e-7] {
        let q = [0.4, 0.8, t3, -0.3];
        let c = arm.tool_point(&q);
        let all = arm.ik_all(&c, Arm4::pitch(&q)).unwrap();
        for (i, a) in all.solutions.iter().enumerate() {
            for b in &all.solutions[i + 1..] {
                let d = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(d > 1e-6, "t3 = {t3}: {a:?} and {b:?} are one posture");
            }
            assert!((arm.tool_point(a) - c).norm() <= 1e-9, "t3 = {t3}: {a:?}");
        }
    }
}

/// Angles beyond the SIMD lanes' range (1e5 rad) go to the standard library;
/// the batch still gives each row the bits of a lone `tool_point`.
#[test]
fn arm4_batch_fk_is_row_by_row_fk_beyond_the_lanes_range() {
    let far = AT_THE_LANES_END;
    let l: Vec<JointLimits> = Arm4::default().joints().iter().map(|j| j.limits).collect();
    let arm = Arm4::default()
        .with_limits([far, l[1], l[2], l[3]])
        .unwrap();
    let rows: Vec<[f64; 4]> = (0..21)
        .map(|k| [99_999.3 + 0.07 * k as f64, 1.0, -0.5, 0.2])
        .collect();
    assert!(rows.iter().any(|q| q[0] >= 1e5) && rows.iter().any(|q| q[0] < 1e5));
    assert_batch_is_row_by_row(&arm, &rows, |q| arm.tool_point(&[q[0], q[1], q[2], q[3]]));
}

/// The RPR arm's batch likewise, θB beyond the lanes' range in some rows.
#[test]
fn rpr_batch_fk_is_row_by_row_fk_beyond_the_lanes_range() {
    let far = AT_THE_LANES_END;
    let l: Vec<JointLimits> = Rpr::default().joints().iter().map(|j| j.limits).collect();
    let arm = Rpr::default().with_limits([l[0], l[1], far]).unwrap();
    // One row of each block of eight beyond the range, so that every block
    // goes row by row, and many in-range angles whose lane bits the batch
    // must keep.
    let rows: Vec<[f64; 3]> = (0..61)
        .map(|k| {
            let beyond = if k % 8 == 7 { 1.2 } else { 0.0 };
            [
                -3.0 + 0.1 * k as f64,
                1.0,
                99_999.0 + 0.013 * k as f64 + beyond,
            ]
        })
        .collect();
    assert!(rows.iter().any(|q| q[2] >= 1e5) && rows.iter().any(|q| q[2] < 1e5));
    assert_batch_is_row_by_row(&arm, &rows, |q| arm.tool_point(&[q[0], q[1], q[2]]));
}

/// Limits around 1e5 rad, where the SIMD lanes' range ends.
const AT_THE_LANES_END: JointLimits = JointLimits {
    lower: 99_999.0,
    upper: 100_001.0,
};

/// `fk_points_into` of `rows` gives each row `point`'s bits.
fn assert_batch_is_row_by_row<R: AsRef<[f64]> + std::fmt::Debug>(
    arm: &impl Kinematics,
    rows: &[R],
    point: impl Fn(&[f64]) -> Point3<f64>,
) {
    let flat: Vec<f64> = rows
        .iter()
        .flat_map(|q| q.as_ref().iter().copied())
        .collect();
    let mut out = vec![f64::NAN; 3 * rows.len()];
    arm.fk_points_into(&flat, &mut out)
        .expect("rows inside the limits");
    for (q, o) in rows.iter().zip(out.chunks_exact(3)) {
        let p = point(q.as_ref());
        assert_eq!(
            [o[0].to_bits(), o[1].to_bits(), o[2].to_bits()],
            [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()],
            "row {q:?}"
        );
    }
}

#[test]
fn rpr_batch_fk_names_the_first_bad_row() {
    let arm = Rpr::default();
    let mut flat = [0.1, 1.0, -0.5].repeat(19);
    flat[13 * 3 + 1] = 7.0;
    flat[17 * 3] = f64::NAN;
    let mut out = vec![0.0; 3 * 19];
    let (row, e) = arm.fk_points_into(&flat, &mut out).unwrap_err();
    assert_eq!(row, 13, "{e}");
    assert!(e.to_string().contains("s_a"), "{e}");
}

#[test]
fn arm4_batch_fk_names_the_first_bad_row() {
    let arm = Arm4::default();
    let mut flat = [0.1, 1.0, -0.5, 0.2].repeat(11);
    flat[9 * 4 + 2] = f64::NAN;
    flat[10 * 4 + 1] = 9.0;
    let mut out = vec![0.0; 3 * 11];
    let (row, e) = arm.fk_points_into(&flat, &mut out).unwrap_err();
    assert_eq!(row, 9, "{e}");
    assert!(e.to_string().contains("t3"), "{e}");
}
