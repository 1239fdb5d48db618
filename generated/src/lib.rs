//! The committed output of `mpc-codegen generate` for every spec in `specs/`, compiled so that
//! it is type-checked and usable; `tests/stale.rs` keeps it current.
#![no_std]

pub mod c_runner_sea;
pub mod c_runner_vea;
pub mod humanoid_3d;
