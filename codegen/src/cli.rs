//! Subcommands of the `mpc-codegen` command. Each returns the process exit code and writes
//! its own diagnostics to stderr; none panics on bad input.

pub mod check;
pub mod export;
pub mod generate;
pub mod qp;
