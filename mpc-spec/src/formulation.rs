//! The stage definitions of docs/formulation.md: P (eq. 22), the derived quantities, the
//! weighted cost residuals (eq. 26-33) and the constraint rows (eq. 3, 6) of one stage, each
//! as an affine map of that stage's (Theta_k, tau_k-1, tau_k-2).
//!
//! Both QPs (`reference`, `condensed`) are assembled from these stage definitions; what
//! they do independently is how Theta_k is expressed in the decision variables. The direct
//! evaluations here ([`simulate`], [`objective`], [`torque_reference`]) do not use the maps
//! and no QP matrix: they are the yardstick of both.

use nalgebra::{DMatrix, DVector};

use crate::model::{ActuatorModel, Discretization};
use crate::params::{ContactMode, TickParams};
use crate::{FieldError, Hardness, Spec, TaskWeights};

/// Outcome of a QP solve.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveStatus {
    Solved,
    /// Solved to the solver's reduced tolerances only.
    AlmostSolved,
    /// The hard constraints cannot all hold.
    Infeasible,
    /// Anything else (iteration limit, numerical trouble, bad input), with the reason.
    Failed(String),
}

impl SolveStatus {
    /// The exchange format's status name.
    pub fn name(&self) -> &'static str {
        match self {
            SolveStatus::Solved => "solved",
            SolveStatus::AlmostSolved => "almost_solved",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::Failed(_) => "failed",
        }
    }

    /// Solved or almost solved: the plan is usable.
    pub fn is_solved(&self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::AlmostSolved)
    }
}

/// value = Theta Theta_k + tau1 tau_k-1 + tau2 tau_k-2 + c: a stage quantity as an affine
/// map of the stage's own variables (for k = 1, tau_k-2 is the constant tau_-1).
#[derive(Debug, Clone, PartialEq)]
pub struct StageMap {
    pub Theta: DMatrix<f64>,
    pub tau1: DMatrix<f64>,
    pub tau2: DMatrix<f64>,
    pub c: DVector<f64>,
}

impl StageMap {
    fn zero(rows: usize, n: usize) -> StageMap {
        StageMap {
            Theta: DMatrix::zeros(rows, 2 * n),
            tau1: DMatrix::zeros(rows, n),
            tau2: DMatrix::zeros(rows, n),
            c: DVector::zeros(rows),
        }
    }

    /// L * self (a linear function of this quantity).
    pub fn left_mul(&self, L: &DMatrix<f64>) -> StageMap {
        StageMap {
            Theta: L * &self.Theta,
            tau1: L * &self.tau1,
            tau2: L * &self.tau2,
            c: L * &self.c,
        }
    }

    /// self - v (a constant offset).
    pub fn minus(mut self, v: &DVector<f64>) -> StageMap {
        self.c -= v;
        self
    }

    pub fn rows(&self) -> usize {
        self.c.len()
    }

    pub fn eval(
        &self,
        Theta: &DVector<f64>,
        tau1: &DVector<f64>,
        tau2: &DVector<f64>,
    ) -> DVector<f64> {
        &self.Theta * Theta + &self.tau1 * tau1 + &self.tau2 * tau2 + &self.c
    }
}

/// The cost terms of eq. 26-33.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostTerm {
    /// Gamma_T (eq. 28).
    Task,
    /// Gamma_T1 (eq. 31).
    TaskRate,
    /// Gamma_T2 (eq. 32-33).
    TaskAccel,
    /// R_tau |tau_k-1|^2 (eq. 26).
    MotorTorque,
    /// R_taudot |tau_dot_k-1|^2 (eq. 26).
    MotorTorqueRate,
    /// R_thetadot |theta_dot_k|^2 (eq. 26).
    MotorVelocity,
}

/// One cost term of a stage: 1/2 r' diag(weight) r with r = map(...); dt is in the weight.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedResidual {
    pub term: CostTerm,
    pub map: StageMap,
    pub weight: DVector<f64>,
}

/// The kinds of stage rows, in their order inside a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// -theta_dot_max <= theta_dot_k <= theta_dot_max (eq. 6).
    MotorVelocity,
    /// -tau_max <= tau_hat_k <= tau_max.
    JointTorque,
    /// The wrench rows (eq. 3) of contact i in balancing mode.
    Contact(usize),
}

/// A block of rows lower <= map(...) <= upper (infinite sides are +-inf).
#[derive(Debug, Clone, PartialEq)]
pub struct RowBlock {
    pub kind: RowKind,
    pub map: StageMap,
    pub lower: DVector<f64>,
    pub upper: DVector<f64>,
    pub hardness: Hardness,
}

/// Everything stage k (1..N) contributes: its cost terms and its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub k: usize,
    pub residuals: Vec<WeightedResidual>,
    pub rows: Vec<RowBlock>,
}

/// The per-tick quantities shared by every stage: the model, its discretization, the
/// contact wrench maps and P.
#[derive(Debug, Clone)]
pub struct Formulation<'a> {
    pub spec: &'a Spec,
    pub params: &'a TickParams,
    pub model: ActuatorModel,
    pub disc: Discretization,
    /// Joint indices I_i of each contact.
    pub contact_joints: Vec<Vec<usize>>,
    /// J_C,l (w n_c x n): the joint columns of the stacked contact Jacobians in the base
    /// coordinates of the balancer, contact i's rows J_C,i,l[:, I_i] - J_C,i,u J_x,l.
    pub J_C: DMatrix<f64>,
    /// Contact i's rows (w x n) of the damped inverse X = J_C (J_C' J_C + lambda^2 I)^-1 of
    /// J_C,l^T (Sec. VI.A): W_C = -X tau_hat.
    pub X: Vec<DMatrix<f64>>,
    /// `W_C,i = Wc[i] (Theta - Q)`, `Wc[i] = -X_i C[I_i, :]` (w x 2n, eq. 21).
    pub Wc: Vec<DMatrix<f64>>,
    /// W_T^pred = T tau_hat (eq. 21-22), task_dim x n: T = -S X.
    pub T: DMatrix<f64>,
    /// P = T [K, D] (eq. 22): W_T^pred = P (Theta - Q).
    pub P: DMatrix<f64>,
}

/// Damped inverse of J^T: X = J (J' J + lambda^2 I)^-1 (= J^-T when lambda = 0); None when
/// the regularized matrix is singular.
pub fn damped_inverse_transpose(J: &DMatrix<f64>, lambda: f64) -> Option<DMatrix<f64>> {
    let w = J.ncols();
    let M = J.transpose() * J + DMatrix::identity(w, w) * (lambda * lambda);
    // X' = M^-1 J' (M is symmetric).
    let Xt = M.lu().solve(&J.transpose())?;
    let X = Xt.transpose();
    if X.iter().all(|v| v.is_finite()) {
        Some(X)
    } else {
        None
    }
}

impl<'a> Formulation<'a> {
    /// Checks spec and parameters (every problem with its path) and computes the per-tick
    /// quantities.
    pub fn new(spec: &'a Spec, params: &'a TickParams) -> Result<Formulation<'a>, Vec<FieldError>> {
        spec.validate()?;
        let mut errors = Vec::new();
        let n = spec.n_joints();
        let w = spec.wrench_dim;
        if spec.horizon.steps == 0 {
            errors.push(FieldError::new("horizon.steps", "must be >= 1"));
        }
        let mut contact_joints = Vec::new();
        for (i, c) in spec.contacts.iter().enumerate() {
            if c.joints.len() != w {
                errors.push(FieldError::new(
                    format!("contacts[{i}].joints"),
                    format!("has {} joints, expected wrench_dim = {w}", c.joints.len()),
                ));
            }
            let mut idx = Vec::new();
            for (j, name) in c.joints.iter().enumerate() {
                match spec.joints.iter().position(|jt| &jt.name == name) {
                    Some(p) => idx.push(p),
                    None => errors.push(FieldError::new(
                        format!("contacts[{i}].joints[{j}]"),
                        format!("no joint named {name:?}"),
                    )),
                }
            }
            if w == 6 && c.cop.side.is_none() {
                errors.push(FieldError::new(
                    format!("contacts[{i}].cop.side"),
                    "is required when wrench_dim is 6",
                ));
            }
            contact_joints.push(idx);
        }
        if w != 3 && w != 6 {
            errors.push(FieldError::new(
                "wrench_dim",
                format!("must be 3 or 6, got {w}"),
            ));
        }
        for (name, tw) in [
            ("cost.task", Some(&spec.cost.task)),
            ("cost.task_rate", spec.cost.task_rate.as_ref()),
            ("cost.task_accel", spec.cost.task_accel.as_ref()),
        ] {
            if let Some(tw) = tw
                && tw.com.len() != spec.base_dofs
            {
                errors.push(FieldError::new(
                    format!("{name}.com"),
                    format!(
                        "has {} entries, expected base_dofs = {}",
                        tw.com.len(),
                        spec.base_dofs
                    ),
                ));
            }
        }
        let lambda = spec.cost.jacobian_damping;
        if !(lambda.is_finite() && lambda >= 0.0) {
            errors.push(FieldError::new(
                "cost.jacobian_damping",
                format!("must be a finite number >= 0, got {lambda}"),
            ));
        }
        let model = match ActuatorModel::of(spec) {
            Ok(m) => Some(m),
            Err(e) => {
                errors.extend(e);
                None
            }
        };
        let disc = model
            .as_ref()
            .and_then(|m| match m.discretize(spec.horizon.dt) {
                Ok(d) => Some(d),
                Err(e) => {
                    errors.push(e);
                    None
                }
            });
        let (Some(model), Some(disc)) = (model, disc) else {
            return Err(errors);
        };
        if !errors.is_empty() {
            return Err(errors);
        }
        params.validate(spec)?;

        let nc = spec.n_contacts();
        let J_C = coupled_joint_jacobian(params, &contact_joints, n);
        let Some(X_all) = damped_inverse_transpose(&J_C, lambda) else {
            return Err(vec![FieldError::new(
                "J_l",
                format!(
                    "J_C,l' J_C,l + lambda^2 I is singular (lambda = {lambda}; J_C,l from J_l, J_u and J_xl)"
                ),
            )]);
        };
        let X: Vec<DMatrix<f64>> = (0..nc).map(|i| X_all.rows(i * w, w).into_owned()).collect();
        let Wc = X.iter().map(|Xi| -(Xi * &model.C)).collect();
        // T = -S X (eq. 21-22), S = [J_u,1' ... J_u,nc'; I]; P = T [K, D].
        let nb = spec.base_dofs;
        let mut T = DMatrix::zeros(spec.task_dim(), n);
        for (i, Xi) in X.iter().enumerate() {
            let base = -(params.J_u[i].transpose() * Xi);
            let mut top = T.view_mut((0, 0), (nb, n));
            top += base;
            T.view_mut((nb + i * w, 0), (w, n)).copy_from(&(-Xi));
        }
        let P = &T * &model.C;
        Ok(Formulation {
            spec,
            params,
            model,
            disc,
            contact_joints,
            J_C,
            X,
            Wc,
            T,
            P,
        })
    }

    pub fn n(&self) -> usize {
        self.spec.n_joints()
    }

    pub fn N(&self) -> usize {
        self.spec.horizon.steps
    }

    /// Diagonal task weight of a stage by mode (docs "Cost"): com weights, then for each
    /// contact `interaction` if it is in interaction mode, else 0.
    pub fn task_weight(&self, tw: &TaskWeights, k: usize) -> DVector<f64> {
        let nb = self.spec.base_dofs;
        let w = self.spec.wrench_dim;
        let mut g = DVector::zeros(self.spec.task_dim());
        for (j, &v) in tw.com.iter().enumerate() {
            g[j] = v;
        }
        for (i, mode) in self.params.modes[k - 1].iter().enumerate() {
            if *mode == ContactMode::Interaction {
                g.rows_mut(nb + i * w, w).fill(tw.interaction);
            }
        }
        g
    }

    /// Theta_dot_k, left limit: A* Theta_k + B* tau_k-1 + G* Q_k.
    pub fn Theta_dot_map(&self, k: usize) -> StageMap {
        let m = &self.model;
        let mut s = StageMap::zero(2 * self.n(), self.n());
        s.Theta.copy_from(&m.A_star);
        s.tau1.copy_from(&m.B_star);
        s.c = &m.G_star * self.params.Q(k);
        s
    }

    /// tau_dot_k-1 = (tau_k-1 - tau_k-2) / dt (backward difference).
    pub fn tau_dot_map(&self) -> StageMap {
        let n = self.n();
        let dt = self.spec.horizon.dt;
        let mut s = StageMap::zero(n, n);
        s.tau1 = DMatrix::identity(n, n) / dt;
        s.tau2 = -DMatrix::identity(n, n) / dt;
        s
    }

    /// Theta_ddot_k = A* Theta_dot_k + B* tau_dot_k-1 + G* Q_dot_k (eq. 33).
    pub fn Theta_ddot_map(&self, k: usize) -> StageMap {
        let m = &self.model;
        let mut s = self.Theta_dot_map(k).left_mul(&m.A_star);
        let r = self.tau_dot_map().left_mul(&m.B_star);
        s.tau1 += r.tau1;
        s.tau2 += r.tau2;
        s.c += &m.G_star * self.params.Q_dot(k);
        s
    }

    /// tau_hat_k = C (Theta_k - Q_k) (eq. 5).
    pub fn tau_hat_map(&self, k: usize) -> StageMap {
        let mut s = StageMap::zero(self.n(), self.n());
        s.Theta.copy_from(&self.model.C);
        s.c = -(&self.model.C * self.params.Q(k));
        s
    }

    /// theta_dot_k = [0, I] Theta_k.
    pub fn theta_dot_map(&self) -> StageMap {
        let n = self.n();
        let mut s = StageMap::zero(n, n);
        for i in 0..n {
            s.Theta[(i, n + i)] = 1.0;
        }
        s
    }

    /// The cost terms of stage k (1..N), weights times dt (eq. 27 as a right-endpoint sum).
    pub fn stage_residuals(&self, k: usize) -> Vec<WeightedResidual> {
        let n = self.n();
        let dt = self.spec.horizon.dt;
        let p = self.params;
        let cost = &self.spec.cost;
        let mut out = Vec::new();
        let mut push = |term, map: StageMap, weight: DVector<f64>| {
            if weight.iter().any(|&v| v != 0.0) {
                out.push(WeightedResidual { term, map, weight });
            }
        };
        // r_k = P (Theta_k - Q_k) - W_T,k (eq. 28)
        let mut r = StageMap::zero(self.P.nrows(), n);
        r.Theta.copy_from(&self.P);
        r.c = -(&self.P * p.Q(k)) - &p.w_task[k - 1];
        push(CostTerm::Task, r, self.task_weight(&cost.task, k) * dt);
        if let Some(tw) = &cost.task_rate {
            // r1_k = P (Theta_dot_k - Q_dot_k) - W_T_dot,k (eq. 31)
            let r1 = self
                .Theta_dot_map(k)
                .minus(&p.Q_dot(k))
                .left_mul(&self.P)
                .minus(&p.w_task_dot[k - 1]);
            push(CostTerm::TaskRate, r1, self.task_weight(tw, k) * dt);
        }
        if let Some(tw) = &cost.task_accel {
            // r2_k = P (Theta_ddot_k - Q_ddot_k) - W_T_ddot,k (eq. 32-33)
            let r2 = self
                .Theta_ddot_map(k)
                .minus(&p.Q_ddot(k))
                .left_mul(&self.P)
                .minus(&p.w_task_ddot[k - 1]);
            push(CostTerm::TaskAccel, r2, self.task_weight(tw, k) * dt);
        }
        let reg = &cost.regularization;
        let mut u = StageMap::zero(n, n);
        u.tau1 = DMatrix::identity(n, n);
        push(
            CostTerm::MotorTorque,
            u,
            DVector::from_element(n, reg.motor_torque * dt),
        );
        push(
            CostTerm::MotorTorqueRate,
            self.tau_dot_map(),
            DVector::from_element(n, reg.motor_torque_rate * dt),
        );
        push(
            CostTerm::MotorVelocity,
            self.theta_dot_map(),
            DVector::from_element(n, reg.motor_velocity * dt),
        );
        out
    }

    /// The rows of stage k (1..N) in the doc's order: motor velocity, joint torque, then
    /// the wrench rows of each contact in balancing mode.
    pub fn stage_rows(&self, k: usize) -> Vec<RowBlock> {
        let spec = self.spec;
        let vmax =
            DVector::from_iterator(self.n(), spec.joints.iter().map(|j| j.motor_velocity_max));
        let tmax =
            DVector::from_iterator(self.n(), spec.joints.iter().map(|j| j.spring_torque_max));
        let mut rows = vec![
            RowBlock {
                kind: RowKind::MotorVelocity,
                map: self.theta_dot_map(),
                lower: -&vmax,
                upper: vmax,
                hardness: spec.constraints.motor_velocity,
            },
            RowBlock {
                kind: RowKind::JointTorque,
                map: self.tau_hat_map(k),
                lower: -&tmax,
                upper: tmax,
                hardness: spec.constraints.spring_torque,
            },
        ];
        let Q = self.params.Q(k);
        for (i, mode) in self.params.modes[k - 1].iter().enumerate() {
            if *mode != ContactMode::Balancing {
                continue;
            }
            let (Gc, lower, upper) = contact_wrench_rows(spec, i);
            let mut W = StageMap::zero(spec.wrench_dim, self.n());
            W.Theta.copy_from(&self.Wc[i]);
            W.c = -(&self.Wc[i] * &Q);
            rows.push(RowBlock {
                kind: RowKind::Contact(i),
                map: W.left_mul(&Gc),
                lower,
                upper,
                hardness: spec.constraints.contact,
            });
        }
        rows
    }

    pub fn stage(&self, k: usize) -> Stage {
        Stage {
            k,
            residuals: self.stage_residuals(k),
            rows: self.stage_rows(k),
        }
    }

    /// Number of soft rows over the horizon = number of slacks.
    pub fn n_slacks(&self) -> usize {
        (1..=self.N())
            .flat_map(|k| self.stage_rows(k))
            .filter(|b| b.hardness == Hardness::Soft)
            .map(|b| b.map.rows())
            .sum()
    }

    /// tau_j of a flat plan [tau_0; ...; tau_N-1]; j = -1 is tau_prev.
    pub fn tau(&self, plan: &DVector<f64>, j: isize) -> DVector<f64> {
        tau_of(self.params, plan, j)
    }
}

fn tau_of(params: &TickParams, plan: &DVector<f64>, j: isize) -> DVector<f64> {
    let n = params.tau_prev.len();
    if j < 0 {
        params.tau_prev.clone()
    } else {
        plan.rows(j as usize * n, n).into_owned()
    }
}

/// The contact wrench rows of eq. 3 as G_C W with bounds (docs "Constraints", item 3).
pub fn contact_wrench_rows(spec: &Spec, i: usize) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let c = &spec.contacts[i];
    let (mu, heel, toe) = (c.friction, c.cop.heel, c.cop.toe);
    let inf = f64::INFINITY;
    let rows: Vec<(Vec<f64>, f64, f64)> = if spec.wrench_dim == 3 {
        // (f_x, f_z, m_y)
        vec![
            (vec![0.0, 1.0, 0.0], c.normal_force_min, c.normal_force_max),
            (vec![1.0, -mu, 0.0], -inf, 0.0),
            (vec![-1.0, -mu, 0.0], -inf, 0.0),
            (vec![0.0, -toe, -1.0], -inf, 0.0),
            (vec![0.0, -heel, 1.0], -inf, 0.0),
        ]
    } else {
        // (f_x, f_y, f_z, m_x, m_y, m_z); inscribed friction pyramid mu' = mu / sqrt(2).
        let m = mu / 2f64.sqrt();
        let side = c.cop.side.unwrap_or(0.0);
        vec![
            (
                vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                c.normal_force_min,
                c.normal_force_max,
            ),
            (vec![1.0, 0.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            (vec![-1.0, 0.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            (vec![0.0, 1.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            (vec![0.0, -1.0, -m, 0.0, 0.0, 0.0], -inf, 0.0),
            (vec![0.0, 0.0, -toe, 0.0, -1.0, 0.0], -inf, 0.0),
            (vec![0.0, 0.0, -heel, 0.0, 1.0, 0.0], -inf, 0.0),
            (vec![0.0, 0.0, -side, 1.0, 0.0, 0.0], -inf, 0.0),
            (vec![0.0, 0.0, -side, -1.0, 0.0, 0.0], -inf, 0.0),
        ]
    };
    let w = spec.wrench_dim;
    let G = DMatrix::from_fn(rows.len(), w, |r, j| rows[r].0[j]);
    let l = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let u = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.2));
    (G, l, u)
}

/// Predicted motor states Theta_0..Theta_N.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub Theta: Vec<DVector<f64>>,
}

fn check_plan(f: &Formulation, plan: &DVector<f64>) -> Result<(), Vec<FieldError>> {
    let expected = f.N() * f.n();
    if plan.len() != expected {
        return Err(vec![FieldError::new(
            "plan",
            format!("has {} entries, expected N n = {expected}", plan.len()),
        )]);
    }
    Ok(())
}

/// Theta_0..Theta_N by the discrete dynamics Theta_k+1 = A_d Theta_k + B_d tau_k + E_d Q_k.
pub fn simulate(
    spec: &Spec,
    params: &TickParams,
    plan: &DVector<f64>,
) -> Result<Trajectory, Vec<FieldError>> {
    let f = Formulation::new(spec, params)?;
    check_plan(&f, plan)?;
    Ok(simulate_with(&f, plan))
}

fn simulate_with(f: &Formulation, plan: &DVector<f64>) -> Trajectory {
    let mut Theta = vec![f.params.Theta_0()];
    for k in 0..f.N() {
        let next = f
            .disc
            .step(&Theta[k], &f.tau(plan, k as isize), &f.params.Q(k));
        Theta.push(next);
    }
    Trajectory { Theta }
}

/// W_T^pred from a joint torque (or its derivative) by its definition, without P: the
/// contact wrenches solve the statics tau = -J_C,l' W_C (eq. 10, damped as in Sec. VI.A),
/// the base rows sum them, sum_i J_C,i,u' W_C,i (eq. 22).
fn predicted_task_wrench(f: &Formulation, tau: &DVector<f64>) -> DVector<f64> {
    let (nb, w) = (f.spec.base_dofs, f.spec.wrench_dim);
    let n = tau.len();
    let J = &f.J_C;
    let lambda = f.spec.cost.jacobian_damping;
    // W_C = -J (J'J + lambda^2 I)^-1 tau, by Cholesky of the normal matrix.
    let N = J.transpose() * J + DMatrix::identity(n, n) * (lambda * lambda);
    let y = N
        .cholesky()
        .map_or_else(|| DVector::from_element(n, f64::NAN), |c| c.solve(tau));
    let W_C = -(J * y);
    let mut W_T = DVector::zeros(f.spec.task_dim());
    for i in 0..f.spec.n_contacts() {
        let Wi = W_C.rows(i * w, w);
        let mut base = W_T.rows_mut(0, nb);
        base += f.params.J_u[i].transpose() * Wi;
        W_T.rows_mut(nb + i * w, w).copy_from(&Wi);
    }
    W_T
}

/// J_C,l (w n_c x n) from the parameters: contact i's rows are its hip-held J_C,i,l on its
/// own joints I_i, minus the coupling J_C,i,u J_x,l that the base coordinates (CoM and hip
/// orientation) put on every joint (docs "Contact wrenches and P").
pub fn coupled_joint_jacobian(
    params: &TickParams,
    contact_joints: &[Vec<usize>],
    n: usize,
) -> DMatrix<f64> {
    let w = params.J_l.first().map_or(0, |J| J.nrows());
    let mut J_C = DMatrix::zeros(w * contact_joints.len(), n);
    for (i, idx) in contact_joints.iter().enumerate() {
        let mut rows = J_C.rows_mut(i * w, w);
        rows -= &params.J_u[i] * &params.J_xl;
        for (c, &j) in idx.iter().enumerate() {
            for r in 0..w {
                rows[(r, j)] += params.J_l[i][(r, c)];
            }
        }
    }
    J_C
}

/// Appends sqrt(dt g) .* r: the weighted residual whose half squared norm is the term.
fn push_weighted(out: &mut Vec<f64>, r: &DVector<f64>, g: &DVector<f64>, dt: f64) {
    out.extend(r.iter().zip(g.iter()).map(|(a, w)| a * (dt * w).sqrt()));
}

/// The stacked weighted residuals R(plan) of every cost term (eq. 26-33), evaluated
/// directly by simulating: the objective without slacks is 1/2 |R|^2.
pub fn weighted_residuals(
    spec: &Spec,
    params: &TickParams,
    plan: &DVector<f64>,
) -> Result<DVector<f64>, Vec<FieldError>> {
    let f = Formulation::new(spec, params)?;
    check_plan(&f, plan)?;
    Ok(weighted_residuals_with(&f, plan))
}

fn weighted_residuals_with(f: &Formulation, plan: &DVector<f64>) -> DVector<f64> {
    let (spec, params) = (f.spec, f.params);
    let traj = simulate_with(f, plan);
    let m = &f.model;
    let dt = spec.horizon.dt;
    let cost = &spec.cost;
    let reg = &cost.regularization;
    let n = f.n();
    let mut R = Vec::new();
    for k in 1..=f.N() {
        let Theta = &traj.Theta[k];
        let tau1 = f.tau(plan, k as isize - 1);
        let tau2 = f.tau(plan, k as isize - 2);
        let (Q, Q_dot, Q_ddot) = (params.Q(k), params.Q_dot(k), params.Q_ddot(k));
        let Theta_dot = m.derivative(Theta, &tau1, &Q);
        let tau_dot = (&tau1 - &tau2) / dt;
        let Theta_ddot = &m.A_star * &Theta_dot + &m.B_star * &tau_dot + &m.G_star * &Q_dot;
        let r = predicted_task_wrench(f, &(&m.C * (Theta - &Q))) - &params.w_task[k - 1];
        push_weighted(&mut R, &r, &f.task_weight(&cost.task, k), dt);
        if let Some(tw) = &cost.task_rate {
            let r1 = predicted_task_wrench(f, &(&m.C * (&Theta_dot - &Q_dot)))
                - &params.w_task_dot[k - 1];
            push_weighted(&mut R, &r1, &f.task_weight(tw, k), dt);
        }
        if let Some(tw) = &cost.task_accel {
            let r2 = predicted_task_wrench(f, &(&m.C * (&Theta_ddot - &Q_ddot)))
                - &params.w_task_ddot[k - 1];
            push_weighted(&mut R, &r2, &f.task_weight(tw, k), dt);
        }
        let all = |v: f64| DVector::from_element(n, v);
        push_weighted(&mut R, &tau1, &all(reg.motor_torque), dt);
        push_weighted(&mut R, &tau_dot, &all(reg.motor_torque_rate), dt);
        push_weighted(
            &mut R,
            &Theta.rows(n, n).into_owned(),
            &all(reg.motor_velocity),
            dt,
        );
    }
    DVector::from_vec(R)
}

/// The full objective J of the doc (eq. 26-33, with its constant), evaluated directly:
/// simulate, then sum the stage terms from their definitions,
/// J = 1/2 |R(plan)|^2 + rho/2 |s|^2. `slacks` are the soft rows' slacks in row order
/// (their count is [`Formulation::n_slacks`]).
pub fn objective(
    spec: &Spec,
    params: &TickParams,
    plan: &DVector<f64>,
    slacks: &DVector<f64>,
) -> Result<f64, Vec<FieldError>> {
    let f = Formulation::new(spec, params)?;
    check_plan(&f, plan)?;
    let ns = f.n_slacks();
    if slacks.len() != ns {
        return Err(vec![FieldError::new(
            "slacks",
            format!("has {} entries, expected {ns}", slacks.len()),
        )]);
    }
    let R = weighted_residuals_with(&f, plan);
    Ok(0.5 * R.norm_squared() + 0.5 * spec.constraints.soft_weight * slacks.norm_squared())
}

/// tau_d, tau_d_dot, tau_d_ddot at stages 0..N (docs "Outputs of a solve").
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueReference {
    pub tau_d: Vec<DVector<f64>>,
    pub tau_d_dot: Vec<DVector<f64>>,
    pub tau_d_ddot: Vec<DVector<f64>>,
}

/// The desired joint torque and its derivatives from a plan: stage 0 with the right limit
/// (tau_0 about to be applied), stages 1..N with the left limit (tau_k-1).
pub fn torque_reference(
    spec: &Spec,
    params: &TickParams,
    plan: &DVector<f64>,
) -> Result<TorqueReference, Vec<FieldError>> {
    let f = Formulation::new(spec, params)?;
    check_plan(&f, plan)?;
    let traj = simulate_with(&f, plan);
    let m = &f.model;
    let dt = spec.horizon.dt;
    let mut out = TorqueReference {
        tau_d: Vec::new(),
        tau_d_dot: Vec::new(),
        tau_d_ddot: Vec::new(),
    };
    for k in 0..=f.N() {
        // The input in force at t_k: tau_0 at stage 0 (right limit), else tau_k-1.
        let j = if k == 0 { 0 } else { k as isize - 1 };
        let (u, u_before) = (f.tau(plan, j), f.tau(plan, j - 1));
        let Theta = &traj.Theta[k];
        let (Q, Q_dot, Q_ddot) = (params.Q(k), params.Q_dot(k), params.Q_ddot(k));
        let Theta_dot = m.derivative(Theta, &u, &Q);
        let Theta_ddot =
            &m.A_star * &Theta_dot + &m.B_star * ((&u - &u_before) / dt) + &m.G_star * &Q_dot;
        out.tau_d.push(&m.C * (Theta - &Q));
        out.tau_d_dot.push(&m.C * (&Theta_dot - &Q_dot));
        out.tau_d_ddot.push(&m.C * (&Theta_ddot - &Q_ddot));
    }
    Ok(out)
}
