//! The library side of `mpc_macros::controller!`: parse the invocation, read the spec
//! relative to the calling crate, generate, and turn every spec problem into a compile error
//! that points at the path literal.
//!
//! Invocation: `controller!(pub mod c_runner = "specs/c_runner_sea.json");`

use proc_macro2::TokenStream;
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token, Visibility};

/// `VIS mod NAME = "PATH"`.
#[derive(Debug)]
pub struct ControllerInput {
    pub vis: Visibility,
    pub name: Ident,
    pub path: LitStr,
}

impl Parse for ControllerInput {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let vis: Visibility = input.parse()?;
        input.parse::<Token![mod]>()?;
        let name: Ident = input.parse()?;
        input.parse::<Token![=]>()?;
        let path: LitStr = input.parse()?;
        if !input.is_empty() {
            input.parse::<Token![;]>()?;
        }
        if !input.is_empty() {
            return Err(input.error("expected `VIS mod NAME = \"SPEC.json\"`"));
        }
        Ok(ControllerInput { vis, name, path })
    }
}

/// Expands the macro; `manifest_dir` is the calling crate's `CARGO_MANIFEST_DIR`.
pub fn expand(input: TokenStream, manifest_dir: &std::path::Path) -> TokenStream {
    match expand_inner(input, manifest_dir) {
        Ok(tokens) => tokens,
        Err(e) => e.to_compile_error(),
    }
}

fn expand_inner(input: TokenStream, manifest_dir: &std::path::Path) -> syn::Result<TokenStream> {
    let ControllerInput { vis, name, path } = syn::parse2(input)?;
    let full = manifest_dir.join(path.value());
    let json = std::fs::read_to_string(&full).map_err(|e| {
        syn::Error::new_spanned(&path, format!("cannot read spec {}: {e}", full.display()))
    })?;
    let body = crate::generate::module_tokens(&json).map_err(|e| {
        let mut errors = e
            .field_errors()
            .into_iter()
            .map(|f| syn::Error::new_spanned(&path, format!("invalid spec {}: {f}", path.value())));
        let mut all = errors
            .next()
            .unwrap_or_else(|| syn::Error::new_spanned(&path, e.to_string()));
        for more in errors {
            all.combine(more);
        }
        all
    })?;
    let tracked = full.display().to_string();
    Ok(quote! {
        #vis mod #name {
            #body
            /// Makes cargo rebuild this module when the spec file changes.
            const _SPEC_SOURCE: &[u8] = include_bytes!(#tracked);
        }
    })
}
