//! `mpc-codegen check` (in progress).
use std::process::ExitCode;

/// Runs the subcommand.
pub fn run(_args: &crate::cli::check::Args) -> ExitCode {
    eprintln!("mpc-codegen check: not implemented yet");
    ExitCode::FAILURE
}

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {}
