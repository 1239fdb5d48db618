//! `controller!`: compiles a robot spec into a fixed-size MPC solver module at build time.
//! A thin shim over [`mpc_codegen::controller_macro`], which is unit tested on its own.
//!
//! ```ignore
//! mpc_macros::controller!(pub mod c_runner = "specs/c_runner_sea.json");
//! ```
//! The path is relative to the calling crate's `Cargo.toml`; a bad spec is a compile error
//! listing every problem with its JSON path.

use proc_macro::TokenStream;

#[proc_macro]
pub fn controller(input: TokenStream) -> TokenStream {
    let manifest_dir = std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default();
    mpc_codegen::controller_macro::expand(input.into(), std::path::Path::new(&manifest_dir)).into()
}
