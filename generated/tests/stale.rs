//! The committed solvers are what the generator produces from `specs/` today. On a
//! difference the test fails with a diff; `UPDATE_GENERATED=1 cargo test -p mpc-generated`
//! rewrites the files.

use std::path::Path;

#[test]
fn generated_files_are_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let update = std::env::var_os("UPDATE_GENERATED").is_some_and(|v| v == "1");
    let mut specs: Vec<_> = std::fs::read_dir(root.join("specs"))
        .expect("specs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    specs.sort();
    assert!(!specs.is_empty(), "no specs found");
    let mut stale = Vec::new();
    let lib = std::fs::read_to_string(root.join("generated/src/lib.rs")).expect("lib.rs");
    for spec in &specs {
        let name = spec
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("utf-8 name");
        let origin = format!("specs/{name}.json");
        let json = std::fs::read_to_string(spec).expect("spec");
        let fresh =
            mpc_codegen::generate_file(&json, &origin).unwrap_or_else(|e| panic!("{origin}: {e}"));
        let path = root.join(format!("generated/src/{name}.rs"));
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            lib.contains(&format!("pub mod {name};")),
            "generated/src/lib.rs lacks `pub mod {name};`"
        );
        if committed == fresh {
            continue;
        }
        if update {
            std::fs::write(&path, &fresh).expect("write generated file");
            continue;
        }
        let diff = similar::TextDiff::from_lines(&committed, &fresh);
        let text = diff
            .unified_diff()
            .context_radius(2)
            .header("committed", "generator")
            .to_string();
        stale.push(format!(
            "{}:\n{}",
            path.display(),
            text.lines().take(80).collect::<Vec<_>>().join("\n")
        ));
    }
    assert!(
        stale.is_empty(),
        "stale generated files (rerun with UPDATE_GENERATED=1 cargo test -p mpc-generated):\n{}",
        stale.join("\n\n")
    );
}
