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
struct SignalGuard {
    #[cfg(unix)]
    ids: Vec<signal_hook::SigId>,
}

impl SignalGuard {
    fn new(cancel: &rprkin_app::Cancel) -> Self {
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
        let _ = writeln!(s, "rendered on {ad}");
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
