//! Trajectories: profiles, synchronised trapezoids, Cartesian lines, validation.

use nalgebra::Point3;
use rprkin_kin::{
    Arm4, KinError, Kinematics, Profile, Rpr, Timing, Trajectory, cartesian_trajectory,
    joint_trajectory, validate_trajectory,
};

const EXACT: f64 = 1e-12;

#[test]
fn smooth_profiles_start_and_end_exactly_and_never_overshoot() {
    let arm = Rpr::default();
    let (q0, q1) = ([-1.0, 0.5, -0.3], [2.0, 2.2, 0.9]);
    for profile in [Profile::Linear, Profile::Cubic, Profile::Quintic] {
        let tr = joint_trajectory(
            &arm,
            &q0,
            &q1,
            &profile,
            Timing {
                samples: 101,
                duration: 2.0,
            },
        )
        .unwrap();
        assert_eq!(tr.len(), 101);
        assert!((tr.t[100] - 2.0).abs() < EXACT);
        assert_eq!(tr.q[0], q0.to_vec());
        assert!(
            tr.q[100]
                .iter()
                .zip(&q1)
                .all(|(a, b)| (a - b).abs() < EXACT),
            "{}",
            profile.name()
        );
        for w in tr.q.windows(2) {
            for i in 0..3 {
                assert!(
                    (w[1][i] - w[0][i]) * (q1[i] - q0[i]) >= -EXACT,
                    "{} goes backwards",
                    profile.name()
                );
            }
        }
        validate_trajectory(&arm, &tr).unwrap();
    }
    // Quintic: velocity and acceleration vanish at the ends (finite differences).
    let tr = joint_trajectory(
        &arm,
        &q0,
        &q1,
        &Profile::Quintic,
        Timing {
            samples: 10_001,
            duration: 1.0,
        },
    )
    .unwrap();
    let dt = 1e-4;
    let v0 = (tr.q[1][0] - tr.q[0][0]) / dt;
    assert!(v0.abs() < 1e-6, "{v0}");
}

#[test]
fn trapezoids_arrive_together_within_their_limits() {
    let arm = Arm4::default();
    let q0 = [0.0, 0.5, -1.0, 0.0];
    let q1 = [1.5, 1.0, 0.5, -0.2];
    let vmax = vec![1.0, 0.5, 2.0, 1.0];
    let amax = vec![2.0, 1.0, 4.0, 3.0];
    let profile = Profile::Trapezoidal {
        max_velocity: vmax.clone(),
        max_acceleration: amax.clone(),
    };
    let n = 20_001;
    let duration = 2.5;
    let tr = joint_trajectory(
        &arm,
        &q0,
        &q1,
        &profile,
        Timing {
            samples: n,
            duration,
        },
    )
    .unwrap();
    assert!(
        tr.q[n - 1]
            .iter()
            .zip(&q1)
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
    let dt = duration / (n - 1) as f64;
    for i in 0..4 {
        let mut peak_v: f64 = 0.0;
        for k in 1..n {
            peak_v = peak_v.max(((tr.q[k][i] - tr.q[k - 1][i]) / dt).abs());
        }
        assert!(
            peak_v <= vmax[i] * (1.0 + 1e-6),
            "joint {i}: {peak_v} > {}",
            vmax[i]
        );
        for k in 1..n - 1 {
            let acc = (tr.q[k + 1][i] - 2.0 * tr.q[k][i] + tr.q[k - 1][i]) / (dt * dt);
            assert!(
                acc.abs() <= amax[i] * 1.01 + 1e-6,
                "joint {i} at {k}: {acc}"
            );
        }
    }
    // Too short: the error names the joint that cannot make it.
    let e = joint_trajectory(
        &arm,
        &q0,
        &q1,
        &profile,
        Timing {
            samples: 10,
            duration: 0.5,
        },
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("joint \"t1\" needs at least 2.000 s"),
        "{e}"
    );
}

#[test]
fn cartesian_lines_stay_on_the_line_and_on_one_branch() {
    let arm = Rpr::default();
    let p0 = Point3::new(1.5, 0.0, 1.5);
    let p1 = Point3::new(0.0, 2.0, 1.2);
    let tr = cartesian_trajectory(
        &arm,
        &p0,
        &p1,
        None,
        &[0.0, 1.0, 0.0],
        &Profile::Cubic,
        Timing {
            samples: 61,
            duration: 2.0,
        },
    )
    .unwrap();
    let pts = tr.points(&arm);
    for p in &pts {
        // Distance from the line through p0 and p1.
        let d = (p - p0).cross(&(p1 - p0)).norm() / (p1 - p0).norm();
        assert!(d < 1e-9, "{p} is {d} m off the line");
    }
    assert!((pts[60] - p1).norm() < 1e-9);
    let biggest_step =
        tr.q.windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
    assert!(biggest_step < 0.1, "jumped {biggest_step}");
    validate_trajectory(&arm, &tr).unwrap();

    let arm4 = Arm4::default();
    let tr = cartesian_trajectory(
        &arm4,
        &Point3::new(0.3, 0.1, 0.25),
        &Point3::new(0.2, -0.2, 0.3),
        Some((0.0, 0.4)),
        &[0.0, 1.0, -1.0, 0.0],
        &Profile::Linear,
        Timing {
            samples: 21,
            duration: 1.0,
        },
    )
    .unwrap();
    let last = &tr.q[20];
    assert!((last[1] + last[2] + last[3] - 0.4).abs() < 1e-9);
}

#[test]
fn a_path_leaving_the_workspace_names_the_first_bad_sample() {
    let arm = Rpr::default();
    // From inside the height band to 0.5 m above it: the samples beyond z = 2 fail.
    let e = cartesian_trajectory(
        &arm,
        &Point3::new(1.5, 0.0, 1.5),
        &Point3::new(1.5, 0.0, 2.5),
        None,
        &[0.0, 1.0, 0.0],
        &Profile::Linear,
        Timing {
            samples: 11,
            duration: 1.0,
        },
    )
    .unwrap_err();
    match &e {
        KinError::Trajectory {
            index,
            time,
            source,
        } => {
            assert_eq!(*index, 6);
            assert!((time - 0.6).abs() < 1e-12);
            assert!(matches!(**source, KinError::Unreachable { .. }), "{source}");
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().starts_with("sample 6 at t = 0.600 s: target (1.500, 0.000, 2.100) m is unreachable: 0.100000 m outside"), "{e}");
}

#[test]
fn validation_names_the_sample_and_the_joint() {
    let arm = Rpr::default();
    let tr = Trajectory {
        t: vec![0.0, 0.5, 1.0],
        q: vec![
            vec![0.0, 1.0, 0.0],
            vec![0.0, 2.7, 0.0],
            vec![0.0, 1.0, 0.0],
        ],
    };
    let e = validate_trajectory(&arm, &tr).unwrap_err();
    assert_eq!(
        e.to_string(),
        "sample 1 at t = 0.500 s: joint \"s_a\" (index 1) = 2.700 m outside [0.000, 2.500] m"
    );
    assert!(
        joint_trajectory(
            &arm,
            &[0.0, 1.0, 0.0],
            &[0.0, 1.0, 0.0],
            &Profile::Linear,
            Timing {
                samples: 1,
                duration: 1.0
            }
        )
        .is_err()
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
    /// The first and last samples are the ends bit for bit, the last time is the
    /// duration bit for bit, and no sample leaves the limits by rounding.
    #[test]
    fn ends_are_exact_and_samples_stay_in_limits(
        a in proptest::array::uniform3(0.0f64..1.0),
        b in proptest::array::uniform3(0.0f64..1.0),
        samples in 2usize..200,
        duration in 1e-3f64..100.0,
        kind in 0usize..3,
    ) {
        let arm = Rpr::default();
        let lim = arm.joints_limits();
        let at = |u: [f64; 3]| -> Vec<f64> {
            (0..3).map(|i| lim[i].lower + u[i] * (lim[i].upper - lim[i].lower)).collect()
        };
        let (q0, q1) = (at(a), at(b));
        let profile = [Profile::Linear, Profile::Cubic, Profile::Quintic][kind].clone();
        let tr = joint_trajectory(&arm, &q0, &q1, &profile, Timing { samples, duration }).unwrap();
        proptest::prop_assert_eq!(tr.t[samples - 1], duration);
        proptest::prop_assert_eq!(&tr.q[0], &q0);
        proptest::prop_assert_eq!(&tr.q[samples - 1], &q1);
        for q in &tr.q {
            proptest::prop_assert!(arm.validate(q).is_ok(), "{:?}", q);
        }
    }
}

#[test]
fn cartesian_paths_keep_joints_continuous_or_say_which_jumps() {
    let arm = Rpr::default();
    let timing = Timing {
        samples: 31,
        duration: 1.0,
    };
    // Across θA = ±π the limits force a 2π jump.
    let (a, b) = (Point3::new(-2.0, 0.1, 1.5), Point3::new(-2.0, -0.1, 1.5));
    let start = [std::f64::consts::PI - 0.05, 1.5, 0.0];
    let e = cartesian_trajectory(&arm, &a, &b, None, &start, &Profile::Linear, timing).unwrap_err();
    let KinError::Trajectory { source, .. } = &e else {
        panic!("{e}")
    };
    assert!(
        matches!(source.as_ref(), KinError::JointJump { joint, .. } if joint == "theta_a"),
        "{e}"
    );
    // Through the z axis (at z = l1 − l2, where the slider reaches r = 0) θA flips by π.
    let (a, b) = (Point3::new(0.8, 0.0, 1.0), Point3::new(-0.8, 0.0, 1.0));
    let e = cartesian_trajectory(
        &arm,
        &a,
        &b,
        None,
        &[0.0, 0.8, std::f64::consts::FRAC_PI_2],
        &Profile::Linear,
        Timing {
            samples: 30,
            duration: 1.0,
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("\"theta_a\" (index 0) would jump"),
        "{e}"
    );
    // A path that stays continuous is followed, even with few samples.
    let (a, b) = (Point3::new(1.5, 0.0, 1.5), Point3::new(0.0, 2.0, 1.2));
    let tr = cartesian_trajectory(
        &arm,
        &a,
        &b,
        None,
        &[0.0, 1.0, 0.0],
        &Profile::Quintic,
        Timing {
            samples: 3,
            duration: 1.0,
        },
    )
    .unwrap();
    for w in tr.q.windows(2) {
        assert!((w[1][0] - w[0][0]).abs() < 1.6, "{:?}", tr.q);
    }
}

#[test]
fn path_trajectory_solves_every_point_and_checks_its_times() {
    use rprkin_kin::{Kinematics, Rpr, path_trajectory};
    let arm = Rpr::default();
    let pts: Vec<Point3<f64>> = (0..=20)
        .map(|k| {
            let a = std::f64::consts::PI * f64::from(k) / 20.0;
            Point3::new(1.5 * a.cos(), 1.5 * a.sin(), 1.4)
        })
        .collect();
    let t: Vec<f64> = (0..=20).map(|k| 0.1 * f64::from(k)).collect();
    let traj = path_trajectory(&arm, t.clone(), &pts, None, &arm.mid_configuration()).unwrap();
    for (q, p) in traj.q.iter().zip(&pts) {
        assert!((arm.fk(q).unwrap() - p).norm() < 1e-12);
    }
    // θA follows the half turn continuously.
    assert!(traj.q.windows(2).all(|w| (w[1][0] - w[0][0]).abs() < 0.2));
    let mut late = t.clone();
    late[3] = 10.0;
    assert!(path_trajectory(&arm, late, &pts, None, &arm.mid_configuration()).is_err());
    assert!(path_trajectory(&arm, t[..3].to_vec(), &pts, None, &arm.mid_configuration()).is_err());
    // An unreachable point is named by its index.
    let mut far = pts.clone();
    far[7] = Point3::new(9.0, 0.0, 1.4);
    match path_trajectory(&arm, t, &far, None, &arm.mid_configuration()) {
        Err(rprkin_kin::KinError::Trajectory { index, .. }) => assert_eq!(index, 7),
        other => panic!("{other:?}"),
    }
}

#[test]
fn samples_are_checked_shifted_and_linear_between() {
    let arm = Rpr::default();
    let q = vec![
        vec![0.0, 1.0, 0.0],
        vec![0.4, 1.2, 0.2],
        vec![0.4, 2.0, -0.2],
    ];
    let tr = Trajectory::from_samples(&arm, vec![5.0, 5.5, 7.0], q.clone()).unwrap();
    assert_eq!(tr.t, [0.0, 0.5, 2.0]);
    // Halfway between samples 1 and 2, and clamped outside the motion.
    let mid = tr.at(1.25);
    assert!(
        (mid[1] - 1.6).abs() < EXACT && mid[2].abs() < EXACT,
        "{mid:?}"
    );
    assert_eq!(tr.at(-1.0), q[0]);
    assert_eq!(tr.at(9.0), q[2]);
    // Resampled evenly: the ends kept exactly, every sample on the old polyline.
    let r = tr.resampled(9).unwrap();
    assert_eq!(r.t.len(), 9);
    assert_eq!((r.t[0], r.t[8]), (0.0, 2.0));
    assert_eq!(r.q[8], q[2]);
    assert!((r.q[1][0] - 0.4 * 0.25 / 0.5).abs() < EXACT);
    for (bad_t, what) in [
        (vec![0.0, 0.0, 1.0], "t[1]"),
        (vec![0.0, 1.0, f64::NAN], "t[2]"),
        (vec![0.0, 1.0], "samples"),
    ] {
        let e = Trajectory::from_samples(&arm, bad_t, q.clone()).unwrap_err();
        assert!(
            matches!(&e, KinError::InvalidParameter { name, .. } if name == what),
            "{e}"
        );
    }
    let mut out = q.clone();
    out[1][2] = 2.0;
    let e = Trajectory::from_samples(&arm, vec![0.0, 1.0, 2.0], out).unwrap_err();
    assert!(matches!(e, KinError::Trajectory { index: 1, .. }), "{e}");
}

#[test]
fn concatenation_joins_at_a_shared_sample_and_refuses_a_jump() {
    let arm = Rpr::default();
    let a = Trajectory::from_samples(
        &arm,
        vec![0.0, 1.0],
        vec![vec![0.0, 1.0, 0.0], vec![0.5, 1.0, 0.0]],
    )
    .unwrap();
    let b = Trajectory::from_samples(
        &arm,
        vec![0.0, 0.5, 2.0],
        vec![
            vec![0.5, 1.0, 0.0],
            vec![0.5, 1.5, 0.0],
            vec![0.5, 2.0, 0.1],
        ],
    )
    .unwrap();
    let ab = Trajectory::concatenate(&arm, &[a.clone(), b.clone()]).unwrap();
    assert_eq!(ab.t, [0.0, 1.0, 1.5, 3.0]);
    assert_eq!(ab.q[1], a.q[1]);
    assert_eq!(ab.q[3], b.q[2]);
    let e = Trajectory::concatenate(&arm, &[b, a]).unwrap_err();
    assert!(
        e.to_string()
            .contains("joint \"s_a\" (index 1) would jump 1.000000 m"),
        "{e}"
    );
    assert!(Trajectory::concatenate(&arm, &[]).is_err());
}

#[test]
fn pose_paths_follow_the_line_and_the_slerp() {
    use rprkin_kin::{SerialChain, pose_at, pose_trajectory};
    let chain = SerialChain::from_urdf_file(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ur5.urdf"),
        None,
    )
    .unwrap();
    let qa = [0.3, -1.2, 1.1, -0.4, 1.2, 0.2];
    let qb = [0.6, -1.0, 0.9, -0.9, 1.0, 0.7];
    let (t0, t1) = (chain.fk_pose(&qa).unwrap(), chain.fk_pose(&qb).unwrap());
    let timing = Timing {
        samples: 41,
        duration: 2.0,
    };
    let tr = pose_trajectory(&chain, &t0, &t1, &qa, &Profile::Cubic, timing).unwrap();
    let angle = t0.rotation.angle_to(&t1.rotation);
    for (t, q) in tr.t.iter().zip(&tr.q) {
        let tau = t / 2.0;
        let s = 3.0 * tau * tau - 2.0 * tau * tau * tau;
        let got = chain.fk_pose(q).unwrap();
        let want = pose_at(&t0, &t1, s);
        assert!((got.translation.vector - want.translation.vector).norm() < 1e-9);
        assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
        // The slerp turns at a constant rate about one axis: s of the angle from t0, the rest to t1.
        assert!((want.rotation.angle_to(&t0.rotation) - s * angle).abs() < 1e-9);
        assert!((want.rotation.angle_to(&t1.rotation) - (1.0 - s) * angle).abs() < 1e-9);
    }
    // Continuous: no joint steps more than the tracker allows between samples.
    for w in tr.q.windows(2) {
        assert!(
            w[0].iter()
                .zip(&w[1])
                .all(|(a, b)| (a - b).abs() <= 0.1 + 1e-12)
        );
    }
    // The closed-form arms take no pose targets: the first sample says so.
    let e = pose_trajectory(
        &Rpr::default(),
        &t0,
        &t1,
        &[0.0, 1.0, 0.0],
        &Profile::Cubic,
        timing,
    )
    .unwrap_err();
    assert!(e.to_string().contains("sample 0"), "{e}");
}
