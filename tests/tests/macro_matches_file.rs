//! The three ways to get a solver give the same code: the `controller!` macro's expansion is
//! the committed file of `generated/` (which the stale test ties to `mpc-codegen generate`).

use mpc_runtime::mpc::PredictiveSolver;

mpc_macros::controller!(pub mod via_macro = "../specs/c_runner_sea.json");

#[test]
fn macro_expansion_is_the_committed_file() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let input: proc_macro2::TokenStream = "pub mod via_macro = \"../specs/c_runner_sea.json\""
        .parse()
        .expect("tokens");
    let expanded = mpc_codegen::controller_macro::expand(input, root);
    let module: syn::ItemMod = syn::parse2(expanded).expect("the expansion is a module");
    let (_, items) = module.content.expect("inline module");
    let items: Vec<syn::Item> = items
        .into_iter()
        .filter(|item| !matches!(item, syn::Item::Const(c) if c.ident == "_SPEC_SOURCE"))
        .collect();
    let file = syn::File {
        shebang: None,
        frontmatter: None,
        attrs: module.attrs,
        items,
    };
    let from_macro = prettyplease::unparse(&file);
    let committed =
        std::fs::read_to_string(root.join("../generated/src/c_runner_sea.rs")).expect("file");
    let body = committed
        .split_once('\n')
        .map(|(_header, body)| body)
        .expect("header line");
    assert_eq!(
        from_macro, body,
        "macro expansion and generated/src/c_runner_sea.rs differ"
    );
}

#[test]
fn macro_module_is_a_working_solver() {
    // Same sizes and the same constants as the committed module, and it solves.
    assert_eq!(via_macro::VARIABLES, mpc_generated::c_runner_sea::VARIABLES);
    assert_eq!(via_macro::ROWS, mpc_generated::c_runner_sea::ROWS);
    let report = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(|| {
            let mut solver = Box::new(via_macro::Solver::new().expect("solver"));
            let spec = mpc_spec::Spec::load(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../specs/c_runner_sea.json"
            ))
            .expect("spec");
            let params = mpc_spec::random::seeded_params(&spec, 7, 0, &Default::default());
            assert!(mpc_codegen::equivalence::load_params(
                solver.as_mut(),
                &params
            ));
            solver.solve()
        })
        .expect("thread")
        .join()
        .expect("solve");
    assert_eq!(report.status, mpc_runtime::mpc::MpcStatus::Solved);
}
