//! Shared by the one-binary integration tests of `mpc-runtime` and `mpc-spec`
//! (`tests/main.rs` with `autotests = false`, which includes this file by `#[path]`): a file of
//! `tests/` that `main.rs` does not declare would never be compiled, so each binary checks
//! that none is left out.

/// Each `tests/*.rs` file of the including crate, other than `main.rs`, is declared in its
/// `main.rs` by a line `mod NAME;`.
#[test]
fn every_test_file_is_a_module() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests");
    let main = std::fs::read_to_string(format!("{dir}/main.rs")).expect("tests/main.rs");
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
    missing.sort();
    assert!(
        missing.is_empty(),
        "tests/main.rs does not declare: {missing:?}"
    );
}
