//! The runtime parameters of one tick (docs/formulation.md, "Runtime parameters of one tick").

use nalgebra::{DMatrix, DVector};

use crate::{FieldError, Spec};

/// The mode of a contact at a stage (Sec. III).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMode {
    /// The foot supports the robot: its wrench is free and constrained by eq. 3.
    Balancing,
    /// The foot is moved by its impedance: its wrench is a task (weight `interaction`).
    Interaction,
}

/// Everything one tick of the MPC needs besides the spec. Stage-indexed vectors follow the
/// doc: `q*` hold stages 0..N, `w_task*` and `modes` hold stages 1..N (row j is stage j+1).
#[derive(Debug, Clone, PartialEq)]
pub struct TickParams {
    /// Measured motor position theta_0 (n).
    pub theta: DVector<f64>,
    /// Measured motor velocity theta_dot_0 (n).
    pub theta_dot: DVector<f64>,
    /// Predicted link positions q_k, k = 0..N.
    pub q: Vec<DVector<f64>>,
    pub q_dot: Vec<DVector<f64>>,
    pub q_ddot: Vec<DVector<f64>>,
    pub q_dddot: Vec<DVector<f64>>,
    /// J_C,i,u (w x n_b) per contact.
    pub J_u: Vec<DMatrix<f64>>,
    /// J_C,i,l (w x w) per contact, with the hip held still: it depends on the contact's own
    /// joints only.
    pub J_l: Vec<DMatrix<f64>>,
    /// J_x,l (n_b x n): the base velocity (CoM, hip orientation) that joint velocities
    /// produce with the hip held still. In those base coordinates it couples every contact
    /// to every joint: J_C,i = [J_u, J_l[:, I_i] - J_u J_x,l] (docs "Contact wrenches and P").
    pub J_xl: DMatrix<f64>,
    /// W_T,k (n_b + w n_c), k = 1..N (eq. 8).
    pub w_task: Vec<DVector<f64>>,
    pub w_task_dot: Vec<DVector<f64>>,
    pub w_task_ddot: Vec<DVector<f64>>,
    /// `modes[k-1][i]`: mode of contact i at stage k = 1..N.
    pub modes: Vec<Vec<ContactMode>>,
    /// tau_-1, the motor torque applied over the interval before t_0.
    pub tau_prev: DVector<f64>,
}

impl TickParams {
    /// Checks every size and value against the spec; reports every problem with a path such
    /// as `q[3][2]` or `J_l[1]`.
    pub fn validate(&self, spec: &Spec) -> Result<(), Vec<FieldError>> {
        let n = spec.n_joints();
        let N = spec.horizon.steps;
        let (w, nb, nc) = (spec.wrench_dim, spec.base_dofs, spec.n_contacts());
        let nt = spec.task_dim();
        let mut e = Vec::new();
        check_vec(&mut e, "theta", &self.theta, n);
        check_vec(&mut e, "theta_dot", &self.theta_dot, n);
        check_vec(&mut e, "tau_prev", &self.tau_prev, n);
        for (name, v) in [
            ("q", &self.q),
            ("q_dot", &self.q_dot),
            ("q_ddot", &self.q_ddot),
            ("q_dddot", &self.q_dddot),
        ] {
            check_seq(&mut e, name, v, N + 1, n);
        }
        for (name, v) in [
            ("w_task", &self.w_task),
            ("w_task_dot", &self.w_task_dot),
            ("w_task_ddot", &self.w_task_ddot),
        ] {
            check_seq(&mut e, name, v, N, nt);
        }
        for (name, v, cols) in [("J_u", &self.J_u, nb), ("J_l", &self.J_l, w)] {
            if v.len() != nc {
                e.push(FieldError::new(
                    name,
                    format!("has {} matrices, expected {nc} (one per contact)", v.len()),
                ));
                continue;
            }
            for (i, m) in v.iter().enumerate() {
                if m.shape() != (w, cols) {
                    e.push(FieldError::new(
                        format!("{name}[{i}]"),
                        format!("is {}x{}, expected {w}x{cols}", m.nrows(), m.ncols()),
                    ));
                    continue;
                }
                for r in 0..w {
                    for c in 0..cols {
                        if !m[(r, c)].is_finite() {
                            e.push(FieldError::new(
                                format!("{name}[{i}][{r}][{c}]"),
                                format!("must be finite, got {}", m[(r, c)]),
                            ));
                        }
                    }
                }
            }
        }
        if self.J_xl.shape() != (nb, n) {
            e.push(FieldError::new(
                "J_xl",
                format!(
                    "is {}x{}, expected {nb}x{n} (base_dofs x joints)",
                    self.J_xl.nrows(),
                    self.J_xl.ncols()
                ),
            ));
        } else {
            for r in 0..nb {
                for c in 0..n {
                    if !self.J_xl[(r, c)].is_finite() {
                        e.push(FieldError::new(
                            format!("J_xl[{r}][{c}]"),
                            format!("must be finite, got {}", self.J_xl[(r, c)]),
                        ));
                    }
                }
            }
        }
        if self.modes.len() != N {
            e.push(FieldError::new(
                "modes",
                format!("has {} stages, expected {N}", self.modes.len()),
            ));
        } else {
            for (k, row) in self.modes.iter().enumerate() {
                if row.len() != nc {
                    e.push(FieldError::new(
                        format!("modes[{k}]"),
                        format!("has {} entries, expected {nc}", row.len()),
                    ));
                }
            }
        }
        if e.is_empty() { Ok(()) } else { Err(e) }
    }

    /// Q_k = [q_k; q_dot_k] (eq. 24).
    pub fn Q(&self, k: usize) -> DVector<f64> {
        stack(&self.q[k], &self.q_dot[k])
    }

    /// Q_dot_k = [q_dot_k; q_ddot_k].
    pub fn Q_dot(&self, k: usize) -> DVector<f64> {
        stack(&self.q_dot[k], &self.q_ddot[k])
    }

    /// Q_ddot_k = [q_ddot_k; q_dddot_k].
    pub fn Q_ddot(&self, k: usize) -> DVector<f64> {
        stack(&self.q_ddot[k], &self.q_dddot[k])
    }

    /// Theta_0 = [theta; theta_dot].
    pub fn Theta_0(&self) -> DVector<f64> {
        stack(&self.theta, &self.theta_dot)
    }
}

/// [a; b].
pub fn stack(a: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    DVector::from_iterator(a.len() + b.len(), a.iter().chain(b.iter()).copied())
}

fn check_vec(e: &mut Vec<FieldError>, name: &str, v: &DVector<f64>, len: usize) {
    if v.len() != len {
        e.push(FieldError::new(
            name,
            format!("has {} entries, expected {len}", v.len()),
        ));
        return;
    }
    for (j, x) in v.iter().enumerate() {
        if !x.is_finite() {
            e.push(FieldError::new(
                format!("{name}[{j}]"),
                format!("must be finite, got {x}"),
            ));
        }
    }
}

fn check_seq(e: &mut Vec<FieldError>, name: &str, v: &[DVector<f64>], stages: usize, len: usize) {
    if v.len() != stages {
        e.push(FieldError::new(
            name,
            format!("has {} stages, expected {stages}", v.len()),
        ));
        return;
    }
    for (k, x) in v.iter().enumerate() {
        check_vec(e, &format!("{name}[{k}]"), x, len);
    }
}
