//! The interface every generated MPC force distribution (Sec. VI) implements, so that the
//! runtime can fill its parameters and call it without knowing its sizes.
//!
//! Parameters and results are exchanged as flat, row-major slices whose layouts are those of
//! `docs/formulation.md` ("Runtime parameters of one tick"); a generated solver owns them as
//! fixed-size arrays, so nothing here allocates.

/// Mode of a contact at one stage of the horizon (Sec. III).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum ContactMode {
    /// The contact supports the robot; its wrench constraints (eq. 3) apply.
    #[default]
    Balancing = 0,
    /// The foot is free; its wrench tracks the foot impedance wrench W_C,i,d.
    Interaction = 1,
}

/// Sizes of a generated problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MpcDims {
    /// n: joints.
    pub joints: usize,
    /// n_c: contacts.
    pub contacts: usize,
    /// w: wrench dimension of a contact.
    pub wrench_dim: usize,
    /// n_b: base coordinates.
    pub base_dofs: usize,
    /// N: horizon steps.
    pub steps: usize,
    /// Decision variables of the QP.
    pub variables: usize,
    /// General (two-sided) rows of the QP, with rows of interaction-mode contacts included.
    pub rows: usize,
}

impl MpcDims {
    /// Length of the task wrench W_T (eq. 8).
    pub const fn task_dim(&self) -> usize {
        self.base_dofs + self.wrench_dim * self.contacts
    }
}

/// The runtime parameters of one tick, as mutable row-major views into the solver's own
/// storage. Layouts (n joints, N steps, n_c contacts, w wrench dim, n_b base dofs):
#[derive(Debug)]
pub struct ParamsMut<'a> {
    /// theta (n): measured motor positions.
    pub theta: &'a mut [f64],
    /// theta_dot (n): measured motor velocities.
    pub theta_dot: &'a mut [f64],
    /// q ((N+1) x n): predicted link positions at stages 0..N.
    pub q: &'a mut [f64],
    /// q_dot ((N+1) x n).
    pub q_dot: &'a mut [f64],
    /// q_ddot ((N+1) x n); stage 0 unused.
    pub q_ddot: &'a mut [f64],
    /// q_dddot ((N+1) x n); stage 0 unused.
    pub q_dddot: &'a mut [f64],
    /// J_C,i,u (n_c x w x n_b).
    pub J_u: &'a mut [f64],
    /// J_C,i,l (n_c x w x w), columns in the contact's joint order, with the hip held
    /// still (the contact's own joints only).
    pub J_l: &'a mut [f64],
    /// J_x,l (n_b x n): base velocity per joint velocity with the hip held still.
    pub J_xl: &'a mut [f64],
    /// W_T at stages 1..N (N x task_dim).
    pub w_task: &'a mut [f64],
    /// dW_T/dt at stages 1..N.
    pub w_task_dot: &'a mut [f64],
    /// d2W_T/dt2 at stages 1..N.
    pub w_task_ddot: &'a mut [f64],
    /// Contact modes at stages 1..N (N x n_c).
    pub modes: &'a mut [ContactMode],
    /// tau_-1 (n): the motor torque applied over the last interval.
    pub tau_prev: &'a mut [f64],
}

/// Outcome of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MpcStatus {
    /// Optimal plan found.
    Solved,
    /// The hard constraints cannot all hold (only possible with hard rows in the spec).
    Infeasible,
    /// The iteration cap was reached; the plan is the best iterate.
    MaxIterations,
    /// The parameters gave a non-convex or numerically singular problem.
    NumericalError,
    /// A parameter was not finite.
    InvalidInput,
}

/// Result summary of one solve; the arrays are read through [`PredictiveSolver`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MpcReport {
    pub status: MpcStatus,
    /// Active-set iterations of the QP kernel.
    pub iterations: usize,
}

/// A generated MPC force distribution (Sec. VI): fill the parameters, solve, read the plan.
pub trait PredictiveSolver {
    /// The problem's sizes.
    fn dims(&self) -> MpcDims;
    /// The parameters of the next solve, to be filled in place.
    fn params_mut(&mut self) -> ParamsMut<'_>;
    /// Condenses and solves with the current parameters, warm-started from the previous
    /// working set unless [`PredictiveSolver::reset_warm_start`] was called.
    fn solve(&mut self) -> MpcReport;
    /// Forget the previous working set (the next solve starts cold).
    fn reset_warm_start(&mut self);
    /// The QP solution x = [tau_0; ...; tau_N-1; slacks] of the last solve.
    fn solution(&self) -> &[f64];
    /// The motor torque plan tau_0..tau_N-1 (N x n) of the last solve.
    fn plan(&self) -> &[f64] {
        let d = self.dims();
        &self.solution()[..d.joints * d.steps]
    }
    /// Predicted motor states Theta_0..Theta_N ((N+1) x 2n: theta then theta_dot per stage).
    fn states(&self) -> &[f64];
    /// Desired joint torque and its first and second derivatives for ES-pi / VES-pi, at
    /// stages 0..N ((N+1) x n each; stage 0 with the right limit, see docs/formulation.md).
    fn torque_reference(&self) -> (&[f64], &[f64], &[f64]);
    /// The QP objective 1/2 x'Hx + f'x + c of the last solve (the full J).
    fn objective(&self) -> f64;
}
