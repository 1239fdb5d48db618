//! The per-tick side of elastic-mpc: the dense QP kernel, the traits generated solvers
//! implement, the robot model, the balancer, the force distributions, ES-pi / VES-pi and the
//! controller tick.
#![cfg_attr(not(feature = "std"), no_std)]
#![allow(non_snake_case)]

#[cfg(feature = "std")]
pub mod balancer;
#[cfg(feature = "std")]
pub mod controller;
#[cfg(feature = "std")]
pub mod distribution;
pub mod joint_control;
pub mod linalg;
pub mod mpc;
pub mod qp;
#[cfg(feature = "std")]
pub mod robot;
