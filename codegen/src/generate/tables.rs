//! The numbers the generator bakes into a solver: per-joint discretization (eq. 23-25) and
//! the sensitivities of every stage quantity to a motor torque applied `m` stages earlier.
//!
//! Joints are decoupled in the actuator dynamics (B, K, D diagonal), so Theta_k of joint a
//! depends only on that joint's torques, through the lag m = k - 1 - j of tau_j alone
//! (the dynamics are time invariant). See docs/formulation.md, "Derived quantities".

use mpc_spec::model::ActuatorModel;
use mpc_spec::{Spec, SpecError};
use nalgebra::{Matrix2, Vector2};

/// Constants of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTables {
    /// A* block of the joint (eq. 23).
    pub A_star: Matrix2<f64>,
    /// B* block of the joint (eq. 23).
    pub B_star: Vector2<f64>,
    /// G* block of the joint (eq. 23).
    pub G_star: Matrix2<f64>,
    /// Zero-order-hold A_d, B_d, E_d of the joint.
    pub A_d: Matrix2<f64>,
    pub B_d: Vector2<f64>,
    pub E_d: Matrix2<f64>,
    /// d tau_hat_k / d tau_j at lag m = k - 1 - j, for the torque and its first and second
    /// derivatives (orders 0, 1, 2): `sigma[m][order]`.
    pub sigma: Vec<[f64; 3]>,
    /// d theta_dot_k / d tau_j at lag m.
    pub rho: Vec<f64>,
    /// d tau_hat_ddot_1 / d tau_-1: the last applied torque enters the first rate.
    pub sigma_prev: f64,
}

/// Computes the tables of every joint of a validated spec.
pub fn joint_tables(spec: &Spec) -> Result<Vec<JointTables>, SpecError> {
    let model = ActuatorModel::of(spec).map_err(SpecError::Invalid)?;
    let discrete = model
        .discretize(spec.horizon.dt)
        .map_err(|e| SpecError::Invalid(vec![e]))?;
    let n = spec.n_joints();
    let steps = spec.horizon.steps;
    let dt = spec.horizon.dt;
    let tables = (0..n)
        .map(|a| {
            let pick = |m: &nalgebra::DMatrix<f64>, r: usize, c: usize| {
                Matrix2::new(m[(r, c)], m[(r, c + n)], m[(r + n, c)], m[(r + n, c + n)])
            };
            let pick_col = |m: &nalgebra::DMatrix<f64>, r: usize, c: usize| {
                Vector2::new(m[(r, c)], m[(r + n, c)])
            };
            let A_star = pick(&model.A_star, a, a);
            let B_star = pick_col(&model.B_star, a, a);
            let G_star = pick(&model.G_star, a, a);
            let A_d = pick(&discrete.A_d, a, a);
            let B_d = pick_col(&discrete.B_d, a, a);
            let E_d = pick(&discrete.E_d, a, a);
            let joint = &spec.joints[a];
            let C = Vector2::new(joint.stiffness, joint.damping);
            let mut g = B_d;
            let mut sigma = Vec::with_capacity(steps);
            let mut rho = Vec::with_capacity(steps);
            for m in 0..steps {
                // Theta_k, Theta_dot_k (left limit: tau_k-1 in force) and Theta_ddot_k with the
                // backward-difference rate (tau_k-1 - tau_k-2) / dt.
                let d_theta_dot = A_star * g + if m == 0 { B_star } else { Vector2::zeros() };
                let rate = match m {
                    0 => 1.0 / dt,
                    1 => -1.0 / dt,
                    _ => 0.0,
                };
                let d_theta_ddot = A_star * d_theta_dot + B_star * rate;
                sigma.push([C.dot(&g), C.dot(&d_theta_dot), C.dot(&d_theta_ddot)]);
                rho.push(g[1]);
                g = A_d * g;
            }
            let sigma_prev = -C.dot(&B_star) / dt;
            JointTables {
                A_star,
                B_star,
                G_star,
                A_d,
                B_d,
                E_d,
                sigma,
                rho,
                sigma_prev,
            }
        })
        .collect();
    Ok(tables)
}
