//! `rprkin-gui`: opens the rprkin window (see the crate's documentation).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = rprkin_gui::Args::parse();
    match rprkin_gui::run(&args) {
        Ok(Some(result)) => {
            println!("{result}");
            ExitCode::SUCCESS
        }
        Ok(None) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rprkin-gui: {e}");
            ExitCode::FAILURE
        }
    }
}
