//! `mpc-codegen export` (in progress).
use std::process::ExitCode;

/// Runs the subcommand.
pub fn run(_args: &crate::cli::export::Args) -> ExitCode {
    eprintln!("mpc-codegen export: not implemented yet");
    ExitCode::FAILURE
}

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {}
