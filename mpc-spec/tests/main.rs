//! The integration tests of mpc-spec, one module per file of `tests/`.
//! One binary links the crate and its dependencies once and compiles each shared generic
//! once, where one binary per file did it for every file. `tests_declared`
//! keeps a new file in `tests/` from being silently left out (`autotests = false`).
#![allow(non_snake_case)]

#[path = "../../tools/tests_declared.rs"]
mod tests_declared;

mod equivalence_reference_condensed;
mod equivalence_unconstrained;
mod formulation_objective;
mod formulation_random;
mod formulation_specs;
mod model_discretization;
mod spec_files;
mod spec_parse;
mod spec_sizes;
mod spec_validate;
