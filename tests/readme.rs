//! Runs every `rprkin …` command of the README's shell block (in a temporary
//! folder, so their outputs land there) and checks that each succeeds.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::path::PathBuf;
use std::process::Command;

#[test]
fn readme_commands_run() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let block = readme
        .split("```sh")
        .map(|b| b.split("```").next().unwrap_or(""))
        .find(|b| b.contains("rprkin animate"))
        .expect("a sh block with rprkin commands");
    let tmp = tempfile::tempdir().unwrap();
    let mut ran = 0;
    for line in block
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("rprkin "))
    {
        let mut args: Vec<String> = line
            .split_whitespace()
            .skip(1)
            .map(|a| {
                // Paths in the README are relative to the repository root.
                if a.starts_with("crates/")
                    || a.starts_with("assets/")
                    || a.starts_with("examples/")
                {
                    root.join(a).display().to_string()
                } else {
                    a.to_owned()
                }
            })
            .collect();
        if args.iter().any(|a| a == "--gcode") {
            // A program's timing is its own: solve and record it, render nothing.
            args.push("--no-render".into());
        } else if args[0] == "animate" {
            // Keep the test quick: a few frames (where the command does not fix the duration), no GIF.
            if !args.iter().any(|a| a == "--duration") {
                args.extend(["--frames", "4"].map(String::from));
            }
            args.push("--no-gif".into());
        }
        if args[0] == "workspace" {
            args.extend(["--samples", "200"].map(String::from));
        }
        let out = Command::new(env!("CARGO_BIN_EXE_rprkin"))
            .args(&args)
            .current_dir(tmp.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "`{line}` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 10, "only {ran} commands found");
    assert!(tmp.path().join("arm4.urdf").is_file());
    assert!(tmp.path().join("out/workspace.png").is_file());
}
