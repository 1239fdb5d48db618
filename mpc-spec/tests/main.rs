//! The integration tests of mpc-spec, one module per file of `tests/`.
//! One binary links the crate and its dependencies once and compiles each shared generic
//! once, where one binary per file did it for every file. [`every_test_file_is_a_module`]
//! keeps a new file in `tests/` from being silently left out (`autotests = false`).
#![allow(non_snake_case)]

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

/// Each `tests/*.rs` file is declared above: with `autotests = false`, an undeclared file
/// would never be compiled.
#[test]
fn every_test_file_is_a_module() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests");
    let main = include_str!("main.rs");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(dir).expect("tests/ is readable") {
        let path = entry.expect("directory entry").path();
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        if path.extension().is_some_and(|e| e == "rs")
            && stem != "main"
            && !main.lines().any(|l| l == format!("mod {stem};"))
        {
            missing.push(stem.to_string());
        }
    }
    assert!(
        missing.is_empty(),
        "tests/main.rs does not declare: {missing:?}"
    );
}
