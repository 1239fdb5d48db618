//! The integration tests of mpc-runtime, one module per file of `tests/`.
//! One binary links the crate and its dependencies once and compiles each shared generic
//! once, where one binary per file did it for every file. `tests_declared`
//! keeps a new file in `tests/` from being silently left out (`autotests = false`).
#![allow(non_snake_case)]

#[path = "../../tools/tests_declared.rs"]
mod tests_declared;

mod alloc_counter;
mod controller_support;
mod qp_common;
mod robot_support;

mod balancer_dynamics;
mod controller_alloc;
mod controller_failures;
mod controller_predictive;
mod controller_stance;
mod distribution_clarabel;
mod joint_control_api;
mod joint_control_closed_loop;
mod qp_alloc;
mod qp_classic;
mod qp_input;
mod qp_objective;
mod qp_random;
mod qp_row_products;
mod qp_row_squares;
mod qp_row_support;
mod qp_scaling;
mod qp_soft;
mod qp_warm;
mod robot_alloc;
mod robot_dynamics;
mod robot_errors;
mod robot_kinematics;
