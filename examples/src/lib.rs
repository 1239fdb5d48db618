//! Examples of elastic-mpc: the simulated planar elastic biped ([`plant`]) that stands in for
//! the paper's "custom variable step multi-body simulation" (Sec. VII.B).
#![allow(non_snake_case)]

pub mod figures;
pub mod plant;
pub mod scenario;
