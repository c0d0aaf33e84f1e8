//! Shared fixtures, tolerances and proptest strategies of the kinematics tests.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix6xX};
use proptest::prelude::*;
use rprkin_kin::{Kinematics, SerialChain};

/// FK∘IK must reproduce a target to this distance, metres.
pub const ROUND_TRIP_M: f64 = 1e-9;
/// A recovered joint vector must match the original to this, rad or m
/// (looser than positions: sin θ loses digits in θ near ±π/2).
pub const JOINT_MATCH: f64 = 1e-6;
/// Closed form against the generic chain built from its URDF: positions (m),
/// rotation-matrix entries and Jacobian entries.
pub const CHAIN_AGREEMENT: f64 = 1e-12;
/// Jacobian against central finite differences.
pub const FINITE_DIFF: f64 = 1e-6;
/// Proptest cases per property.
pub const CASES: u32 = 10_000;

/// Proptest settings: [`CASES`] cases, no regression files.
pub fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

pub fn iiwa() -> SerialChain {
    SerialChain::from_urdf_file(data("iiwa14.urdf"), None).expect("iiwa14.urdf loads")
}

/// A strategy for joint vectors uniformly inside an arm's limits (continuous joints in [-π, π]).
pub fn in_limits<K: Kinematics>(arm: &K) -> Vec<std::ops::RangeInclusive<f64>> {
    arm.joints()
        .iter()
        .map(|j| {
            let lo = j.limits.lower.max(-std::f64::consts::PI);
            let hi = j.limits.upper.min(std::f64::consts::PI);
            lo..=hi
        })
        .collect()
}

/// Largest absolute difference of two poses' translations and rotation matrices.
pub fn pose_diff(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    let dt = (a.translation.vector - b.translation.vector).amax();
    let dr = (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
        .amax();
    dt.max(dr)
}

/// Central finite-difference Jacobian (linear rows from positions, angular rows from rotations).
pub fn numeric_jacobian(arm: &impl Kinematics, q: &[f64]) -> Matrix6xX<f64> {
    let h = 1e-6;
    let mut j = Matrix6xX::zeros(q.len());
    for i in 0..q.len() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let tp = arm.fk_pose_unchecked(&qp);
        let tm = arm.fk_pose_unchecked(&qm);
        let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        for r in 0..3 {
            j[(r, i)] = v[r];
            j[(r + 3, i)] = w[r];
        }
    }
    j
}
