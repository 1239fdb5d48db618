//! The linear actuator model (eq. 4, 5, 23-25) and its exact zero-order-hold discretization.
//!
//! State Theta = [theta; theta_dot] (eq. 24), disturbance Q = [q; q_dot], input tau_m.
//! B, K, D are diagonal, so every matrix is a 2 x 2 block per joint, but they are kept as
//! full dynamic matrices so that the code reads like the paper.

use nalgebra::{DMatrix, DVector};

use crate::{FieldError, Spec};

/// The continuous actuator model of eq. 23: Theta_dot = A* Theta + B* tau_m + G* Q.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorModel {
    /// Number of joints n.
    pub n: usize,
    /// A* = [0, I; -B^-1 K, -B^-1 D] (2n x 2n).
    pub A_star: DMatrix<f64>,
    /// B* = [0; B^-1] (2n x n).
    pub B_star: DMatrix<f64>,
    /// G* = [0, 0; B^-1 K, B^-1 D] (2n x 2n).
    pub G_star: DMatrix<f64>,
    /// C = [K, D] (n x 2n): the joint torque tau = C (Theta - Q) of eq. 5.
    pub C: DMatrix<f64>,
}

/// The exact zero-order-hold discretization (input and Q held over each interval):
/// Theta_k+1 = A_d Theta_k + B_d tau_k + E_d Q_k.
#[derive(Debug, Clone, PartialEq)]
pub struct Discretization {
    pub dt: f64,
    pub A_d: DMatrix<f64>,
    pub B_d: DMatrix<f64>,
    pub E_d: DMatrix<f64>,
}

impl ActuatorModel {
    /// Builds A*, B*, G*, C (eq. 23) from the joints of a spec. Errors name the field when a
    /// parameter is not usable (B must be > 0, K and D >= 0, all finite).
    pub fn of(spec: &Spec) -> Result<ActuatorModel, Vec<FieldError>> {
        let n = spec.n_joints();
        let mut errors = Vec::new();
        for (i, j) in spec.joints.iter().enumerate() {
            if !(j.motor_inertia.is_finite() && j.motor_inertia > 0.0) {
                errors.push(FieldError::new(
                    format!("joints[{i}].motor_inertia"),
                    format!("must be a finite number > 0, got {}", j.motor_inertia),
                ));
            }
            for (name, v) in [("stiffness", j.stiffness), ("damping", j.damping)] {
                if !(v.is_finite() && v >= 0.0) {
                    errors.push(FieldError::new(
                        format!("joints[{i}].{name}"),
                        format!("must be a finite number >= 0, got {v}"),
                    ));
                }
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut A_star = DMatrix::zeros(2 * n, 2 * n);
        let mut B_star = DMatrix::zeros(2 * n, n);
        let mut G_star = DMatrix::zeros(2 * n, 2 * n);
        let mut C = DMatrix::zeros(n, 2 * n);
        for (i, j) in spec.joints.iter().enumerate() {
            let (b, k, d) = (j.motor_inertia, j.stiffness, j.damping);
            A_star[(i, n + i)] = 1.0;
            A_star[(n + i, i)] = -k / b;
            A_star[(n + i, n + i)] = -d / b;
            B_star[(n + i, i)] = 1.0 / b;
            G_star[(n + i, i)] = k / b;
            G_star[(n + i, n + i)] = d / b;
            C[(i, i)] = k;
            C[(i, n + i)] = d;
        }
        Ok(ActuatorModel {
            n,
            A_star,
            B_star,
            G_star,
            C,
        })
    }

    /// Theta_dot = A* Theta + B* tau_m + G* Q (eq. 25).
    pub fn derivative(
        &self,
        Theta: &DVector<f64>,
        tau_m: &DVector<f64>,
        Q: &DVector<f64>,
    ) -> DVector<f64> {
        &self.A_star * Theta + &self.B_star * tau_m + &self.G_star * Q
    }

    /// Exact ZOH over dt: expm(dt [A*, B*, G*; 0, 0, 0]) = [A_d, B_d, E_d; 0, I, 0; 0, 0, I].
    /// `dt` must be finite and > 0 (checked: the matrix exponential of a non-finite matrix is
    /// meaningless).
    pub fn discretize(&self, dt: f64) -> Result<Discretization, FieldError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FieldError::new(
                "horizon.dt",
                format!("must be a finite number > 0, got {dt}"),
            ));
        }
        let n = self.n;
        let size = 5 * n;
        let mut M = DMatrix::zeros(size, size);
        M.view_mut((0, 0), (2 * n, 2 * n))
            .copy_from(&(&self.A_star * dt));
        M.view_mut((0, 2 * n), (2 * n, n))
            .copy_from(&(&self.B_star * dt));
        M.view_mut((0, 3 * n), (2 * n, 2 * n))
            .copy_from(&(&self.G_star * dt));
        let E = if n == 0 { M } else { M.exp() };
        Ok(Discretization {
            dt,
            A_d: E.view((0, 0), (2 * n, 2 * n)).into_owned(),
            B_d: E.view((0, 2 * n), (2 * n, n)).into_owned(),
            E_d: E.view((0, 3 * n), (2 * n, 2 * n)).into_owned(),
        })
    }
}

impl Discretization {
    /// Theta_k+1 = A_d Theta_k + B_d tau_k + E_d Q_k.
    pub fn step(&self, Theta: &DVector<f64>, tau: &DVector<f64>, Q: &DVector<f64>) -> DVector<f64> {
        &self.A_d * Theta + &self.B_d * tau + &self.E_d * Q
    }
}
