//! `rprkin serve`: the arm live in Foxglove over WebSocket until Ctrl-C or SIGTERM.

use std::time::Duration;

use rprkin_app::live::{LiveOptions, LiveServer, MoveSettings};
use rprkin_app::{Cancel, plan};

use super::animate::SignalGuard;
use super::args::ServeArgs;
use super::{CliError, emit};

pub(super) fn run(a: &ServeArgs) -> Result<(), CliError> {
    let robot = a.arm.load()?;
    let m = &a.motion;
    if !m.given() && (m.from_pitch.is_some() || m.to_pitch.is_some()) {
        return Err(CliError::Usage(
            "--from-pitch and --to-pitch go with --from-point and --to-point".into(),
        ));
    }
    let motion = if m.given() {
        Some(plan(&robot, &m.request(&a.arm, &robot)?)?)
    } else {
        None
    };
    let options = LiveOptions {
        host: a.host.clone(),
        port: a.port,
        motion,
        start: None,
        fps: m.fps,
        moves: MoveSettings {
            path: m.path,
            profile: m.profile(&a.arm, &robot)?,
            timing: m.timing()?,
        },
        record: a.record.clone(),
    };
    let cancel = Cancel::new();
    let _signals = SignalGuard::new(&cancel);
    let arm = robot.model();
    let joints = arm
        .joint_names()
        .iter()
        .map(|j| format!("joint.{j}"))
        .collect::<Vec<_>>()
        .join(", ");
    let looping = options.motion.is_some();
    let server = LiveServer::start(robot.clone(), options)?;
    emit(&format!("listening on {}\n", server.url()))?;
    eprintln!(
        "rprkin serve: arm {} {}; parameters {joints}; JSON commands on {} and {}; Ctrl-C stops",
        arm.name(),
        if looping {
            "playing its motion on a loop"
        } else {
            "holding its home pose"
        },
        rprkin_app::live::TOOL_TARGET_TOPIC,
        rprkin_app::live::JOINT_TARGET_TOPIC,
    );
    while cancel.requested().is_none() {
        std::thread::sleep(Duration::from_millis(50));
    }
    if let Some(file) = server.stop()? {
        eprintln!("rprkin serve: wrote {}", file.display());
    }
    Ok(())
}
