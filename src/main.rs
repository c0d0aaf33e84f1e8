//! The `rprkin` program.

use std::process::ExitCode;

fn main() -> ExitCode {
    match rprkin::default_demo() {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("rprkin: {e}");
            ExitCode::from(2)
        }
    }
}
