//! The generator: spec -> fixed-size condensed QP and unrolled solver, as a TokenStream.
//! The `mpc-codegen` command, the `mpc-macros` shim and the committed files in `generated/`
//! all call this library.

pub mod cli;
