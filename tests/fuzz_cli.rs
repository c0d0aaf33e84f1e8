//! Random command lines — numbers of every sign and size, units, missing and
//! extra values, unknown options — and random mutations of a real URDF never
//! crash the program: every run exits 0, 1 or 2, and a failure says why.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::process::Command;

use rand::{Rng, RngExt as _, SeedableRng};

const NUMBERS: [&str; 22] = [
    "0",
    "1",
    "-1",
    "2.5",
    "-2.5",
    "90",
    "-180",
    "180.0000001",
    "1e-300",
    "-1e-300",
    "1e300",
    "inf",
    "-inf",
    "nan",
    "NaN",
    "abc",
    "",
    "1,2",
    "0,1,0",
    "0,1",
    "0,1,0,0",
    "-0",
];
const OPTIONS: [&str; 26] = [
    "--arm",
    "--urdf",
    "--tip",
    "--radians",
    "--from-joints",
    "--to-joints",
    "--from-point",
    "--to-point",
    "--from-pitch",
    "--to-pitch",
    "--path",
    "--profile",
    "--max-velocity",
    "--max-acceleration",
    "--frames",
    "--duration",
    "--fps",
    "--size",
    "--no-gif",
    "--no-mcap",
    "--json",
    "--joints",
    "--point",
    "--pitch",
    "--current",
    "--samples",
];
const WORDS: [&str; 12] = [
    "rpr",
    "arm4",
    "scara",
    "joint",
    "cartesian",
    "linear",
    "quintic",
    "trapezoidal",
    "64x48",
    "0x0",
    "99999x1",
    "--",
];

fn pick<'a>(rng: &mut impl Rng, from: &[&'a str]) -> &'a str {
    from[rng.random_range(0..from.len())]
}

fn random_args(rng: &mut impl Rng) -> Vec<String> {
    let sub = pick(
        rng,
        &[
            "animate",
            "fk",
            "ik",
            "validate",
            "workspace",
            "urdf",
            "bogus",
        ],
    );
    let mut args = vec![sub.to_owned()];
    for _ in 0..rng.random_range(0..7) {
        args.push(pick(rng, &OPTIONS).to_owned());
        if rng.random_bool(0.85) {
            let value = if rng.random_bool(0.7) {
                pick(rng, &NUMBERS)
            } else {
                pick(rng, &WORDS)
            };
            args.push(value.to_owned());
        }
    }
    // Keep runs quick and off the GPU: no pictures.
    if sub == "animate" || sub == "workspace" {
        args.push("--no-render".into());
    }
    args
}

#[test]
fn random_command_lines_exit_0_1_or_2_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
    for case in 0..250 {
        let args = random_args(&mut rng);
        let out = Command::new(env!("CARGO_BIN_EXE_rprkin"))
            .args(&args)
            .current_dir(tmp.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "case {case} {args:?}: exit {code:?}: {err}"
        );
        assert!(!err.contains("panicked"), "case {case} {args:?}: {err}");
        if code != Some(0) {
            assert!(err.starts_with("rprkin: "), "case {case} {args:?}: {err:?}");
        }
    }
}

#[test]
fn mutated_urdfs_are_errors_never_crashes() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("crates/kin/tests/data/ur5.urdf")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.urdf");
    let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
    let junk = [
        "<", ">", "\"", "-1e999", "nan", "</joint>", "<limit/>", "\u{feff}", "0 0",
    ];
    for case in 0..120 {
        let mut bytes = text.clone().into_bytes();
        for _ in 0..rng.random_range(1..6) {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..3) {
                0 => {
                    let end = (at + rng.random_range(1..40)).min(bytes.len());
                    bytes.drain(at..end);
                }
                1 => {
                    let j = pick(&mut rng, &junk);
                    bytes.splice(at..at, j.bytes());
                }
                _ => bytes[at] = rng.random_range(0..=255u8),
            }
        }
        std::fs::write(&path, &bytes).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_rprkin"))
            .args([
                "fk",
                "--urdf",
                path.to_str().unwrap(),
                "--joints",
                "0,0,0,0,0,0",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(0..=2)),
            "case {case}: {:?}: {err}",
            out.status
        );
        assert!(!err.contains("panicked"), "case {case}: {err}");
    }
}
