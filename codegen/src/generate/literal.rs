//! Literals of the generated code: numbers that round-trip exactly, nested arrays.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// An `f64` literal that parses back to exactly `v` (shortest round-trip form, always with a
/// decimal point or exponent so it types as a float).
pub fn f64_lit(v: f64) -> TokenStream {
    if v == f64::INFINITY {
        return quote!(f64::INFINITY);
    }
    if v == f64::NEG_INFINITY {
        return quote!(f64::NEG_INFINITY);
    }
    let text = format!("{v:?}");
    let lit: Literal = text.parse().unwrap_or_else(|_| Literal::f64_unsuffixed(v));
    quote!(#lit)
}

/// `[a, b, ...]` of `f64` literals.
pub fn f64_array(values: &[f64]) -> TokenStream {
    let items = values.iter().map(|&v| f64_lit(v));
    quote!([#(#items),*])
}

/// `[[..], [..]]` from rows.
pub fn f64_array2<R: AsRef<[f64]>>(rows: &[R]) -> TokenStream {
    let items = rows.iter().map(|r| f64_array(r.as_ref()));
    quote!([#(#items),*])
}

/// `[a, b, ...]` of `usize` literals.
pub fn usize_array(values: &[usize]) -> TokenStream {
    let items = values.iter().map(|&v| Literal::usize_unsuffixed(v));
    quote!([#(#items),*])
}

/// A `usize` literal.
pub fn usize_lit(v: usize) -> Literal {
    Literal::usize_unsuffixed(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_literals_round_trip_exactly() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-300,
            123456.789e10,
            -2.5e-7,
            1.0 / 3.0,
            f64::MAX,
        ] {
            // A negative literal is the tokens `- x`.
            let text = f64_lit(v).to_string().replace(' ', "");
            let back: f64 = text.parse().expect("float literal");
            assert_eq!(back.to_bits(), v.to_bits(), "{v} printed as {text}");
        }
        assert_eq!(f64_lit(1.0).to_string(), "1.0");
    }
}
