//! The UI tests of `mpc-macros` (`tests/ui.rs`): a crate of their own so that trybuild's test
//! project depends on the macro alone.
