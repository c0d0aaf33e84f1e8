//! The command line: `rprkin [animate|fk|ik|validate|urdf|workspace] …`.
//!
//! [`args`] holds the clap definitions and converts raw values (degrees,
//! comma lists) into the application library's typed requests, once;
//! [`animate`] and [`commands`] run them and print.

mod animate;
mod args;
mod commands;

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
            CliError::App(AppError::Interrupted { signal }) => {
                u8::try_from(128 + signal).unwrap_or(1)
            }
            CliError::App(e) if !e.is_input_error() => 1,
            CliError::Stdout(_) => 1,
            _ => 2,
        }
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

/// Prints `value` as pretty JSON on standard output.
pub(crate) fn emit_json(value: &impl serde::Serialize) -> Result<(), CliError> {
    let s = serde_json::to_string_pretty(value).map_err(|e| CliError::Usage(e.to_string()))?;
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
    match cli.command {
        None => animate::run(&args::AnimateArgs::defaults()?, json),
        Some(Command::Animate(a)) => animate::run(&a, json),
        Some(Command::Fk(a)) => commands::fk(&a, json),
        Some(Command::Ik(a)) => commands::ik(&a, json),
        Some(Command::Validate(a)) => commands::validate(&a, json),
        Some(Command::Urdf(a)) => commands::urdf(&a, json),
        Some(Command::Workspace(a)) => commands::workspace(&a, json),
    }
}
