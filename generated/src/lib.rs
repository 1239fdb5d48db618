//! The committed output of `mpc-codegen generate` for every spec in `specs/`, compiled so that
//! it is type-checked and usable; `tests/stale.rs` keeps it current.
//! The files are formatted by prettyplease (the generator's own formatter), so rustfmt
//! leaves them alone.
#![no_std]

#[rustfmt::skip]
pub mod c_runner_sea;
#[rustfmt::skip]
pub mod c_runner_vea;
#[rustfmt::skip]
pub mod humanoid_3d;
