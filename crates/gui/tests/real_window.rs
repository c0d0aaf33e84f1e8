//! The real window under Xvfb: `rprkin-gui --screenshot` opens it on a
//! virtual X display, draws until the arm is shown, saves the whole window
//! and exits 0; the PNG must show the arm, not a blank or black window.
//!
//! Needs `xvfb-run` (Debian's `xvfb`; `./test.sh` installs it as root and
//! then sets `RPRKIN_REQUIRE_XVFB=1`, which turns a missing `xvfb-run` into
//! a failure instead of a skip).
#![allow(clippy::panic)] // test helpers fail loudly

use std::path::Path;
use std::process::Command;

fn have_xvfb() -> bool {
    let found = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found && std::env::var_os("RPRKIN_REQUIRE_XVFB").is_some() {
        panic!("RPRKIN_REQUIRE_XVFB is set but xvfb-run is missing");
    }
    if !found {
        eprintln!("skipped: xvfb-run is not installed (apt-get install xvfb)");
    }
    found
}

/// Runs the window under Xvfb in `dir` with `args`, returning its exit status and output.
fn run_window(dir: &str, args: &[&str]) -> std::process::Output {
    Command::new("timeout")
        .current_dir(dir)
        .arg("120")
        .args(["xvfb-run", "-a", "-s", "-screen 0 1400x900x24"])
        .arg(env!("CARGO_BIN_EXE_rprkin-gui"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("running xvfb-run: {e}"))
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = dec.read_info().unwrap_or_else(|e| panic!("{e}"));
    let mut buf = vec![0; reader.output_buffer_size().unwrap_or(0)];
    let info = reader
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{e}"));
    buf.truncate(info.buffer_size());
    assert_eq!(
        info.color_type,
        png::ColorType::Rgba,
        "screenshots are RGBA"
    );
    (info.width, info.height, buf)
}

/// In the right two thirds of the window (the 3-D view): strongly coloured
/// pixels (the arm's links, the axes) and light background pixels.
fn view_pixels(width: u32, rgba: &[u8]) -> (usize, usize) {
    let x0 = (width / 3) as usize;
    let mut coloured = 0;
    let mut light = 0;
    for (k, p) in rgba.chunks_exact(4).enumerate() {
        if k % (width as usize) < x0 {
            continue;
        }
        let (hi, lo) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
        if hi - lo > 80 {
            coloured += 1;
        } else if lo > 200 {
            light += 1;
        }
    }
    (coloured, light)
}

/// The argument lists of the README's `cargo run --release -p rprkin-gui` commands.
fn readme_commands() -> Vec<Vec<String>> {
    let readme = include_str!("../../../README.md");
    let block = readme
        .split("## The window")
        .nth(1)
        .and_then(|s| s.split("```sh").nth(1))
        .and_then(|s| s.split("```").next())
        .unwrap_or_else(|| panic!("README has no window commands"));
    block
        .lines()
        .filter_map(|l| l.trim().strip_prefix("cargo run --release -p rprkin-gui"))
        .map(|rest| {
            let rest = rest.split('#').next().unwrap_or("").trim();
            let rest = rest.strip_prefix("--").unwrap_or(rest);
            rest.split_whitespace().map(str::to_owned).collect()
        })
        .collect()
}

#[test]
fn the_readmes_window_commands_open_under_xvfb_and_show_the_arm() {
    if !have_xvfb() {
        return;
    }
    let commands = readme_commands();
    assert!(commands.len() >= 3, "{commands:?}");
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    for (k, args) in commands.iter().enumerate() {
        let shot = dir.path().join(format!("window{k}.png"));
        let mut all: Vec<String> = args.clone();
        all.extend(["--screenshot".into(), shot.display().to_string()]);
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        let out = run_window(root, &all);
        let log = format!(
            "{args:?}\nstdout: {}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "exit {:?}\n{log}", out.status);
        let (w, h, rgba) = read_png(&shot);
        assert_eq!((w, h), (1280, 720), "window size\n{log}");
        let (coloured, light) = view_pixels(w, &rgba);
        assert!(
            coloured > 1500,
            "the view shows no arm ({coloured} coloured pixels)\n{log}"
        );
        assert!(
            light > (w * h / 4) as usize,
            "the view's background is missing ({light} light pixels)\n{log}"
        );
    }
}

#[test]
fn a_bad_urdf_is_a_message_and_a_non_zero_exit_not_a_window() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let bad = dir.path().join("bad.urdf");
    std::fs::write(
        &bad,
        "<robot name=\"r\"><link name=\"a\"/><joint name=\"j\"",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(env!("CARGO_BIN_EXE_rprkin-gui"))
        .args(["--urdf", &bad.display().to_string()])
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("rprkin-gui: ") && err.contains("bad.urdf"),
        "{err}"
    );
}

#[test]
fn without_a_display_it_says_what_it_needs() {
    let out = Command::new(env!("CARGO_BIN_EXE_rprkin-gui"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot open the window") && err.contains("xvfb-run"),
        "{err}"
    );
}
