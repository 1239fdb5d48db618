//! Robot spec, actuator model and the MPC formulation of the paper's Sec. VI.
//!
//! The formulation is stated exactly in `docs/formulation.md`; this crate is its
//! dynamic-size implementation: the sparse reference (solved with clarabel) and the dense
//! condensed QP that the generated solvers solve at fixed size.
#![allow(non_snake_case)]

pub mod condensed;
pub mod error;
pub mod exchange;
pub mod formulation;
pub mod horizon;
pub mod model;
pub mod params;
pub mod random;
#[cfg(feature = "reference")]
pub mod reference;
pub mod sizes;
pub mod spec;
pub mod validate;

pub use error::{FieldError, SpecError};
pub use spec::*;
