//! Joint-space dynamics of eq. (2): the mass matrix M(y) by the composite-rigid-body
//! algorithm, the bias h(y, nu) = C(y, nu) nu + g(y) and inverse dynamics by the recursive
//! Newton-Euler algorithm, and forward dynamics by an in-place Cholesky factorization.

use super::error::RobotError;
use super::model::{BaseKind, check_vector};
use super::spatial::{Force, Motion};
use super::state::RobotState;
use nalgebra::{DMatrix, DVector, Vector3};

impl RobotState {
    /// Joint-space inertia matrix M(y) of eq. (2), N_D x N_D, at the last update.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.M
    }

    /// Bias h(y, nu) = C(y, nu) nu + g(y) of eq. (2) at the last update: the generalized
    /// force that yields zero acceleration (rows dual to nu).
    pub fn bias_forces(&self) -> &DVector<f64> {
        &self.h
    }

    /// Gravity term g(y) of eq. (2) at the last update (the gradient of the potential energy
    /// along nu).
    pub fn gravity_forces(&self) -> &DVector<f64> {
        &self.g
    }

    /// Generalized force M(y) nu_dot + h(y, nu) (RNEA) at the (y, nu) of the last update.
    pub fn inverse_dynamics(&mut self, nu_dot: &[f64]) -> Result<&DVector<f64>, RobotError> {
        check_vector("nu_dot", nu_dot, self.model.n_dof())?;
        self.rnea(Some(nu_dot), true, true);
        Ok(&self.tau)
    }

    /// Solves M(y) nu_dot = tau - h(y, nu) for nu_dot at the last update, with `tau` the full
    /// generalized force (N_D rows: base rows first, e.g. sum of J_C,i^T W_C,i, then joint
    /// torques plus their contact part).
    pub fn forward_dynamics(&mut self, tau: &[f64], nu_dot: &mut [f64]) -> Result<(), RobotError> {
        let n = self.model.n_dof();
        check_vector("tau", tau, n)?;
        if nu_dot.len() != n {
            return Err(RobotError::DimensionMismatch {
                what: "nu_dot",
                expected: (n, 1),
                got: (nu_dot.len(), 1),
            });
        }
        let l = &mut self.chol;
        for j in 0..n {
            let mut d = self.M[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            if !(d > 0.0 && d.is_finite()) {
                return Err(RobotError::SingularMassMatrix(j));
            }
            let d = d.sqrt();
            l[(j, j)] = d;
            for i in (j + 1)..n {
                let mut s = self.M[(i, j)];
                for k in 0..j {
                    s -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = s / d;
            }
        }
        for i in 0..n {
            let mut s = tau[i] - self.h[i];
            for k in 0..i {
                s -= l[(i, k)] * nu_dot[k];
            }
            nu_dot[i] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = nu_dot[i];
            for k in (i + 1)..n {
                s -= l[(k, i)] * nu_dot[k];
            }
            nu_dot[i] = s / l[(i, i)];
        }
        Ok(())
    }

    /// CRBA: M_ij = S_i^T I^c_i S_j for j on the path from body i to the root, with the base
    /// columns S_b acting on the composite inertia of the whole robot.
    pub(crate) fn compute_mass_matrix(&mut self) {
        let nb = self.model.n_base();
        self.M.fill(0.0);
        for c in 0..nb {
            let f = self.composite[0].apply(&self.base_s[c]);
            for r in c..nb {
                let v = self.base_s[r].dot(&f);
                self.M[(r, c)] = v;
                self.M[(c, r)] = v;
            }
        }
        for i in 1..self.model.bodies.len() {
            let Some((ki, si)) = self.joint_column(i) else {
                continue;
            };
            let f = self.composite[i].apply(&si);
            self.M[(ki, ki)] = si.dot(&f);
            let mut b = self.model.bodies[i].parent;
            while let Some((kj, sj)) = self.joint_column(b) {
                let v = sj.dot(&f);
                self.M[(ki, kj)] = v;
                self.M[(kj, ki)] = v;
                b = self.model.bodies[b].parent;
            }
            for c in 0..nb {
                let v = self.base_s[c].dot(&f);
                self.M[(ki, c)] = v;
                self.M[(c, ki)] = v;
            }
        }
    }

    /// RNEA into `self.tau`: M nu_dot + C nu + g with the velocity and gravity parts
    /// switchable (nu_dot = None means zero).
    pub(crate) fn rnea(&mut self, nu_dot: Option<&[f64]>, with_velocity: bool, with_gravity: bool) {
        let nb = self.model.n_base();
        let acc_of = |k: usize| nu_dot.map_or(0.0, |a| a[k]);
        let vel_of = |v: &Motion| if with_velocity { *v } else { Motion::zero() };
        // Gravity as a fictitious upward acceleration of the world.
        let mut a0 = Motion::zero();
        if with_gravity {
            a0.v = -self.model.gravity();
        }
        for c in 0..nb {
            a0 += self.base_s[c] * acc_of(c);
        }
        // The rotational base columns (omega_k, p x omega_k) change with the base position p:
        // S_b_dot nu_b = (0, p_dot x omega).
        if with_velocity {
            let (p_dot, omega) = match self.model.base_kind() {
                BaseKind::Fixed => (Vector3::zeros(), Vector3::zeros()),
                BaseKind::Planar => (
                    Vector3::new(self.nu[0], 0.0, self.nu[1]),
                    Vector3::new(0.0, self.nu[2], 0.0),
                ),
                BaseKind::Floating => (
                    Vector3::new(self.nu[0], self.nu[1], self.nu[2]),
                    Vector3::new(self.nu[3], self.nu[4], self.nu[5]),
                ),
            };
            a0.v += p_dot.cross(&omega);
        }
        let v0 = vel_of(&self.vel[0]);
        self.acc[0] = a0;
        self.force[0] = self.inertia[0].apply(&a0) + v0.cross_force(&self.inertia[0].apply(&v0));
        for i in 1..self.model.bodies.len() {
            let parent = self.model.bodies[i].parent;
            let Some((k, s)) = self.joint_column(i) else {
                continue;
            };
            let qd = if with_velocity { self.nu[k] } else { 0.0 };
            let v = vel_of(&self.vel[i]);
            let a = self.acc[parent] + s * acc_of(k) + v.cross_motion(&(s * qd));
            self.acc[i] = a;
            let inertia = &self.inertia[i];
            self.force[i] = inertia.apply(&a) + v.cross_force(&inertia.apply(&v));
        }
        for i in (1..self.model.bodies.len()).rev() {
            let parent = self.model.bodies[i].parent;
            if let Some((k, s)) = self.joint_column(i) {
                self.tau[k] = s.dot(&self.force[i]);
            }
            let f: Force = self.force[i];
            self.force[parent] += f;
        }
        for c in 0..nb {
            self.tau[c] = self.base_s[c].dot(&self.force[0]);
        }
    }
}
