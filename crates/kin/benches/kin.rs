//! Criterion benchmarks of the kinematics core (`cargo bench -p rprkin-kin`).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rprkin_kin::{Arm4, IkTarget, Kinematics, NumericIkOptions, Rpr, SerialChain};

fn iiwa() -> SerialChain {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/iiwa14.urdf");
    SerialChain::from_urdf_file(p, None).expect("iiwa14.urdf")
}

fn closed_form(c: &mut Criterion) {
    let rpr = Rpr::default();
    let q3 = [0.4, 1.2, -0.3];
    let p3 = rpr.tool_point(&q3);
    c.bench_function("rpr/fk tool_point", |b| {
        b.iter(|| rpr.tool_point(black_box(&q3)))
    });
    c.bench_function("rpr/fk checked", |b| b.iter(|| rpr.fk(black_box(&q3))));
    c.bench_function("rpr/ik_all", |b| b.iter(|| rpr.ik_all(black_box(&p3))));
    c.bench_function("rpr/ik nearest", |b| {
        b.iter(|| rpr.ik(black_box(&p3), black_box(&q3)))
    });

    let arm4 = Arm4::default();
    let q4 = [0.4, 1.0, -0.6, 0.3];
    let p4 = arm4.tool_point(&q4);
    let phi = Arm4::pitch(&q4);
    c.bench_function("arm4/fk tool_point", |b| {
        b.iter(|| arm4.tool_point(black_box(&q4)))
    });
    c.bench_function("arm4/ik_all", |b| {
        b.iter(|| arm4.ik_all(black_box(&p4), black_box(phi)))
    });
    // The batch path: the solutions' Vec reused, no allocation per call.
    let mut reused = rprkin_kin::IkSolutions::default();
    c.bench_function("arm4/ik_all_into (reused)", |b| {
        b.iter(|| arm4.ik_all_into(black_box(&p4), black_box(phi), 0.0, &mut reused))
    });
    // The batch path (`fk_batch` in Python): check the rows, then FK row by row.
    for (name, arm) in [
        ("rpr", &rpr as &dyn Kinematics),
        ("arm4", &arm4 as &dyn Kinematics),
    ] {
        let mut rng = SmallRng::seed_from_u64(7);
        let rows = 10_000;
        let qs: Vec<f64> = (0..rows)
            .flat_map(|_| {
                arm.joints()
                    .iter()
                    .map(|j| rng.random_range(j.limits.lower.max(-3.0)..=j.limits.upper.min(3.0)))
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut out = vec![0.0; 3 * rows];
        c.bench_function(&format!("{name}/fk_points_into, 10000 rows"), |b| {
            b.iter(|| arm.fk_points_into(black_box(&qs), &mut out))
        });
    }
    // Batch IK (`ik_batch` in Python, one core): 10,000 exact targets of
    // random in-limit poses, one at a time and four to a lane group.
    let mut rng = SmallRng::seed_from_u64(9);
    let (mut points, mut pitches) = (Vec::new(), Vec::new());
    for _ in 0..10_000 {
        let q: Vec<f64> = arm4
            .joints()
            .iter()
            .map(|j| rng.random_range(j.limits.lower.max(-3.0)..=j.limits.upper.min(3.0)))
            .collect();
        let q = [q[0], q[1], q[2], q[3]];
        let p = arm4.tool_point(&q);
        points.push([p.x, p.y, p.z]);
        pitches.push(Arm4::pitch(&q));
    }
    let current = [0.0, 1.5, 0.0, 0.0];
    let (mut out, mut found) = (vec![[0.0; 4]; 10_000], vec![false; 10_000]);
    c.bench_function("arm4/ik_all_into + nearest, 10000 targets", |b| {
        b.iter(|| {
            for ((p, pitch), q) in points.iter().zip(&pitches).zip(&mut out) {
                let target = Point3::from(*black_box(p));
                if arm4
                    .ik_all_into(&target, *pitch, current[0], &mut reused)
                    .is_ok()
                    && let Some(best) = reused.nearest(&current)
                {
                    *q = best;
                }
            }
        })
    });
    c.bench_function("arm4/ik_nearest_rows, 10000 targets", |b| {
        b.iter(|| {
            arm4.ik_nearest_rows(black_box(&points), &pitches, &current, &mut out, &mut found)
        })
    });
    c.bench_function("arm4/jacobian_fixed", |b| {
        b.iter(|| arm4.jacobian_fixed(black_box(&q4)))
    });
    // The batch paths' per-row work (`fk_pose_batch`, `jacobian_batch` in
    // Python): through the trait, as the bindings call it.
    for (name, arm, q) in [
        ("rpr", &rpr as &dyn Kinematics, &q3[..]),
        ("arm4", &arm4 as &dyn Kinematics, &q4[..]),
    ] {
        c.bench_function(&format!("{name}/fk_pose_unchecked (dyn)"), |b| {
            b.iter(|| arm.fk_pose_unchecked(black_box(q)))
        });
        let mut j = nalgebra::Matrix6xX::zeros(arm.dof());
        c.bench_function(&format!("{name}/jacobian_into (dyn)"), |b| {
            b.iter(|| arm.jacobian_into(black_box(q), &mut j))
        });
    }
}

fn chain(c: &mut Criterion) {
    let arm = iiwa();
    let q = [0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2];
    c.bench_function("iiwa/fk_pose_unchecked", |b| {
        b.iter(|| arm.fk_pose_unchecked(black_box(&q)))
    });
    c.bench_function("iiwa/fk_pose checked", |b| {
        b.iter(|| arm.fk_pose(black_box(&q)))
    });
    c.bench_function("iiwa/jacobian", |b| {
        b.iter(|| arm.jacobian_unchecked(black_box(&q)))
    });
    c.bench_function("iiwa/fk_frames", |b| {
        b.iter(|| arm.fk_frames_unchecked(black_box(&q)))
    });

    // Numeric full-pose IK: random reachable targets, random starts.
    let mut rng = SmallRng::seed_from_u64(7);
    let mut random_q = || -> Vec<f64> {
        arm.joints()
            .iter()
            .map(|jt| rng.random_range(jt.limits.lower..=jt.limits.upper))
            .collect()
    };
    let cases: Vec<_> = (0..256)
        .map(|_| (arm.fk_pose_unchecked(&random_q()), random_q()))
        .collect();
    let opts = NumericIkOptions::default();
    let mut k = 0;
    c.bench_function(
        "iiwa/numeric ik full pose (random target, random start)",
        |b| {
            b.iter(|| {
                let (goal, start) = &cases[k % cases.len()];
                k += 1;
                arm.ik(&IkTarget::Pose(*goal), Some(start), &opts)
            })
        },
    );
    let p = Point3::new(0.4, -0.2, 0.7);
    c.bench_function("iiwa/numeric ik position only (from mid-range)", |b| {
        b.iter(|| arm.ik(&IkTarget::Position(black_box(p)), None, &opts))
    });
}

/// Loading a URDF of a 20,000-joint chain (the file is made here): linear time.
fn urdf_load(c: &mut Criterion) {
    let mut xml = String::from("<robot name=\"long\"><link name=\"l0\"/>\n");
    for k in 0..20_000 {
        xml.push_str(&format!(
            "<link name=\"l{}\"/><joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{k}\"/><child link=\"l{}\"/><origin xyz=\"0.001 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\"/></joint>\n",
            k + 1,
            k + 1
        ));
    }
    xml.push_str("</robot>\n");
    let mut group = c.benchmark_group("urdf");
    group.sample_size(10);
    group.bench_function("load 20000-joint chain", |b| {
        b.iter(|| SerialChain::from_urdf_str(black_box(&xml), None).expect("the chain loads"))
    });
    group.finish();
}

criterion_group!(benches, closed_form, chain, urdf_load);
criterion_main!(benches);
