//! Numeric IK on the 7-joint iiwa: success rate over random reachable targets.

mod common;

use common::*;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rprkin_kin::{IkTarget, KinError, Kinematics, NumericIkOptions};

/// Targets per run, and the success rate the issue asks for.
const TARGETS: usize = 1000;
const REQUIRED_SUCCESS: f64 = 0.995;
/// Tolerance the rate is measured at (m and rad).
const TOLERANCE: f64 = 1e-6;

fn random_q(rng: &mut SmallRng, arm: &impl Kinematics) -> Vec<f64> {
    arm.joints()
        .iter()
        .map(|j| rng.random_range(j.limits.lower..=j.limits.upper))
        .collect()
}

#[test]
fn iiwa_full_pose_success_rate_from_random_starts() {
    let arm = iiwa();
    let mut rng = SmallRng::seed_from_u64(20261212);
    let opts = NumericIkOptions {
        position_tolerance: TOLERANCE,
        orientation_tolerance: TOLERANCE,
        ..NumericIkOptions::default()
    };
    let mut ok = 0;
    let mut attempts = Vec::new();
    for k in 0..TARGETS {
        let goal = arm.fk_pose(&random_q(&mut rng, &arm)).unwrap();
        let start = random_q(&mut rng, &arm);
        let opts = NumericIkOptions {
            rng_seed: k as u64,
            ..opts
        };
        match arm.ik(&IkTarget::Pose(goal), Some(&start), &opts) {
            Ok(sol) => {
                arm.validate(&sol.q).expect("answers lie inside the limits");
                let got = arm.fk_pose(&sol.q).unwrap();
                let pe = (got.translation.vector - goal.translation.vector).norm();
                let oe = (got.rotation * goal.rotation.inverse()).angle();
                assert!(
                    pe <= opts.position_tolerance * 1.0001
                        && oe <= opts.orientation_tolerance * 1.0001,
                    "reported success with errors {pe:e} m, {oe:e} rad"
                );
                if pe <= TOLERANCE && oe <= TOLERANCE {
                    ok += 1;
                }
                attempts.push(sol.attempts);
            }
            Err(KinError::NotConverged {
                best_q,
                position_error,
                orientation_error,
                ..
            }) => {
                eprintln!("not converged: best {position_error:e} m, {orientation_error:e} rad");
                arm.validate(&best_q)
                    .expect("the best iterate lies inside the limits");
            }
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    let rate = ok as f64 / TARGETS as f64;
    attempts.sort_unstable();
    eprintln!(
        "iiwa numeric IK: {ok}/{TARGETS} converged; attempts median {}, max {}",
        attempts[attempts.len() / 2],
        attempts.last().unwrap()
    );
    assert!(
        rate >= REQUIRED_SUCCESS,
        "success rate {rate} below {REQUIRED_SUCCESS}"
    );
}

#[test]
fn position_only_targets_converge_and_unreachable_ones_report_the_best() {
    let arm = iiwa();
    let goal = nalgebra::Point3::new(0.4, -0.2, 0.7);
    let sol = arm
        .ik(
            &IkTarget::Position(goal),
            None,
            &NumericIkOptions::default(),
        )
        .unwrap();
    assert!((arm.fk(&sol.q).unwrap() - goal).norm() <= 1e-9);
    assert_eq!(sol.orientation_error, 0.0);

    let far = nalgebra::Point3::new(3.0, 0.0, 0.5);
    let opts = NumericIkOptions {
        max_attempts: 3,
        ..Default::default()
    };
    match arm.ik(&IkTarget::Position(far), None, &opts).unwrap_err() {
        KinError::NotConverged {
            best_q,
            position_error,
            attempts,
            ..
        } => {
            arm.validate(&best_q).unwrap();
            // The arm reaches at most 1.306 m from the shoulder at 0.36 m height.
            assert!(
                position_error > 3.0f64.hypot(0.14) - 1.0 - 1e-6,
                "{position_error}"
            );
            assert_eq!(attempts, 3);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn bad_seeds_targets_and_options_are_errors() {
    let arm = iiwa();
    let goal = IkTarget::Position(nalgebra::Point3::new(0.4, 0.0, 0.6));
    let opts = NumericIkOptions::default();
    assert!(matches!(
        arm.ik(&goal, Some(&[0.0; 6]), &opts),
        Err(KinError::JointCount {
            expected: 7,
            actual: 6
        })
    ));
    assert!(matches!(
        arm.ik(&goal, Some(&[0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &opts),
        Err(KinError::JointLimit { index: 1, .. })
    ));
    let nan = IkTarget::Position(nalgebra::Point3::new(f64::NAN, 0.0, 0.6));
    assert!(matches!(
        arm.ik(&nan, None, &opts),
        Err(KinError::NonFiniteTarget { .. })
    ));
    let bad = NumericIkOptions {
        position_tolerance: -1.0,
        ..opts
    };
    assert!(matches!(
        arm.ik(&goal, None, &bad),
        Err(KinError::InvalidParameter { .. })
    ));
}

#[test]
fn weights_free_the_rows_they_zero_orientation_only_and_a_free_yaw() {
    let arm = iiwa();
    let mut rng = SmallRng::seed_from_u64(7);
    for k in 0..50 {
        let goal = arm.fk_pose(&random_q(&mut rng, &arm)).unwrap();
        let start = random_q(&mut rng, &arm);
        // Orientation alone: the rotation is met, the position is free.
        let opts = NumericIkOptions {
            weights: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            rng_seed: k,
            ..NumericIkOptions::default()
        };
        let sol = arm.ik(&IkTarget::Pose(goal), Some(&start), &opts).unwrap();
        let got = arm.fk_pose(&sol.q).unwrap();
        assert!((got.rotation * goal.rotation.inverse()).angle() <= 1e-9);
        assert_eq!(sol.position_error, 0.0);
        // Position and tilt, the yaw about the world z free (rtb's mask [1, 1, 1, 1, 1, 0]).
        let opts = NumericIkOptions {
            weights: [1.0, 1.0, 1.0, 1.0, 1.0, 0.0],
            ..opts
        };
        let sol = arm.ik(&IkTarget::Pose(goal), Some(&start), &opts).unwrap();
        let got = arm.fk_pose(&sol.q).unwrap();
        assert!((got.translation.vector - goal.translation.vector).norm() <= 1e-9);
        let er = (goal.rotation * got.rotation.inverse()).scaled_axis();
        assert!(er.x.hypot(er.y) <= 1e-9, "tilt error {er:?}");
    }
    for bad in [
        [0.0; 6],
        [1.0, 1.0, 1.0, -1.0, 1.0, 1.0],
        [f64::NAN, 1.0, 1.0, 1.0, 1.0, 1.0],
    ] {
        let opts = NumericIkOptions {
            weights: bad,
            ..NumericIkOptions::default()
        };
        let goal = arm.fk_pose(&arm.mid_configuration()).unwrap();
        assert!(matches!(
            arm.ik(&IkTarget::Pose(goal), None, &opts),
            Err(KinError::InvalidParameter { .. })
        ));
    }
}

/// Every joint at least `m` inside its limits.
fn inside_by(arm: &impl Kinematics, q: &[f64], m: f64) -> bool {
    q.iter()
        .zip(arm.joints())
        .all(|(v, j)| *v >= j.limits.lower + m - 1e-15 && *v <= j.limits.upper - m + 1e-15)
}

#[test]
fn limit_margins_keep_every_answer_off_the_limits() {
    let arm = iiwa();
    let m = 0.15;
    let mut rng = SmallRng::seed_from_u64(11);
    let opts = NumericIkOptions {
        angular_margin: m,
        ..NumericIkOptions::default()
    };
    let (mut ok, mut near_limit) = (0, 0);
    for k in 0..200 {
        // Targets from anywhere in the limits, some of them reachable only near a limit.
        let q0 = random_q(&mut rng, &arm);
        near_limit += usize::from(!inside_by(&arm, &q0, m));
        let goal = arm.fk_pose(&q0).unwrap();
        // Seeds anywhere in the limits too, margins included: moved inside first.
        let seed = random_q(&mut rng, &arm);
        let o = NumericIkOptions {
            rng_seed: k,
            ..opts
        };
        match arm.ik(&IkTarget::Pose(goal), Some(&seed), &o) {
            Ok(sol) => {
                assert!(inside_by(&arm, &sol.q, m), "{:?}", sol.q);
                let got = arm.fk_pose(&sol.q).unwrap();
                assert!((got.translation.vector - goal.translation.vector).norm() <= 1e-9);
                ok += 1;
            }
            Err(KinError::NotConverged { best_q, .. }) => {
                assert!(inside_by(&arm, &best_q, m), "{best_q:?}");
            }
            Err(e) => panic!("{e}"),
        }
    }
    assert!(near_limit > 20, "{near_limit} targets near a limit");
    assert!(ok >= 150, "{ok}/200 solved with a {m} rad margin");
    // A margin as wide as half a joint's range is refused, naming the joint.
    let wide = NumericIkOptions {
        angular_margin: 3.0,
        ..NumericIkOptions::default()
    };
    let goal = arm.fk_pose(&arm.mid_configuration()).unwrap();
    let e = arm.ik(&IkTarget::Pose(goal), None, &wide).unwrap_err();
    assert!(
        matches!(&e, KinError::InvalidParameter { name, .. } if name == "angular_margin")
            && e.to_string().contains("joint \"iiwa_joint_"),
        "{e}"
    );
    let negative = NumericIkOptions {
        linear_margin: -0.1,
        ..NumericIkOptions::default()
    };
    assert!(arm.ik(&IkTarget::Pose(goal), None, &negative).is_err());
}
