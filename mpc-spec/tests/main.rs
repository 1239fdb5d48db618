//! The integration tests of mpc-spec, one module per file of `tests/`.
//! One binary links the crate and its dependencies once and compiles each shared generic
//! once, where one binary per file did it for every file. [`every_test_file_is_a_module`]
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

/// Each `tests/*.rs` file is declared above.
#[test]
fn every_test_file_is_a_module() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests");
    let missing = tests_declared::undeclared(dir, include_str!("main.rs"));
    assert!(
        missing.is_empty(),
        "tests/main.rs does not declare: {missing:?}"
    );
}
