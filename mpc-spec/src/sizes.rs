//! Problem sizes of the MPC QP of a spec: decision variables and constraint rows by kind.
//!
//! The counts are the maxima the fixed-size solver is built for: every contact is assumed
//! in balancing mode at every stage (a contact in interaction mode keeps its rows, relaxed).
//! Arithmetic saturates, so sizes of an unvalidated spec never panic.

use crate::{Hardness, Spec};

/// Sizes of the QP of one spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProblemSizes {
    /// Joints N_J (eq. 1).
    pub n: usize,
    /// Contacts N_C (eq. 2).
    pub n_c: usize,
    /// Horizon steps N (Sec. VI.D).
    pub N: usize,
    /// Dimension of one contact wrench W_C,i: 3 planar, 6 spatial.
    pub wrench_dim: usize,
    /// Length of the task wrench W_T (eq. 8): base_dofs + wrench_dim * n_c.
    pub task_dim: usize,
    /// The motor torque plan tau_m,0 .. tau_m,N-1: n * N.
    pub plan: usize,
    /// Simple bounds |tau_m,k| <= tau_m,max on the plan (eq. 7): n * N, always hard.
    pub motor_torque_bounds: usize,
    /// Two-sided rows |theta_dot_k| <= theta_dot_max, stages k = 1..N (eq. 6): n * N.
    pub motor_velocity_rows: usize,
    /// Two-sided rows |K (theta_k - q_k) + D (theta_dot_k - q_dot_k)| <= tau_max,
    /// stages k = 1..N (eq. 5): n * N.
    pub spring_torque_rows: usize,
    /// Contact rows (eq. 3) of one contact at one stage: 5 planar (one two-sided normal
    /// force row, two friction, two centre of pressure), 9 spatial (one normal, four
    /// friction pyramid, four centre of pressure).
    pub contact_rows_per_contact: usize,
    /// Contact rows (eq. 3) of the horizon: N * n_c * contact_rows_per_contact.
    pub contact_rows: usize,
    /// General rows: motor_velocity_rows + spring_torque_rows + contact_rows.
    pub rows: usize,
    /// One slack per row of a kind declared soft (two-sided rows also get one).
    pub slacks: usize,
    /// Decision variables: plan + slacks.
    pub variables: usize,
}

impl ProblemSizes {
    /// Sizes of the QP of `spec`.
    pub fn of(spec: &Spec) -> ProblemSizes {
        let n = spec.joints.len();
        let n_c = spec.contacts.len();
        let N = spec.horizon.steps;
        let wrench_dim = spec.wrench_dim;
        let task_dim = spec
            .base_dofs
            .saturating_add(wrench_dim.saturating_mul(n_c));
        let plan = n.saturating_mul(N);
        let contact_rows_per_contact = contact_rows_per_contact(wrench_dim);
        let contact_rows = N
            .saturating_mul(n_c)
            .saturating_mul(contact_rows_per_contact);
        let c = &spec.constraints;
        let soft = |h: Hardness, rows: usize| if h == Hardness::Soft { rows } else { 0 };
        let slacks = soft(c.motor_velocity, plan)
            .saturating_add(soft(c.spring_torque, plan))
            .saturating_add(soft(c.contact, contact_rows));
        ProblemSizes {
            n,
            n_c,
            N,
            wrench_dim,
            task_dim,
            plan,
            motor_torque_bounds: plan,
            motor_velocity_rows: plan,
            spring_torque_rows: plan,
            contact_rows_per_contact,
            contact_rows,
            rows: plan.saturating_mul(2).saturating_add(contact_rows),
            slacks,
            variables: plan.saturating_add(slacks),
        }
    }
}

/// Rows of eq. 3 per contact and stage: normal force, friction, centre of pressure.
/// Planar: 1 + 2 + 2; spatial: 1 + 4 + 4 (pyramid and rectangular sole). 0 for any other
/// wrench dimension (rejected by validation).
pub fn contact_rows_per_contact(wrench_dim: usize) -> usize {
    match wrench_dim {
        3 => 5,
        6 => 9,
        _ => 0,
    }
}
