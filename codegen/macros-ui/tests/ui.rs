//! The macro's diagnostics, pinned: a bad spec is a compile error at the path literal that
//! lists every problem with its JSON path. trybuild compiles each case in its own project
//! under `target/tests/trybuild/mpc-macros-ui`, which is the `CARGO_MANIFEST_DIR` the macro sees,
//! hence the `../../../../` in the fixtures' paths.

#[test]
fn bad_specs_are_compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
