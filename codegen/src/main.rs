//! `mpc-codegen`: check a spec, export QP instances, solve QP files, generate solvers.
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use mpc_codegen::cli;

#[derive(Debug, Parser)]
#[command(
    name = "mpc-codegen",
    version,
    about = "Compile a robot spec into a fixed-size MPC solver"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a spec and print the problem's sizes and the horizon check (eq. 35).
    Check(cli::check::Args),
    /// Write random plausible instances of the dense condensed QP with reference solutions.
    Export(cli::export::Args),
    /// Write the generated solver module for a spec (reviewable Rust source).
    Generate(cli::generate::Args),
    /// Dense QP files in the exchange format.
    #[command(subcommand)]
    Qp(QpCommand),
}

#[derive(Debug, Subcommand)]
enum QpCommand {
    /// Solve a QP file with the kernel (or clarabel) and print status, objective and timing.
    Solve(cli::qp::Args),
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Check(args) => cli::check::run(&args),
        Command::Export(args) => cli::export::run(&args),
        Command::Generate(args) => cli::generate::run(&args),
        Command::Qp(QpCommand::Solve(args)) => cli::qp::run(&args),
    }
}
