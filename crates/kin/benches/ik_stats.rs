//! Distribution of numeric IK solve times on the 7-joint iiwa
//! (`cargo bench -p rprkin-kin --bench ik_stats`): 1,000 random reachable
//! full-pose targets from random in-limit starts, each timed on its own, with
//! median, 90th percentile, mean and success rate. Criterion reports a mean;
//! the target is on the median.

use std::path::PathBuf;
use std::time::Instant;

use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rprkin_kin::{IkTarget, Kinematics, NumericIkOptions, SerialChain};

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/iiwa14.urdf");
    let arm = SerialChain::from_urdf_file(p, None).expect("iiwa14.urdf");
    let mut rng = SmallRng::seed_from_u64(2026);
    let mut random_q = |arm: &SerialChain| -> Vec<f64> {
        arm.joints()
            .iter()
            .map(|j| rng.random_range(j.limits.lower..=j.limits.upper))
            .collect()
    };
    let cases: Vec<_> = (0..1000)
        .map(|_| (arm.fk_pose_unchecked(&random_q(&arm)), random_q(&arm)))
        .collect();
    for tol in [1e-9, 1e-6] {
        let opts = NumericIkOptions {
            position_tolerance: tol,
            orientation_tolerance: tol,
            ..NumericIkOptions::default()
        };
        run(&arm, &cases, &opts);
    }
}

fn run(
    arm: &SerialChain,
    cases: &[(rprkin_kin::nalgebra::Isometry3<f64>, Vec<f64>)],
    opts: &NumericIkOptions,
) {
    // Warm up caches and branch predictors.
    for (goal, start) in cases.iter().take(50) {
        let _ = arm.ik(&IkTarget::Pose(*goal), Some(start), opts);
    }
    let mut times = Vec::with_capacity(cases.len());
    let mut ok = 0;
    let mut iters = Vec::new();
    let mut attempts = 0;
    for (goal, start) in cases {
        let t = Instant::now();
        let r = arm.ik(&IkTarget::Pose(*goal), Some(start), opts);
        times.push(t.elapsed().as_secs_f64() * 1e6);
        if let Ok(sol) = r {
            ok += 1;
            attempts += sol.attempts;
            iters.push(sol.iterations);
        }
    }
    times.sort_by(f64::total_cmp);
    iters.sort_unstable();
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    println!(
        "iiwa numeric IK, full pose, tolerance {:.0e} m / {:.0e} rad: success {ok}/{}, median {:.1} µs, p90 {:.1} µs, mean {:.1} µs, max {:.0} µs; iterations median {}, p90 {}, mean {:.2}; attempts mean {:.2}",
        opts.position_tolerance,
        opts.orientation_tolerance,
        cases.len(),
        times[times.len() / 2],
        times[times.len() * 9 / 10],
        mean,
        times[times.len() - 1],
        iters[iters.len() / 2],
        iters[iters.len() * 9 / 10],
        iters.iter().sum::<usize>() as f64 / iters.len().max(1) as f64,
        attempts as f64 / ok.max(1) as f64,
    );
}
