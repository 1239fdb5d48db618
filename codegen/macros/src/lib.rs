//! Procedural macro shim over `mpc-codegen` (the `controller!` macro comes with the codegen issue).
