//! The generator: spec -> fixed-size condensed QP and unrolled solver, as a TokenStream.
//! The `mpc-codegen` command, the `mpc-macros` shim and the committed files in `generated/`
//! all call this library.

#![allow(non_snake_case)]

#[cfg(feature = "reference")]
pub mod cli;
pub mod controller_macro;
#[cfg(feature = "reference")]
pub mod equivalence;
pub mod generate;

pub use generate::{generate_file, module_tokens};
