//! Runs every `rprkin …` command of the README's shell block (in a temporary
//! folder, so their outputs land there) and checks that each succeeds; the
//! last frame of each rendered animation goes into a contact sheet
//! (`CARGO_TARGET_TMPDIR/contact-sheet.png`, and `docs/contact-sheet.png`
//! with `RPRKIN_UPDATE_DOCS=1`).

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use std::path::{Path, PathBuf};
use std::process::Command;

use rprkin_render::{Image, PngCompression};

/// A contact-sheet tile: a frame at half size with a caption band below.
const TILE: (u32, u32) = (320, 240);
/// Height of the caption band under each tile, pixels (three lines).
const CAPTION: u32 = 44;
/// White space between tiles, pixels.
const GAP: u32 = 8;
/// Caption characters per line (11-pixel mono text across a tile).
const CAPTION_CHARS: usize = 46;
/// Tiles per row of the contact sheet.
const COLUMNS: u32 = 3;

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
    let mut tiles = Vec::new();
    let update_docs = std::env::var_os("RPRKIN_UPDATE_DOCS").is_some();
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
            // Keep the test quick: a few frames (where the command does not fix the duration), no GIF;
            // the docs' contact sheet gets the commands' own frame counts (smooth tool paths).
            if !args.iter().any(|a| a == "--duration") && !update_docs {
                args.extend(["--frames", "4"].map(String::from));
            }
            args.push("--no-gif".into());
            args.extend(["--out".into(), format!("sheet/{ran}")]);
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
        if args[0] == "animate" && !args.iter().any(|a| a == "--no-render") {
            tiles.push((last_frame(&tmp.path().join(format!("sheet/{ran}"))), line));
        }
        ran += 1;
    }
    contact_sheet(&root, &tiles, update_docs);
    assert!(ran >= 10, "only {ran} commands found");
    assert!(tmp.path().join("arm4.urdf").is_file());
    assert!(tmp.path().join("out/workspace.png").is_file());
}

/// The last PNG frame an animation wrote into `dir` (its `NAME_frames` folder).
fn last_frame(dir: &Path) -> Image {
    let frames = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.is_dir() && p.to_string_lossy().ends_with("_frames"))
        .unwrap_or_else(|| panic!("no frames folder in {}", dir.display()));
    let mut names: Vec<PathBuf> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    Image::load_png(names.last().unwrap()).unwrap()
}

/// The README's animations side by side: each one's last frame at half size
/// with its command below; every tile must show something besides the background.
fn contact_sheet(root: &Path, tiles: &[(Image, &str)], update_docs: bool) {
    assert!(tiles.len() >= 6, "only {} rendered animations", tiles.len());
    let rows = (tiles.len() as u32).div_ceil(COLUMNS);
    let (tw, th) = (TILE.0 + GAP, TILE.1 + CAPTION);
    let (width, height) = (tw * COLUMNS - GAP, th * rows);
    let mut sheet = Image {
        width,
        height,
        rgba: [255u8; 4].repeat((width * height) as usize),
    };
    for (k, (frame, line)) in tiles.iter().enumerate() {
        assert_eq!(
            (frame.width, frame.height),
            (2 * TILE.0, 2 * TILE.1),
            "{line}"
        );
        let (x0, y0) = ((k as u32 % COLUMNS) * tw, (k as u32 / COLUMNS) * th);
        let background = &frame.rgba[..4];
        let mut drawn = 0usize;
        for y in 0..TILE.1 {
            for x in 0..TILE.0 {
                // The mean of each 2 × 2 square, rounded.
                let mut sum = [0u32; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = frame.pixel(2 * x + dx, 2 * y + dy);
                    drawn += usize::from(p != background);
                    for (s, v) in sum.iter_mut().zip(p) {
                        *s += u32::from(v);
                    }
                }
                let i = 4 * ((y0 + y) * sheet.width + x0 + x) as usize;
                for (dst, s) in sheet.rgba[i..i + 4].iter_mut().zip(sum) {
                    *dst = ((s + 2) / 4) as u8;
                }
            }
        }
        assert!(
            drawn > (4 * TILE.0 * TILE.1 / 20) as usize,
            "`{line}`: its last frame is nearly blank"
        );
        // The command without the program's name and the folders of its files.
        let words: Vec<&str> = line
            .split_whitespace()
            .skip(1)
            .map(|w| w.rsplit('/').next().unwrap_or(w))
            .collect();
        let mut text_lines = vec![String::new()];
        for w in words {
            let current = text_lines.last_mut().unwrap();
            if !current.is_empty() && current.len() + 1 + w.len() > CAPTION_CHARS {
                text_lines.push(w.to_owned());
            } else {
                if !current.is_empty() {
                    current.push(' ');
                }
                current.push_str(w);
            }
        }
        assert!(
            text_lines.len() <= 3,
            "`{line}` needs {} caption lines",
            text_lines.len()
        );
        for (n, text) in text_lines.iter().enumerate() {
            let y = (y0 + TILE.1) as f32 + 3.0 + 13.0 * n as f32;
            sheet
                .draw_text(x0 as f32 + 2.0, y, text, 11.0, [40, 40, 48])
                .unwrap();
        }
    }
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("contact-sheet.png");
    sheet.save_png(&out, PngCompression::High).unwrap();
    if update_docs {
        sheet
            .save_png(root.join("docs/contact-sheet.png"), PngCompression::High)
            .unwrap();
    }
}
