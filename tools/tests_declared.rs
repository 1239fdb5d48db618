//! Shared by the one-binary integration tests of `mpc-runtime` and `mpc-spec`
//! (`tests/main.rs` with `autotests = false`): a file of `tests/` that `main.rs` does not
//! declare would never be compiled, so each binary checks that none is left out.

/// The `*.rs` files of `dir`, other than `main.rs`, that `main` (the text of `main.rs`) does
/// not declare with a line `mod NAME;`.
pub fn undeclared(dir: &str, main: &str) -> Vec<String> {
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
    missing
}
