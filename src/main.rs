//! The `rprkin` program: `cargo run --release` animates the default arm into `out/`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match rprkin::run(std::env::args_os()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rprkin: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
