use super::*;
use crate::robot::BuiltinArm;
use proptest::prelude::*;

fn opts() -> GcodeOptions {
    GcodeOptions::for_robot(&Robot::builtin(BuiltinArm::Rpr))
}

fn run(src: &str) -> Program {
    interpret(src, "t.nc", &opts()).unwrap_or_else(|e| panic!("{e}"))
}

fn err(src: &str) -> String {
    match interpret(src, "t.nc", &opts()) {
        Ok(p) => panic!("expected an error, got {} moves", p.moves.len()),
        Err(e) => e.to_string(),
    }
}

fn end(p: &Program) -> Point3<f64> {
    *p.moves
        .last()
        .and_then(|m| m.points.last())
        .expect("a move")
}

/// Largest distance of an arc's points from the circle about `c` (in the plane of axes u, v) of radius `r`.
fn off_circle(points: &[Point3<f64>], c: [f64; 2], r: f64, (u, v): (usize, usize)) -> f64 {
    points
        .iter()
        .map(|p| (((p[u] - c[0]).powi(2) + (p[v] - c[1]).powi(2)).sqrt() - r).abs())
        .fold(0.0, f64::max)
}

/// Largest distance of the chords' midpoints from the circle (the sagitta).
fn chord_sag(points: &[Point3<f64>], c: [f64; 2], r: f64, (u, v): (usize, usize)) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let m = Point3::from((w[0].coords + w[1].coords) * 0.5);
            (((m[u] - c[0]).powi(2) + (m[v] - c[1]).powi(2)).sqrt() - r).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn lines_in_millimetres_absolute_by_default() {
    let p = run("G1 X10 Y20.5 F600\nX-3.25\n");
    assert_eq!(p.moves.len(), 2);
    assert!((p.moves[0].points[1] - Point3::new(0.010, 0.0205, 0.0)).norm() < 1e-17);
    assert!((end(&p) - Point3::new(-0.00325, 0.0205, 0.0)).norm() < 1e-17);
    // 600 mm/min = 0.01 m/s.
    let l0 = (0.010f64.powi(2) + 0.0205f64.powi(2)).sqrt();
    assert!((p.moves[0].duration - l0 / 0.01).abs() < 1e-12);
    assert_eq!(p.blocks[1].line, 2);
}

#[test]
fn numbers_are_read_in_double_precision() {
    let p = run("G1 X123.456789 F100");
    // f32 would give 123.456787… mm, 2e-9 m off.
    assert!((p.moves[0].points[1].x - 0.123456789).abs() < 1e-16);
}

#[test]
fn inches_relative_and_set_position() {
    let p = run("G20 G91 G1 X1 F10\nX1 Y-2\nG90 G21\nG92 X0 Y0\nG1 X5 Y5\n");
    assert!((p.moves[0].points[1].x - 0.0254).abs() < 1e-15);
    assert!((p.moves[1].points[1] - Point3::new(0.0508, -0.0508, 0.0)).norm() < 1e-15);
    // After G92 X0 Y0 the machine point (0.0508, −0.0508) is program zero.
    assert!((end(&p) - Point3::new(0.0508 + 0.005, -0.0508 + 0.005, 0.0)).norm() < 1e-15);
    // Inch feed: F10 in/min.
    assert!((p.moves[0].duration - 0.0254 / (10.0 * 0.0254 / 60.0)).abs() < 1e-12);
}

#[test]
fn rapids_use_the_rapid_speed_and_dwell_waits() {
    let p = run("G0 X100\nG4 P1.5\nG1 X0 F6000\nM2\nG1 X50\n");
    assert_eq!(p.moves.len(), 3, "M2 ends the program");
    assert!((p.moves[0].duration - 0.1 / DEFAULT_RAPID_SPEED).abs() < 1e-12);
    assert_eq!(p.moves[1].kind, MoveKind::Dwell);
    assert_eq!(p.moves[1].duration, 1.5);
    assert!((p.duration() - (1.0 + 1.5 + 0.1 / 0.1)).abs() < 1e-12);
}

#[test]
fn arcs_in_every_plane_stay_within_the_tolerance_of_the_exact_circle() {
    let tol = opts().tolerance;
    // Quarter turns of radius 30 mm about (0, 0) in each plane, each way.
    for (plane, code, (u, v), start, end_pt, offs) in [
        ("G17", "G3", (0, 1), "X30 Y0", "X0 Y30", "I-30 J0"),
        ("G17", "G2", (0, 1), "X30 Y0", "X0 Y-30", "I-30 J0"),
        ("G18", "G3", (2, 0), "Z30 X0", "Z0 X30", "K-30 I0"),
        ("G19", "G3", (1, 2), "Y30 Z0", "Y0 Z30", "J-30 K0"),
    ] {
        let src = format!("G0 {start}\n{plane} {code} {end_pt} {offs} F600\n");
        let p = run(&src);
        let pts = &p.moves[1].points;
        assert!(off_circle(pts, [0.0, 0.0], 0.03, (u, v)) < 1e-15, "{src}");
        let sag = chord_sag(pts, [0.0, 0.0], 0.03, (u, v));
        assert!(sag <= tol, "{src}: chords {sag} m from the circle");
        assert!(
            sag > 0.25 * tol,
            "{src}: far more chords than the tolerance needs"
        );
        let quarter = 0.03 * std::f64::consts::FRAC_PI_2;
        assert!((p.moves[1].length - quarter).abs() < 1e-15, "{src}");
        // The direction: the first chord heads the way G2/G3 turns.
        let a0 = pts[0][v].atan2(pts[0][u]);
        let a1 = pts[1][v].atan2(pts[1][u]);
        let turn = (a1 - a0).signum();
        assert_eq!(turn, if code == "G3" { 1.0 } else { -1.0 }, "{src}");
    }
}

#[test]
fn full_circles_r_arcs_and_helices() {
    let p = run("G0 X10\nG2 X10 Y0 I-10 J0 F600\n");
    let m = &p.moves[1];
    assert!((m.length - std::f64::consts::TAU * 0.01).abs() < 1e-15);
    assert_eq!(m.points.first(), m.points.last());
    // R: positive the short way, negative the long way.
    let short = run("G0 X10\nG3 X0 Y10 R10 F600\n");
    let long = run("G0 X10\nG3 X0 Y10 R-10 F600\n");
    let q = 0.01 * std::f64::consts::FRAC_PI_2;
    assert!((short.moves[1].length - q).abs() < 1e-14);
    assert!((long.moves[1].length - 3.0 * q).abs() < 1e-14);
    // The long way round turns about the far centre.
    assert!(off_circle(&long.moves[1].points, [0.01, 0.01], 0.01, (0, 1)) < 1e-15);
    assert!(off_circle(&short.moves[1].points, [0.0, 0.0], 0.01, (0, 1)) < 1e-15);
    // A helix: Z moves linearly with the angle.
    let h = run("G0 X10\nG3 X10 Y0 Z5 I-10 F600\n");
    let pts = &h.moves[1].points;
    let n = pts.len() - 1;
    for (k, p) in pts.iter().enumerate() {
        assert!((p.z - 0.005 * k as f64 / n as f64).abs() < 1e-15);
    }
    assert!((h.moves[1].length - (std::f64::consts::TAU * 0.01).hypot(0.005)).abs() < 1e-14);
}

#[test]
fn harmless_codes_are_skipped_with_a_warning() {
    let p = run("G21 G90 G94 G54\nM3 S1000\nT1 M6\nG1 X1 F100\nM5\nM30\n");
    assert_eq!(p.moves.len(), 1);
    let w = p.warnings.join("\n");
    for s in [
        "M3 (spindle on)",
        "S (spindle speed)",
        "T (tool select)",
        "M6",
        "M5",
        "G54",
    ] {
        assert!(w.contains(s), "{s} not warned: {w}");
    }
    assert!(w.contains("line 2: M3"));
}

#[test]
fn every_error_names_the_line_column_and_block() {
    for (src, line, column, what) in [
        ("G1 X1 F100\n  G28 X0\n", 2, 3, "G28 is not supported"),
        ("G1 X1\n", 1, 1, "no feed rate"),
        ("G1 X1 F100\nG1 X#1\n", 2, 4, "malformed word"),
        ("G1 X1 X2 F100\n", 1, 7, "X is given twice"),
        ("G0 X10\nG2 X0 Y10 F100\n", 2, 1, "needs its centre"),
        ("G0 X10\nG2 X0 Y12 I-10 F100\n", 2, 1, "off its circle"),
        ("G0 X10\nG2 X-10 Y0 R2 F100\n", 2, 1, "too small"),
        (
            "G0 X10\nG2 X10 Y0 R5 F100\n",
            2,
            1,
            "full circle needs I, J or K",
        ),
        ("X5\n", 1, 1, "coordinates without a motion"),
        ("G4\n", 1, 1, "G4 needs P"),
        ("G1 X1 F-5\n", 1, 7, "must be a positive feed rate"),
        ("G1 X1 F100 Q3\n", 1, 12, "Q is not a word"),
    ] {
        let e = err(src);
        let want = format!("t.nc:{line}:{column}: ");
        assert!(e.starts_with(&want), "{src:?}: {e}");
        assert!(e.contains(what), "{src:?}: {e}");
        assert!(e.contains("(block `"), "{src:?}: {e}");
    }
}

#[test]
fn the_rpr_arm_follows_a_square_and_a_circle_within_the_tolerance() {
    let robot = Robot::builtin(BuiltinArm::Rpr);
    let opts = GcodeOptions::for_robot(&robot);
    for src in [
        "G1 X50 F3000\nY50\nX0\nY0\n",
        "G0 X40\nG3 X40 Y0 I-40 J0 F3000\n",
    ] {
        let run = follow(&robot, src, "t.nc", &opts).unwrap_or_else(|e| panic!("{e}"));
        let arm = robot.model();
        let traj = &run.plan.trajectory;
        assert!(traj.len() >= 2);
        let dt = traj.t[1] - traj.t[0];
        assert!(traj.t.windows(2).all(|w| (w[1] - w[0] - dt).abs() < 1e-9));
        assert!((run.plan.fps - 30.0).abs() < 30.0 / traj.len() as f64 + 1e-9);
        let origin = Vector3::from(opts.origin);
        for q in &traj.q {
            let p = arm.fk_point_unchecked(q) - origin;
            let d = if src.contains("G3") {
                // The circle, or the rapid from the program's zero to it.
                let circle = ((p.x.powi(2) + p.y.powi(2)).sqrt() - 0.04).abs();
                let approach = if (0.0..=0.04).contains(&p.x) {
                    p.y.abs()
                } else {
                    f64::INFINITY
                };
                circle.min(approach)
            } else {
                // Distance from the square's outline.
                let (x, y) = (p.x, p.y);
                let box_ = -1e-12..=0.05 + 1e-12;
                let inside = box_.contains(&x) && box_.contains(&y);
                let edge = x
                    .abs()
                    .min((x - 0.05).abs())
                    .min(y.abs())
                    .min((y - 0.05).abs());
                if inside { edge } else { f64::INFINITY }
            };
            assert!(d <= opts.tolerance + 1e-9, "{src}: {d} m off the path");
            assert!(p.z.abs() < 1e-9);
        }
    }
}

#[test]
fn an_unreachable_block_is_named() {
    let robot = Robot::builtin(BuiltinArm::Rpr);
    let opts = GcodeOptions::for_robot(&robot);
    // 2 m along +x from (1.5, 0, 1.5) is past the slider's reach.
    let e = follow(&robot, "G1 X100 F3000\nG1 X2000\n", "t.nc", &opts)
        .expect_err("unreachable")
        .to_string();
    assert!(e.starts_with("t.nc:2:1: the tool point"), "{e}");
    assert!(e.contains("G1 X2000"), "{e}");
}

/// How far the frames' finite differences may pass a limit: the joints move
/// along each 1 mm piece's chord, not exactly along the programmed line.
const FRAME_SLACK: f64 = 0.01;

/// The largest |rate| / limit over every frame and joint.
fn worst(rates: &[Vec<f64>], limit: &[f64]) -> f64 {
    rates
        .iter()
        .flat_map(|r| r.iter().zip(limit).map(|(v, l)| v.abs() / l))
        .fold(0.0, f64::max)
}

#[test]
fn joint_limits_slow_the_tool_and_the_frames_keep_within_them() {
    let robot = Robot::builtin(BuiltinArm::Arm4);
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/gcode/star.nc"
    ))
    .expect("the star example");
    for fps in [30.0, 100.0] {
        let base = GcodeOptions {
            fps,
            ..GcodeOptions::for_robot(&robot)
        };
        let free = follow(&robot, &src, "star.nc", &base).expect("the star");
        assert!(free.slowdowns.is_empty());
        // Limits below what the feed asks: half the velocities, a fifth of the accelerations.
        let fv = free.plan.trajectory.velocities();
        let fa = free.plan.trajectory.accelerations();
        let peak = |r: &[Vec<f64>], j: usize| r.iter().map(|x| x[j].abs()).fold(0.0, f64::max);
        let v: Vec<f64> = (0..4).map(|j| 0.5 * peak(&fv, j) + 1e-3).collect();
        let a: Vec<f64> = (0..4).map(|j| 0.2 * peak(&fa, j) + 1e-3).collect();
        for (vmax, amax) in [
            (Some(v.clone()), None),
            (None, Some(a.clone())),
            (Some(v.clone()), Some(a.clone())),
        ] {
            let opts = GcodeOptions {
                max_velocity: vmax.clone(),
                max_acceleration: amax.clone(),
                ..base.clone()
            };
            let run = follow(&robot, &src, "star.nc", &opts).expect("the star, slowed");
            let traj = &run.plan.trajectory;
            assert!(run.duration > free.duration, "slower than the feed");
            assert!(!run.slowdowns.is_empty());
            assert!(run.slowdowns.iter().all(|s| s.actual > s.programmed));
            if let Some(v) = &vmax {
                let r = worst(&traj.velocities(), v);
                assert!(
                    r <= 1.0 + FRAME_SLACK,
                    "fps {fps}: velocity {r} of the limit"
                );
                // Not needlessly slow: some joint runs at its limit.
                assert!(r > 0.95, "fps {fps}: velocity only {r} of the limit");
            }
            if let Some(a) = &amax {
                let r = worst(&traj.accelerations(), a);
                assert!(
                    r <= 1.0 + FRAME_SLACK,
                    "fps {fps}: acceleration {r} of the limit"
                );
                assert!(r > 0.9, "fps {fps}: acceleration only {r} of the limit");
            }
            // Still on the programmed path: every frame within the tolerance of a piece.
            let arm = robot.model();
            for q in &traj.q {
                let p = arm.fk_point_unchecked(q);
                let d = run
                    .path
                    .windows(2)
                    .map(|w| segment_distance(&p, &w[0], &w[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= opts.tolerance + 1e-9, "{d} m off the path");
            }
            // The programmed path goes to the recording.
            assert_eq!(run.plan.program_path, run.path);
        }
    }
}

#[test]
fn limits_must_be_one_positive_number_a_joint() {
    let robot = Robot::builtin(BuiltinArm::Rpr);
    for (v, want) in [
        (vec![1.0, 1.0], "one value a joint (3)"),
        (vec![1.0, 0.0, 1.0], "> 0"),
        (vec![1.0, f64::NAN, 1.0], "> 0"),
    ] {
        let opts = GcodeOptions {
            max_acceleration: Some(v),
            ..GcodeOptions::for_robot(&robot)
        };
        let e = follow(&robot, "G1 X10 F600\n", "t.nc", &opts)
            .expect_err("bad limits")
            .to_string();
        assert!(e.contains("max acceleration") && e.contains(want), "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random lines and arcs inside a 60 mm box on the RPR arm's table: every
    /// frame within the tolerance of the programmed path.
    #[test]
    fn random_programs_stay_on_their_path(moves in proptest::collection::vec((0u8..3, -30i32..30, -30i32..30, 5i32..25), 1..6)) {
        let robot = Robot::builtin(BuiltinArm::Rpr);
        let opts = GcodeOptions::for_robot(&robot);
        let mut src = String::from("G0 X0 Y0\nF6000\n");
        let mut at = (0.0f64, 0.0f64);
        for (kind, x, y, r) in &moves {
            let (x, y) = (f64::from(*x), f64::from(*y));
            match kind {
                0 => src.push_str(&format!("G1 X{x} Y{y}\n")),
                1 => {
                    // A full circle of radius r about a centre beside the current point.
                    src.push_str(&format!("G2 X{} Y{} I{r} J0\n", at.0, at.1));
                    continue;
                }
                _ => src.push_str(&format!("G0 X{x} Y{y}\n")),
            }
            at = (x, y);
        }
        let run = follow(&robot, &src, "p.nc", &opts);
        prop_assert!(run.is_ok(), "{src}: {:?}", run.err().map(|e| e.to_string()));
        let run = run.unwrap_or_else(|_| unreachable!());
        // Rebuild the programmed path and check every frame's distance from it.
        let origin = Vector3::from(opts.origin);
        let arm = robot.model();
        let polyline: Vec<Point3<f64>> = run.program.moves.iter().flat_map(|m| m.points.clone()).collect();
        for q in &run.plan.trajectory.q {
            let p = Point3::from(arm.fk_point_unchecked(q) - origin);
            let d = polyline.windows(2).map(|w| segment_distance(&p, &w[0], &w[1])).fold(f64::INFINITY, f64::min);
            prop_assert!(d <= 1e-9, "{src}: a frame {d} m off the sampled path");
        }
    }

    /// Garbage never panics: it is a program or an error.
    #[test]
    fn garbage_never_panics(src in "[GMXYZIJKRFPNT0-9 .\\-#;()\\n%a-z]{0,120}") {
        let _ = interpret(&src, "g.nc", &opts());
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 == 0.0 {
        0.0
    } else {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    };
    (p - (a + ab * s)).norm()
}
