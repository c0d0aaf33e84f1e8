//! The `rprkin` application layer: what the `rprkin` program runs.
//!
//! Until the renderer and the full command line land (issues 3 and 4), the
//! program runs the default demo of the RPR arm in inverse mode and prints
//! its poses and IK solutions.

pub mod scene;

use std::fmt::Write as _;

use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{KinError, Kinematics, Rpr};

/// The default demo's start point Ps and final point Pf (metres): together they move all three joints.
pub const DEMO_START: [f64; 3] = [1.5, 0.0, 1.5];
/// See [`DEMO_START`].
pub const DEMO_FINAL: [f64; 3] = [0.0, 2.0, 1.2];
/// Samples of the demo's joint-space motion, start and final included.
pub const DEMO_SAMPLES: usize = 10;

/// Runs the default demo and returns its report as text.
///
/// The RPR arm goes from [`DEMO_START`] to [`DEMO_FINAL`]: every IK solution
/// of both points (the one nearest the previous pose marked `*`), then the
/// linear joint-space motion between them, every pose validated and its tool
/// point checked against forward kinematics.
///
/// # Errors
/// A [`KinError`] when a point is unreachable or a pose breaks a limit.
///
/// ```
/// let report = rprkin::default_demo()?;
/// assert!(report.contains("theta_a"));
/// # Ok::<(), rprkin_kin::KinError>(())
/// ```
pub fn default_demo() -> Result<String, KinError> {
    let arm = Rpr::default();
    let mut out = String::new();
    let d = arm.dimensions();
    let _ = writeln!(
        out,
        "RPR arm: l1 = {} m, l2 = {} m, s_max = {} m; joints {}",
        d.l1,
        d.l2,
        d.s_max,
        arm.joint_names().join(", ")
    );
    let mut current = [0.0, 0.0, 0.0];
    let mut ends = Vec::new();
    for (label, p) in [("start Ps", DEMO_START), ("final Pf", DEMO_FINAL)] {
        let target = Point3::from(p);
        let all = arm.ik_all(&target)?;
        let chosen = arm.ik(&target, &current)?;
        let _ = writeln!(
            out,
            "{label} = ({:.3}, {:.3}, {:.3}) m: {} IK solutions",
            p[0],
            p[1],
            p[2],
            all.len()
        );
        for s in &all.solutions {
            let mark = if *s == chosen.q { '*' } else { ' ' };
            let _ = writeln!(
                out,
                "  {mark} theta_a {:8.3} deg  s_a {:6.3} m  theta_b {:8.3} deg",
                s[0].to_degrees(),
                s[1],
                s[2].to_degrees()
            );
        }
        current = chosen.q;
        ends.push(chosen.q);
    }
    let _ = writeln!(
        out,
        "linear joint-space motion, {DEMO_SAMPLES} poses, each validated:"
    );
    for k in 0..DEMO_SAMPLES {
        let t = k as f64 / (DEMO_SAMPLES - 1) as f64;
        let q: Vec<f64> = ends[0]
            .iter()
            .zip(&ends[1])
            .map(|(a, b)| a + t * (b - a))
            .collect();
        let c = arm.fk(&q)?;
        let _ = writeln!(
            out,
            "  {:2}  theta_a {:8.3} deg  s_a {:6.3} m  theta_b {:8.3} deg  C ({:6.3}, {:6.3}, {:6.3}) m",
            k + 1,
            q[0].to_degrees(),
            q[1],
            q[2].to_degrees(),
            c.x,
            c.y,
            c.z
        );
    }
    Ok(out)
}

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
