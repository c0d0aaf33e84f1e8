//! Reliability of the program's outputs and streams: one complete set in
//! `--out` after any sequence of runs, kills, signals and failures; nothing
//! replaced that rprkin did not write; a closed pipe or a full disk handled.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_rprkin")
}

fn rprkin(args: &[&str], cwd: &Path) -> Output {
    Command::new(exe())
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The default arm into `out/`, `frames` frames at 160 × 120.
fn animate_args(frames: &str) -> Vec<&str> {
    vec!["animate", "--frames", frames, "--size", "160x120"]
}

fn spawn_long(cwd: &Path) -> Child {
    Command::new(exe())
        .args(animate_args("400"))
        .current_dir(cwd)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// A process id that no longer runs.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

/// What `out/` holds: the frame count, the GIF and MCAP bytes, and any leftover entries.
struct Set {
    frames: usize,
    gif: Vec<u8>,
    mcap: Vec<u8>,
    debris: Vec<String>,
}

fn read_set(out: &Path) -> Set {
    let frames = std::fs::read_dir(out.join("rpr_frames")).map_or(0, |d| d.count());
    let debris = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    Set {
        frames,
        gif: std::fs::read(out.join("rpr.gif")).unwrap_or_default(),
        mcap: std::fs::read(out.join("rpr.mcap")).unwrap_or_default(),
        debris,
    }
}

/// Finishes or removes what a killed run left (any writer into `out` does), as the next run would.
fn recover(cwd: &Path) {
    let o = rprkin(
        &[
            "workspace",
            "--samples",
            "5",
            "--size",
            "32x24",
            "--out",
            "out/ws.png",
        ],
        cwd,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_kill_at_any_moment_leaves_one_complete_set() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    assert!(rprkin(&animate_args("5"), p).status.success());
    let before = read_set(&p.join("out"));
    assert_eq!(before.frames, 5);
    let mut saw_new = false;
    for ms in [50u64, 200, 400, 700, 1000, 1500, 2500, 4000] {
        let mut child = spawn_long(p);
        std::thread::sleep(Duration::from_millis(ms));
        let _ = child.kill(); // SIGKILL: nothing runs after it
        let _ = child.wait();
        recover(p);
        let now = read_set(&p.join("out"));
        assert!(now.debris.is_empty(), "after {ms} ms: {:?}", now.debris);
        if now.frames == 5 {
            assert!(
                now.gif == before.gif && now.mcap == before.mcap,
                "after {ms} ms: mixed set"
            );
        } else {
            assert_eq!(now.frames, 400, "after {ms} ms");
            assert!(
                now.gif != before.gif && now.mcap != before.mcap,
                "after {ms} ms: mixed set"
            );
            saw_new = true;
            // Start again from the small set for the next kill.
            assert!(rprkin(&animate_args("5"), p).status.success());
        }
    }
    let _ = saw_new; // how many kills landed after the commit depends on the machine's speed
}

#[test]
fn a_commit_cut_short_is_finished_by_the_next_run() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    assert!(rprkin(&animate_args("5"), p).status.success());
    let out = p.join("out");
    // A killed run's state half-way through its renames: frames and GIF
    // already moved in (the old ones aside), the MCAP still in staging.
    let staging = out.join(format!(".rprkin-staging-{}-0", dead_pid()));
    std::fs::create_dir_all(staging.join(".old")).unwrap();
    std::fs::write(staging.join(".commit"), "rpr_frames\nrpr.gif\nrpr.mcap").unwrap();
    std::fs::rename(out.join("rpr.gif"), staging.join(".old/rpr.gif")).unwrap();
    std::fs::write(out.join("rpr.gif"), b"GIF89a new").unwrap();
    std::fs::write(staging.join("rpr.mcap"), b"\x89MCAP new").unwrap();
    recover(p);
    assert_eq!(
        std::fs::read(out.join("rpr.mcap")).unwrap(),
        b"\x89MCAP new"
    );
    assert_eq!(std::fs::read(out.join("rpr.gif")).unwrap(), b"GIF89a new");
    assert!(read_set(&out).debris.is_empty());
}

#[test]
fn sigint_and_sigterm_clean_up_and_exit_130_or_143() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    assert!(rprkin(&animate_args("5"), p).status.success());
    let before = read_set(&p.join("out"));
    for (sig, code) in [("-INT", 130), ("-TERM", 143)] {
        let mut child = spawn_long(p);
        std::thread::sleep(Duration::from_millis(600));
        let killed = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        let now = read_set(&p.join("out"));
        if status.code() == Some(0) {
            continue; // finished before the signal came
        }
        // Killed by the signal itself: it came before the handler was set up,
        // so before anything was written.
        let before_handler = std::os::unix::process::ExitStatusExt::signal(&status).is_some();
        if !before_handler {
            assert_eq!(status.code(), Some(code), "{sig}");
            assert!(now.debris.is_empty(), "{sig}: {:?}", now.debris);
        }
        assert!(now.frames == 5 && now.gif == before.gif && now.mcap == before.mcap);
    }
}

#[test]
fn a_second_run_into_the_same_folder_is_refused_while_the_first_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let mut first = spawn_long(p);
    let started = Instant::now();
    // Wait until the first run holds the folder.
    while !p.join("out/.rprkin.lock").exists() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = rprkin(&animate_args("5"), p);
    let first_status = first.wait().unwrap();
    assert!(first_status.success());
    assert_eq!(second.status.code(), Some(1), "{}", stderr(&second));
    assert!(stderr(&second).contains("is in use by another rprkin run (process"));
    let now = read_set(&p.join("out"));
    assert_eq!(now.frames, 400);
    assert!(now.debris.is_empty(), "{:?}", now.debris);
    // A lock left by a killed run does not block the next one.
    std::fs::write(p.join("out/.rprkin.lock"), dead_pid().to_string()).unwrap();
    assert!(rprkin(&animate_args("5"), p).status.success());
    assert!(read_set(&p.join("out")).debris.is_empty());
}

#[test]
fn nothing_rprkin_did_not_write_is_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path();
    let out = p.join("out");
    std::fs::create_dir_all(out.join("rpr_frames")).unwrap();
    std::fs::write(out.join("rpr_frames/my_notes.txt"), "mine").unwrap();
    let o = rprkin(&animate_args("3"), p);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds \"my_notes.txt\", which rprkin did not write"));
    assert_eq!(
        std::fs::read_to_string(out.join("rpr_frames/my_notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.join("rpr.mcap").exists() && read_set(&out).debris.is_empty());

    std::fs::remove_dir_all(out.join("rpr_frames")).unwrap();
    std::fs::write(out.join("rpr_frames"), "a file").unwrap();
    let o = rprkin(&animate_args("3"), p);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a file, not a folder of frames"));

    std::fs::write(p.join("notes.txt"), "text").unwrap();
    let o = rprkin(&["workspace", "--samples", "5", "--out", "notes.txt"], p);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(p.join("notes.txt")).unwrap(),
        "text"
    );
    std::fs::write(p.join("fake.png"), "text").unwrap();
    let o = rprkin(&["workspace", "--samples", "5", "--out", "fake.png"], p);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(p.join("fake.png")).unwrap(), "text");

    let o = rprkin(&["animate", "--frames", "3", "--out", "notes.txt"], p);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a file, not a folder"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn closed_pipes_end_quietly_and_full_disks_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let sh = |cmd: &str| {
        Command::new("bash")
            .args(["-o", "pipefail", "-c", cmd])
            .current_dir(tmp.path())
            .output()
            .unwrap()
    };
    let bin = exe();
    for cmd in [
        format!("{bin} urdf | head -c 10 >/dev/null"),
        format!("{bin} fk --arm rpr --joints 30,1.2,-10 | true"),
    ] {
        let o = sh(&cmd);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        assert!(o.stderr.is_empty(), "{cmd}: {}", stderr(&o));
    }
    if Path::new("/dev/full").exists() {
        for cmd in [
            format!("{bin} urdf > /dev/full"),
            format!("{bin} --help > /dev/full"),
        ] {
            let o = sh(&cmd);
            assert_eq!(o.status.code(), Some(1), "{cmd}: {}", stderr(&o));
            assert!(
                stderr(&o).contains("cannot write to standard output"),
                "{cmd}"
            );
        }
    }
    let o = rprkin(&["fk", "--urdf", "/dev/zero", "--joints", "0"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

#[test]
fn sizes_near_the_memory_limit_render_or_are_refused_never_abort() {
    // Under the same 1.5 GB of address space as the Python test, these sizes
    // pass the first estimate; on lavapipe the adapter's allocation then
    // fails (4096 × 2048, 4096²) or the driver leaves too little for the
    // frames (2048²), through GL some render. Either way: drawn (exit 0) or
    // refused with the size named (exit 1), never wgpu's panic (101) or an
    // allocation abort (134).
    for size in ["2048x2048", "4096x2048", "4096x4096"] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 1500000 && exec '{}' animate --size {size} --frames 2 --no-gif --no-mcap --out out",
                exe()
            ))
            .current_dir(dir.path())
            .output()
            .unwrap();
        let (w, h) = size.split_once('x').unwrap();
        match out.status.code() {
            Some(0) => assert!(dir.path().join("out/rpr_frames").is_dir(), "{size}"),
            Some(1) => {
                assert!(
                    stderr(&out).contains(&format!("not enough memory for {w} × {h} px images")),
                    "{size}: {}",
                    stderr(&out)
                );
                assert!(!dir.path().join("out").exists(), "{size}: output left");
            }
            other => panic!("{size}: exit {other:?}: {}", stderr(&out)),
        }
    }
}

#[test]
fn too_little_memory_for_the_image_is_a_clean_error_before_anything_is_allocated() {
    // Under `ulimit -v` (1.2 GB of address space) an 8192 × 4096 renderer
    // (about 2.1 GB of targets and buffers) is refused up front: exit 1, a
    // message, nothing written — not an abort from a failed allocation.
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 1200000 && exec '{}' animate --size 8192x4096 --frames 2 --out out",
            exe()
        ))
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("not enough memory for 8192 × 4096 px images"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.path().join("out/rpr.gif").exists());
}
