//! `mpc-codegen qp` (in progress).
use std::process::ExitCode;

/// Runs the subcommand.
pub fn run(_args: &crate::cli::qp::Args) -> ExitCode {
    eprintln!("mpc-codegen qp: not implemented yet");
    ExitCode::FAILURE
}

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {}
