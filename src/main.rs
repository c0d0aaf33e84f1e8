//! The `rprkin` program: `cargo run --release` animates the default arm into `out/`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let json = std::env::args_os().skip(1).any(|a| a == "--json");
    match rprkin::run(std::env::args_os()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(rprkin::CliError::Reported(code)) => ExitCode::from(code),
        Err(e) => {
            if json {
                // A closed or full stdout leaves the message on stderr alone.
                let _ = rprkin::cli::emit_error_json(&e);
            }
            eprintln!("rprkin: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
