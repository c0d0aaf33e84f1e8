//! End-to-end tests of the `rprkin` binary: forward and inverse mode on both arms
//! and a URDF arm, the other subcommands, and every kind of invalid input (exit
//! status 2, a message naming what was wrong, nothing written).

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rprkin(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rprkin"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn ok_json(args: &[&str], cwd: &Path) -> serde_json::Value {
    let out = rprkin(args, cwd);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
}

fn data(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("crates/kin/tests/data")
        .join(name)
        .display()
        .to_string()
}

/// Every file under `dir` with its length and modification time.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, std::time::SystemTime)> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            }
            out.insert(e.path(), (m.len(), m.modified().unwrap()));
        }
    }
    out
}

#[test]
fn forward_mode_rpr_writes_frames_gif_and_mcap() {
    let tmp = tempfile::tempdir().unwrap();
    let v = ok_json(
        &[
            "animate",
            "--arm",
            "rpr",
            "--from-joints",
            "0,1,0",
            "--to-joints",
            "90,2,30",
            "--frames",
            "5",
            "--json",
        ],
        tmp.path(),
    );
    assert_eq!(v["samples"], 5);
    assert_eq!(v["motion"]["mode"], "forward");
    let q_end: Vec<f64> = serde_json::from_value(v["q_end"].clone()).unwrap();
    assert!(
        (q_end[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && (q_end[1] - 2.0).abs() < 1e-12
    );
    let out = tmp.path().join("out");
    let frames: Vec<_> = std::fs::read_dir(out.join("rpr_frames")).unwrap().collect();
    assert_eq!(frames.len(), 5);
    assert!(out.join("rpr.gif").is_file() && out.join("rpr.mcap").is_file());
}

#[test]
fn inverse_mode_arm4_and_cartesian_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let v = ok_json(
        &[
            "animate",
            "--arm",
            "arm4",
            "--from-point",
            "0.35,0,0.25",
            "--to-point",
            "0.1,0.3,0.35",
            "--to-pitch",
            "20",
            "--path",
            "cartesian",
            "--frames",
            "6",
            "--no-gif",
            "--out",
            "o",
            "--json",
        ],
        tmp.path(),
    );
    assert_eq!(v["motion"]["mode"], "inverse");
    let q_end: Vec<f64> = serde_json::from_value(v["q_end"].clone()).unwrap();
    assert!((q_end[1] + q_end[2] + q_end[3] - 20f64.to_radians()).abs() < 1e-9);
    assert!(tmp.path().join("o/arm4.mcap").is_file());
    assert!(!tmp.path().join("o/arm4.gif").exists());
    assert_eq!(
        std::fs::read_dir(tmp.path().join("o/arm4_frames"))
            .unwrap()
            .count(),
        6
    );
}

#[test]
fn trapezoidal_motion_defaults_to_the_shortest_synchronised_time() {
    let tmp = tempfile::tempdir().unwrap();
    // The default motion: theta_a 90°, s_a 0.6 m, theta_b 36.87°. At 60°/s and 120°/s², theta_a
    // is the slowest joint: 90/60 + 60/120 = 2.0 s (s_a 1.283 s, theta_b 1.114 s).
    let v = ok_json(
        &[
            "animate",
            "--profile",
            "trapezoidal",
            "--max-velocity",
            "60,0.8,60",
            "--max-acceleration",
            "120,1.5,120",
            "--no-render",
            "--json",
        ],
        tmp.path(),
    );
    assert!(
        (v["duration_s"].as_f64().unwrap() - 2.0).abs() < 1e-9,
        "{v}"
    );
    assert_eq!(v["samples"], 61);
    let q_end: Vec<f64> = serde_json::from_value(v["q_end"].clone()).unwrap();
    assert!((q_end[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn a_urdf_arm_animates_in_both_modes() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = data("iiwa14.urdf");
    let v = ok_json(
        &[
            "animate",
            "--urdf",
            &urdf,
            "--from-joints",
            "0,0,0,0,0,0,0",
            "--to-joints",
            "30,30,0,-60,0,30,0",
            "--frames",
            "4",
            "--json",
        ],
        tmp.path(),
    );
    assert_eq!(v["arm"], "iiwa14");
    assert!(tmp.path().join("out/iiwa14.mcap").is_file());
    let v = ok_json(
        &[
            "animate",
            "--urdf",
            &urdf,
            "--from-point",
            "0.4,0,0.8",
            "--to-point",
            "0.3,0.3,0.6",
            "--path",
            "cartesian",
            "--frames",
            "4",
            "--no-render",
            "--json",
        ],
        tmp.path(),
    );
    assert_eq!(v["samples"], 4);
}

#[test]
fn fk_ik_validate_urdf_workspace() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let fk = ok_json(&["fk", "--arm", "rpr", "--joints", "90,1,0", "--json"], p);
    let c: Vec<f64> = serde_json::from_value(fk["tool_point"].clone()).unwrap();
    assert!(c[0].abs() < 1e-12 && (c[1] - 1.5).abs() < 1e-12 && (c[2] - 1.5).abs() < 1e-12);
    assert_eq!(fk["frames"].as_array().unwrap().len(), 5);

    let ik = ok_json(&["ik", "--arm", "rpr", "--point", "0,1.5,1.5", "--json"], p);
    let sols: Vec<Vec<f64>> = serde_json::from_value(ik["solutions"].clone()).unwrap();
    assert!(!sols.is_empty());
    let arm4 = ok_json(
        &[
            "ik",
            "--arm",
            "arm4",
            "--point",
            "-0.35,0,0.2",
            "--pitch",
            "0",
            "--json",
        ],
        p,
    );
    assert!(!arm4["solutions"].as_array().unwrap().is_empty());

    assert_eq!(
        ok_json(
            &[
                "validate", "--arm", "arm4", "--joints", "0,90,0,0", "--json"
            ],
            p
        )["valid"],
        true
    );

    let out = rprkin(&["urdf", "--arm", "arm4"], p);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let chain = rprkin_kin::SerialChain::from_urdf_str(&text, None).unwrap();
    assert_eq!(rprkin_kin::Kinematics::dof(&chain), 4);

    let ws = ok_json(
        &[
            "workspace",
            "--arm",
            "rpr",
            "--samples",
            "300",
            "--out",
            "ws.png",
            "--json",
        ],
        p,
    );
    assert_eq!(ws["sampled"]["min"][2], ws["closed_form"]["min"][2]);
    assert_eq!(ws["sampled"]["max"][2], ws["closed_form"]["max"][2]);
    assert!((ws["sampled"]["min"][2].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!(p.join("ws.png").is_file());

    let help = rprkin(&["animate", "--help"], p);
    assert!(String::from_utf8_lossy(&help.stdout).contains("degrees for revolute joints"));
}

#[test]
fn invalid_input_exits_2_names_the_problem_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    // An earlier run's output, which must survive every failed run below.
    let first = rprkin(&["animate", "--frames", "3"], p);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = snapshot(&p.join("out"));
    let bad_urdf = p.join("bad.urdf");
    std::fs::write(
        &bad_urdf,
        "<robot name=\"r\">\n  <link name=\"a\">\n</robot>\n",
    )
    .unwrap();
    let bad_urdf = bad_urdf.display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["animate", "--from-joints", "0,3,0", "--to-joints", "0,1,0"],
            "joint \"s_a\" (index 1) = 3.000 m outside [0.000, 2.500] m",
        ),
        (
            vec![
                "animate",
                "--from-point",
                "1,0,2.5",
                "--to-point",
                "1.5,0,1.5",
            ],
            "is unreachable: 0.500000 m outside the workspace",
        ),
        (
            vec![
                "animate",
                "--from-point",
                "2.9,0,1.5",
                "--to-point",
                "-2.9,0,1.5",
                "--path",
                "cartesian",
            ],
            "has no solution inside the joint limits: the nearest branch needs joint \"s_a\"",
        ),
        (
            vec![
                "animate",
                "--from-joints",
                "0,abc,0",
                "--to-joints",
                "0,1,0",
            ],
            "invalid value 'abc' for '--from-joints",
        ),
        (
            vec!["animate", "--arm", "scara"],
            "invalid value 'scara' for '--arm",
        ),
        (
            vec![
                "animate",
                "--urdf",
                &bad_urdf,
                "--from-joints",
                "0",
                "--to-joints",
                "1",
            ],
            "bad.urdf line 3: malformed XML",
        ),
        (
            vec!["animate", "--frames", "1"],
            "frames = 1 is invalid: a motion needs 2 to 100000 samples",
        ),
        (vec!["animate", "--size", "0x480"], "each side must be 1 to"),
        (
            vec!["validate", "--arm", "arm4", "--joints", "0,200,0,0"],
            "joint \"t2\" (index 1) = 200.000° outside [0.000°, 180.000°]",
        ),
        (
            vec!["fk", "--arm", "rpr", "--joints", "1,2"],
            "--joints has 2 values, the arm has 3 joints",
        ),
    ];
    for (args, needle) in cases {
        let out = rprkin(&args, p);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(
            out.stdout.is_empty(),
            "{args:?} printed {}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert_eq!(snapshot(&p.join("out")), before, "{args:?} changed out/");
    }
    // Nothing temporary is left either.
    let names: Vec<_> = std::fs::read_dir(p.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn messages_speak_the_users_units_and_options_that_do_not_apply_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // Degrees in, degrees out, with the digits that show the excess.
        (
            vec!["fk", "--arm", "rpr", "--joints", "180.0000001,1,0"],
            "180.0000001° outside [-180.0000000°, 180.0000000°]",
        ),
        (
            vec!["validate", "--arm", "rpr", "--joints", "0,2.500001,0"],
            "2.500001 m outside [0.000000, 2.500000] m",
        ),
        (
            vec![
                "validate",
                "--arm",
                "rpr",
                "--radians",
                "--joints",
                "0,1,1.7",
            ],
            "1.700 rad outside [-1.571, 1.571] rad",
        ),
        // Negative numbers are values, not flags.
        (vec!["animate", "--fps", "-1"], "fps = -1 is invalid"),
        (vec!["animate", "--fps", "1e-300"], "fps = 0.000"),
        (
            vec!["animate", "--duration", "-1"],
            "duration = -1 is invalid",
        ),
        (
            vec!["animate", "--duration", "0.01"],
            "duration = 0.01 is invalid",
        ),
        (
            vec!["animate", "--frames", "-3"],
            "--frames -3 must be a whole number",
        ),
        (
            vec![
                "animate",
                "--profile",
                "trapezoidal",
                "--max-velocity",
                "-60,1,60",
                "--max-acceleration",
                "1,1,1",
            ],
            "max_velocity",
        ),
        // Options that do not apply.
        (
            vec!["ik", "--arm", "rpr", "--point", "1,1,1.5", "--pitch", "30"],
            "takes a position (no pitch, no orientation) as an IK target",
        ),
        (
            vec![
                "animate",
                "--from-point",
                "1.5,0,1.5",
                "--to-point",
                "0,2,1.2",
                "--from-pitch",
                "10",
            ],
            "has no tool pitch",
        ),
        (
            vec!["animate", "--max-velocity", "1,1,1"],
            "only the trapezoidal profile takes limits",
        ),
        (
            vec!["animate", "--no-render", "--no-mcap"],
            "nothing to write",
        ),
    ];
    for (args, needle) in cases {
        let out = rprkin(&args, p);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    }
    assert!(!p.join("out").exists(), "an invalid run wrote out/");
}

#[test]
fn json_errors_are_json_on_stdout() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let out = rprkin(&["fk", "--arm", "rpr", "--joints", "0,3,0", "--json"], p);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let e = &v["error"];
    assert_eq!(e["kind"], "joint_limit");
    assert_eq!(e["joint"], "s_a");
    assert_eq!(
        (e["index"].as_u64(), e["value"].as_f64()),
        (Some(1), Some(3.0))
    );
    assert_eq!(
        (e["upper"].as_f64(), e["unit"].as_str()),
        (Some(2.5), Some("m"))
    );
    let out = rprkin(
        &["validate", "--arm", "rpr", "--joints", "0,1,100", "--json"],
        p,
    );
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["valid"], false);
    assert_eq!(v["error"]["joint"], "theta_b");
    assert_eq!(v["error"]["unit"], "°");
    assert_eq!(v["units"]["revolute"], "rad");
    let out = rprkin(&["animate", "--frames", "1", "--json"], p);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["error"]["kind"], "invalid_option");
    assert_eq!(v["error"]["option"], "frames");
    let out = rprkin(&["animate", "--arm", "scara", "--json"], p);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["error"]["kind"], "usage");
}

#[test]
fn messages_about_huge_robots_stay_short() {
    let dir = tempfile::tempdir().unwrap();
    let mut xml = String::from("<robot name=\"long\"><link name=\"l0\"/>\n");
    for k in 0..20_000 {
        xml.push_str(&format!(
            "<link name=\"l{}\"/><joint name=\"joint_number_{k}\" type=\"revolute\"><parent link=\"l{k}\"/><child link=\"l{}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\"/></joint>\n",
            k + 1,
            k + 1
        ));
    }
    xml.push_str("</robot>\n");
    let urdf = dir.path().join("long.urdf");
    std::fs::write(&urdf, xml).unwrap();
    let u = urdf.to_str().unwrap();
    for args in [
        vec!["fk", "--urdf", u, "--joints", "0"],
        vec!["fk", "--urdf", u, "--tip", "nowhere", "--joints", "0"],
    ] {
        let out = rprkin(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.len() < 1500, "{} bytes: {}", err.len(), &err[..200]);
        assert!(
            err.contains("more") || err.contains("the usual tips: l20000"),
            "{err}"
        );
    }
}

#[test]
fn bad_views_and_zooms_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (args, words) in [
        (
            vec!["animate", "--view", "sideways"],
            "view \"sideways\" is not one of",
        ),
        (vec!["animate", "--view", "10,95"], "within ±89°"),
        (
            vec!["animate", "--zoom", "0"],
            "--zoom 0 must lie in [0.1, 10]",
        ),
        (
            vec!["animate", "--msaa", "2"],
            "invalid value '2' for '--msaa <MSAA>'",
        ),
        (
            vec!["animate", "--devices", "3"],
            "invalid value '3' for '--devices <DEVICES>'",
        ),
    ] {
        let out = rprkin(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(words),
            "{args:?}"
        );
        assert!(!dir.path().join("out").exists());
    }
}

/// Whether ffmpeg runs here; `RPRKIN_REQUIRE_FFMPEG=1` (set by `./test.sh`,
/// which installs it as root) makes its absence a failure, not a skip.
fn ffmpeg_here() -> bool {
    let found = Command::new("ffprobe")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found || std::env::var_os("RPRKIN_REQUIRE_FFMPEG").is_none(),
        "RPRKIN_REQUIRE_FFMPEG is set but ffmpeg/ffprobe do not run"
    );
    found
}

#[test]
fn videos_have_every_frame_at_the_exact_rate_and_need_ffmpeg() {
    let dir = tempfile::tempdir().unwrap();
    // Without ffmpeg on the PATH: exit 1, how to get it, nothing written.
    let out = Command::new(env!("CARGO_BIN_EXE_rprkin"))
        .args(["animate", "--video", "mp4", "--out", "out"])
        .env("PATH", "/nonexistent")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("apt-get install ffmpeg"));
    assert!(!dir.path().join("out").exists());
    let out = rprkin(&["animate", "--video", "avi"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    if !ffmpeg_here() {
        eprintln!("ffmpeg is not installed here: the video itself is not checked");
        return;
    }
    for (format, fps, frames) in [("mp4", "25", "12"), ("webm", "24", "9")] {
        let out = rprkin(
            &[
                "animate", "--video", format, "--fps", fps, "--frames", frames, "--no-gif",
                "--out", format,
            ],
            dir.path(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let file = dir.path().join(format).join(format!("rpr.{format}"));
        let probe = Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=nb_read_frames,r_frame_rate,width,height",
                "-of",
                "csv=p=0",
            ])
            .arg(&file)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&probe.stdout);
        assert_eq!(text.trim(), format!("640,480,{fps}/1,{frames}"), "{format}");
    }
}

#[test]
fn gcode_programs_animate_and_bad_ones_name_their_line() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/gcode");
    let circle = examples.join("circle.nc").display().to_string();
    let v = ok_json(
        &[
            "animate",
            "--arm",
            "arm4",
            "--gcode",
            &circle,
            "--no-render",
            "--pitch",
            "-10",
            "--json",
        ],
        p,
    );
    assert_eq!(v["gcode"]["moves"], 2);
    let length = v["gcode"]["length_m"].as_f64().unwrap();
    // The G0 to the circle's left side (20 mm) and the circle of radius 20 mm.
    assert!(
        (length - (0.02 + std::f64::consts::TAU * 0.02)).abs() < 1e-12,
        "{length}"
    );
    assert!(p.join("out/arm4.mcap").is_file());
    // The first unreachable block, by file, line and column, with why; nothing written.
    std::fs::write(p.join("far.nc"), "G21\nG1 X10 F600\n  G1 X2000 Y0\n").unwrap();
    let out = rprkin(
        &[
            "animate", "--arm", "rpr", "--gcode", "far.nc", "--out", "far",
        ],
        p,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("rprkin: far.nc:3:3: the tool point"),
        "{err}"
    );
    assert!(err.contains("(block `G1 X2000 Y0`)"), "{err}");
    assert!(!p.join("far").exists());
    let out = rprkin(
        &["animate", "--arm", "rpr", "--gcode", "far.nc", "--json"],
        p,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["error"]["kind"], "gcode");
    assert_eq!(v["error"]["line"], 3);
    assert_eq!(v["error"]["column"], 3);
    // Options that do not apply to a program are refused, not ignored.
    let out = rprkin(&["animate", "--gcode", &circle, "--frames", "10"], p);
    assert_eq!(out.status.code(), Some(2));
    let out = rprkin(
        &[
            "animate", "--arm", "rpr", "--gcode", &circle, "--pitch", "5",
        ],
        p,
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no tool pitch"));
}

#[test]
fn gcode_under_joint_limits_slows_down_and_says_where() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let star = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples/gcode/star.nc")
        .display()
        .to_string();
    let args = |extra: &[&'static str]| -> Vec<String> {
        ["animate", "--arm", "arm4", "--no-render", "--gcode", &star]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    let run = |a: Vec<String>| rprkin(&a.iter().map(String::as_str).collect::<Vec<_>>(), p);
    let json = |a: Vec<String>| -> serde_json::Value {
        let out = run(a);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let free = json(args(&["--json"]));
    let limited = json(args(&[
        "--max-velocity",
        "10,10,10,10",
        "--max-acceleration",
        "20,20,20,20",
        "--json",
    ]));
    let (g0, g) = (&free["gcode"], &limited["gcode"]);
    assert_eq!(g0["slowdowns"].as_array().unwrap().len(), 0);
    assert_eq!(g0["duration_s"], g0["programmed_duration_s"]);
    let slowed = g["slowdowns"].as_array().unwrap();
    assert!(!slowed.is_empty());
    assert!(g["duration_s"].as_f64().unwrap() > g["programmed_duration_s"].as_f64().unwrap());
    for s in slowed {
        assert!(s["actual_s"].as_f64().unwrap() > s["programmed_s"].as_f64().unwrap());
        assert!(
            ["t1", "t2", "t3", "t4"].contains(&s["joint"].as_str().unwrap()),
            "{s}"
        );
        assert!(
            ["velocity", "acceleration"].contains(&s["limit"].as_str().unwrap()),
            "{s}"
        );
    }
    assert!(g["slowest"]["line"].as_u64().is_some());
    // The plain summary says so too; limits are one a joint, in degrees.
    let out = run(args(&["--max-velocity", "10,10,10,10"]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("the joints' limits slowed"), "{text}");
    assert!(text.contains("slowest move: line"), "{text}");
    let out = run(args(&["--max-velocity", "10,10"]));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-velocity has 2 values"));
}

#[test]
fn frames_drawn_on_one_device_or_two_are_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut sets = Vec::new();
    for devices in ["1", "2"] {
        let out = format!("on{devices}");
        let args = [
            "animate",
            "--frames",
            "20",
            "--size",
            "96x72",
            "--no-mcap",
            "--no-plot",
            "--devices",
            devices,
            "--out",
            &out,
            "--json",
        ];
        let run = rprkin(&args, dir.path());
        assert!(
            run.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(report["devices"].to_string(), devices, "{report}");
        let mut files: Vec<_> = std::fs::read_dir(dir.path().join(&out).join("rpr_frames"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        files.push(dir.path().join(&out).join("rpr.gif"));
        sets.push(
            files
                .iter()
                .map(|f| std::fs::read(f).unwrap())
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(sets[0].len(), 21);
    assert!(sets[0] == sets[1], "one device and two wrote other files");
}
