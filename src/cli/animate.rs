//! `rprkin animate` (and the default run): plan, write, report.

use std::fmt::Write as _;
use std::io::IsTerminal as _;

use rprkin_app::{AnimateReport, animate};
use rprkin_kin::Kinematics;

use super::args::AnimateArgs;
use super::{CliError, emit, emit_json};

/// A progress bar on a terminal; hidden when standard error is not one, or with `--json`.
fn progress_bar(json: bool) -> indicatif::ProgressBar {
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} frames ({per_sec}, {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("rendering");
    bar
}

/// While alive, SIGINT and SIGTERM ask the run to stop (it then cleans up and
/// exits 130 or 143) instead of killing the process mid-write.
pub(super) struct SignalGuard {
    #[cfg(unix)]
    ids: Vec<signal_hook::SigId>,
}

impl SignalGuard {
    pub(super) fn new(cancel: &rprkin_app::Cancel) -> Self {
        #[cfg(unix)]
        {
            use signal_hook::consts::{SIGINT, SIGTERM};
            let ids = [SIGINT, SIGTERM]
                .into_iter()
                .filter_map(|sig| {
                    signal_hook::flag::register_usize(sig, cancel.flag(), sig as usize).ok()
                })
                .collect();
            SignalGuard { ids }
        }
        #[cfg(not(unix))]
        {
            let _ = cancel;
            SignalGuard {}
        }
    }
}

impl Drop for SignalGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

pub(super) fn run(a: &AnimateArgs, json: bool) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    if let Some(file) = &a.gcode {
        return run_gcode(a, &robot, file, json);
    }
    let (motion, out) = a.requests(&robot)?;
    let _signals = SignalGuard::new(&out.cancel);
    let bar = progress_bar(json);
    let report = animate(&robot, &motion, &out, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let report = report?;
    warn(&report.warnings);
    if json {
        emit_json(&report)
    } else {
        emit(&summary(robot.model(), &report))
    }
}

/// Largest G-code file read, bytes.
const MAX_GCODE_BYTES: u64 = 64 << 20;

/// `rprkin animate --gcode FILE`: the program interpreted and solved before
/// anything is written, then the same outputs as any animation.
fn run_gcode(
    a: &AnimateArgs,
    robot: &rprkin_app::Robot,
    file: &std::path::Path,
    json: bool,
) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let name = file.display().to_string();
    let size = std::fs::metadata(file)
        .map_err(|e| CliError::Usage(format!("cannot read {name}: {e}")))?
        .len();
    if size > MAX_GCODE_BYTES {
        return Err(CliError::Usage(format!(
            "{name} is {size} bytes; G-code files are read up to {MAX_GCODE_BYTES} bytes"
        )));
    }
    let bytes =
        std::fs::read(file).map_err(|e| CliError::Usage(format!("cannot read {name}: {e}")))?;
    let src = String::from_utf8(bytes)
        .map_err(|e| CliError::Usage(format!("{name} is not UTF-8 text: {e}")))?;
    let opts = a.gcode_options(robot)?;
    let run = rprkin_app::gcode::follow(robot, &src, &name, &opts)?;
    let out = a.output_request()?;
    let _signals = SignalGuard::new(&out.cancel);
    let bar = progress_bar(json);
    let report = rprkin_app::animate_plan(robot, &run.plan, &out, started, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let mut report = report?;
    report.warnings.extend(run.program.warnings.iter().cloned());
    warn(&report.warnings);
    let p = &run.program;
    if json {
        let mut v = serde_json::to_value(&report).map_err(|e| CliError::Usage(e.to_string()))?;
        let slowdowns: Vec<serde_json::Value> = run
            .slowdowns
            .iter()
            .map(|s| {
                serde_json::json!({
                    "line": s.block.line,
                    "block": s.block.text,
                    "programmed_s": s.programmed,
                    "actual_s": s.actual,
                    "joint": s.joint,
                    "limit": s.limit,
                })
            })
            .collect();
        v["gcode"] = serde_json::json!({
            "file": name,
            "blocks": p.block_count,
            "moves": p.moves.len(),
            "length_m": p.length(),
            "programmed_duration_s": p.duration(),
            "duration_s": run.duration,
            "samples_solved": run.samples,
            "origin_m": opts.origin,
            "plane": opts.plane.name(),
            "tolerance_m": opts.tolerance,
            "slowdowns": slowdowns,
            "slowest": run.slowest.as_ref().map(|(b, v)| serde_json::json!({
                "line": b.line, "block": b.text, "speed_m_s": v,
            })),
        });
        emit_json(&v)
    } else {
        let mut s = format!(
            "G-code {name}: {} blocks, {} moves, {:.4} m over {:.3} s; {} path samples solved within {} m, origin ({}, {}, {}) m, plane {}\n",
            p.block_count,
            p.moves.len(),
            p.length(),
            run.duration,
            run.samples,
            opts.tolerance,
            opts.origin[0],
            opts.origin[1],
            opts.origin[2],
            opts.plane
        );
        s.push_str(&gcode_timing(&run, p.duration()));
        s.push_str(&summary(robot.model(), &report));
        emit(&s)
    }
}

/// The slowest move, and where the joints' limits slowed the program (at most a few lines).
fn gcode_timing(run: &rprkin_app::GcodeRun, programmed: f64) -> String {
    let mut s = String::new();
    if let Some((b, v)) = &run.slowest {
        s.push_str(&format!(
            "slowest move: line {} `{}` at {:.4} m/s\n",
            b.line, b.text, v
        ));
    }
    if run.slowdowns.is_empty() {
        return s;
    }
    s.push_str(&format!(
        "the joints' limits slowed {} moves: {:.3} s programmed, {:.3} s within the limits\n",
        run.slowdowns.len(),
        programmed,
        run.duration
    ));
    const LISTED: usize = 5;
    let mut worst: Vec<&rprkin_app::gcode::Slowdown> = run.slowdowns.iter().collect();
    worst.sort_by(|a, b| (b.actual / b.programmed).total_cmp(&(a.actual / a.programmed)));
    for w in worst.iter().take(LISTED) {
        s.push_str(&format!(
            "  line {} `{}`: {:.3} s instead of {:.3} s ({} limit of joint \"{}\")\n",
            w.block.line, w.block.text, w.actual, w.programmed, w.limit, w.joint
        ));
    }
    if worst.len() > LISTED {
        s.push_str(&format!(
            "  and {} more (--json lists them all)\n",
            worst.len() - LISTED
        ));
    }
    s
}

/// Each warning on standard error (also with `--json`, whose report lists them too).
pub(super) fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("rprkin: warning: {w}");
    }
}

/// The run in words: what moved how, the end poses, the files, the adapter, the time.
fn summary(arm: &(impl Kinematics + ?Sized), r: &AnimateReport) -> String {
    let mut s = format!(
        "arm {}, {} mode, {} path, {} profile: {} samples over {:.3} s, every pose validated\n",
        r.arm,
        r.motion.mode(),
        r.path,
        r.profile,
        r.samples,
        r.duration_s
    );
    let _ = writeln!(s, "start q = {}", fmt_q(arm, &r.q_start));
    let _ = writeln!(s, "final q = {}", fmt_q(arm, &r.q_end));
    for f in &r.files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    if let Some(ad) = &r.adapter {
        match r.devices {
            Some(n) if n > 1 => {
                let _ = writeln!(s, "rendered on {ad}, {n} devices drawing in turn");
            }
            _ => {
                let _ = writeln!(s, "rendered on {ad}");
            }
        }
    }
    let _ = writeln!(s, "wall time {:.3} s", r.wall_s);
    s
}

/// A joint vector for people: degrees for revolute joints, metres for prismatic ones.
pub(super) fn fmt_q(arm: &(impl Kinematics + ?Sized), q: &[f64]) -> String {
    arm.joints()
        .iter()
        .zip(q)
        .map(|(j, v)| {
            let unit = j.display_unit();
            format!("{} {:.4}{}", j.name, unit.from_si(*v), unit.suffix())
        })
        .collect::<Vec<_>>()
        .join(", ")
}
