//! The `rprkin` program: command-line arguments (clap) converted once into
//! the typed requests of [`rprkin_app`], then printing, progress and exit
//! codes. Everything the program does lives in the library crates.

pub mod cli;

pub use cli::{CliError, run};

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
