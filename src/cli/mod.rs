//! The command line: `rprkin [animate|fk|ik|validate|urdf|workspace|serve] …`.
//!
//! `args` holds the clap definitions and converts raw values (degrees,
//! comma lists) into the application library's typed requests, once;
//! `animate` and `commands` run them and print.

mod animate;
mod args;
mod commands;
mod serve;

use std::ffi::OsString;
use std::io::Write as _;

use clap::Parser as _;
use rprkin_app::AppError;

use args::{Cli, Command};

/// Everything the program can fail with.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// The application library failed (invalid input, or the machine).
    #[error(transparent)]
    App(#[from] AppError),
    /// A command-line value was wrong.
    #[error("{0}")]
    Usage(String),
    /// Standard output could not be written (other than a closed pipe).
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    /// The failure was already reported on standard output (`validate --json`); exit with this status.
    #[error("(reported)")]
    Reported(u8),
}

impl From<rprkin_kin::KinError> for CliError {
    fn from(e: rprkin_kin::KinError) -> Self {
        CliError::App(AppError::Kin(e))
    }
}

impl CliError {
    /// The exit status: 2 for invalid input, 1 for failures of the machine (no GPU adapter, disk).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Reported(code) => *code,
            CliError::App(AppError::Interrupted { signal }) => {
                u8::try_from(128 + signal).unwrap_or(1)
            }
            CliError::App(e) if !e.is_input_error() => 1,
            CliError::Stdout(_) => 1,
            _ => 2,
        }
    }
}

impl CliError {
    /// The same error with joint values in degrees (what the user typed, unless `--radians`).
    pub(crate) fn in_degrees(self) -> Self {
        match self {
            CliError::App(e) => CliError::App(e.in_degrees()),
            other => other,
        }
    }

    /// The error as a JSON object for `--json`: its kind, message and data
    /// (joint, index, value, bound, unit; sample and time; option; …).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let mut v = json!({ "message": self.to_string() });
        let (kind, data) = match self {
            CliError::Usage(_) => ("usage", json!({})),
            CliError::Stdout(_) => ("stdout", json!({})),
            CliError::Reported(_) => ("reported", json!({})),
            CliError::App(AppError::Kin(k)) => kin_json(k),
            CliError::App(e) => match e {
                AppError::InvalidOption {
                    option,
                    value,
                    allowed,
                } => (
                    "invalid_option",
                    json!({ "option": option, "value": value, "allowed": allowed }),
                ),
                AppError::Request(_) => ("request", json!({})),
                AppError::InUse { dir, pid } => ("in_use", json!({ "dir": dir, "pid": pid })),
                AppError::Foreign { path, .. } => ("foreign", json!({ "path": path })),
                AppError::Interrupted { signal } => ("interrupted", json!({ "signal": signal })),
                AppError::Io { path, .. } => ("io", json!({ "path": path })),
                AppError::Render(_) => ("render", json!({})),
                AppError::Gcode {
                    file,
                    line,
                    column,
                    block,
                    source,
                    ..
                } => {
                    let mut data =
                        json!({ "file": file, "line": line, "column": column, "block": block });
                    if let Some(k) = source {
                        let (kind, extra) = kin_json(k);
                        data["cause"] = json!({ "kind": kind, "data": extra });
                    }
                    ("gcode", data)
                }
                _ => ("error", json!({})),
            },
        };
        if let (Some(obj), Some(extra)) = (v.as_object_mut(), data.as_object()) {
            obj.insert("kind".into(), kind.into());
            obj.extend(extra.clone());
        }
        json!({ "error": v })
    }
}

/// The kind and data of a kinematics error, for JSON.
fn kin_json(e: &rprkin_kin::KinError) -> (&'static str, serde_json::Value) {
    use rprkin_kin::KinError;
    use serde_json::json;
    match e {
        KinError::JointLimit { .. } | KinError::UnreachableInLimits { .. } => (
            if matches!(e, KinError::JointLimit { .. }) {
                "joint_limit"
            } else {
                "unreachable_in_limits"
            },
            e.limit_violation().map_or(json!({}), |v| {
                let mut data = json!({ "joint": v.joint, "index": v.index, "value": v.value, "lower": v.lower, "upper": v.upper, "unit": v.unit.to_string() });
                if let KinError::UnreachableInLimits { distance, target, .. } = e {
                    data["distance_m"] = json!(distance);
                    data["target_m"] = json!(target);
                }
                data
            }),
        ),
        KinError::Unreachable {
            target, distance, ..
        } => (
            "unreachable",
            json!({ "target": target, "distance": distance, "unit": "m" }),
        ),
        KinError::Trajectory {
            index,
            time,
            source,
        } => {
            let (kind, mut data) = kin_json(source);
            if let Some(obj) = data.as_object_mut() {
                obj.insert("sample".into(), (*index).into());
                obj.insert("time".into(), (*time).into());
            }
            (kind, data)
        }
        KinError::JointCount { expected, actual } => (
            "joint_count",
            json!({ "expected": expected, "actual": actual }),
        ),
        KinError::NonFinite { joint, index, .. } => {
            ("non_finite", json!({ "joint": joint, "index": index }))
        }
        KinError::Urdf {
            source_name, line, ..
        } => ("urdf", json!({ "source": source_name, "line": line })),
        KinError::InvalidParameter { name, value, .. } => (
            "invalid_parameter",
            json!({ "name": name, "value": if value.is_finite() { json!(value) } else { json!(value.to_string()) } }),
        ),
        KinError::UnsupportedTarget { arm, target, .. } => (
            "unsupported_target",
            json!({ "arm": arm, "target": target }),
        ),
        _ => ("kinematics", json!({})),
    }
}

/// Writes `text` to standard output. A closed pipe (`rprkin urdf | head`)
/// ends the output quietly, as coreutils do; any other write error is an error.
pub(crate) fn emit(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

/// Prints `value` as pretty JSON on standard output, with the units its numbers are in.
pub(crate) fn emit_json(value: &impl serde::Serialize) -> Result<(), CliError> {
    let mut v = serde_json::to_value(value).map_err(|e| CliError::Usage(e.to_string()))?;
    if let Some(obj) = v.as_object_mut() {
        obj.insert(
            "units".into(),
            serde_json::json!({ "revolute": "rad", "prismatic": "m", "length": "m", "time": "s" }),
        );
    }
    let s = serde_json::to_string_pretty(&v).map_err(|e| CliError::Usage(e.to_string()))?;
    emit(&(s + "\n"))
}

/// Prints `e` as a JSON object on standard output (`--json`).
///
/// # Errors
/// [`CliError::Stdout`] when standard output cannot be written.
pub fn emit_error_json(e: &CliError) -> Result<(), CliError> {
    let s =
        serde_json::to_string_pretty(&e.to_json()).map_err(|e| CliError::Usage(e.to_string()))?;
    emit(&(s + "\n"))
}

/// Runs the program with these arguments (the first is the program name).
///
/// # Errors
/// Every failure as a [`CliError`]; `--help` and `--version` print and return `Ok`.
pub fn run(args: impl IntoIterator<Item = impl Into<OsString> + Clone>) -> Result<(), CliError> {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                return emit(&e.to_string());
            }
            return Err(CliError::Usage(
                e.render()
                    .to_string()
                    .trim_end()
                    .trim_start_matches("error: ")
                    .to_owned(),
            ));
        }
    };
    let json = cli.json;
    let radians = cli.command.as_ref().is_some_and(Command::radians);
    let result = match cli.command {
        None => animate::run(&args::AnimateArgs::defaults()?, json),
        Some(Command::Animate(a)) => animate::run(&a, json),
        Some(Command::Fk(a)) => commands::fk(&a, json),
        Some(Command::Ik(a)) => commands::ik(&a, json),
        Some(Command::Validate(a)) => commands::validate(&a, json),
        Some(Command::Urdf(a)) => commands::urdf(&a, json),
        Some(Command::Workspace(a)) => commands::workspace(&a, json),
        Some(Command::Serve(a)) => serve::run(&a),
    };
    result.map_err(|e| if radians { e } else { e.in_degrees() })
}
