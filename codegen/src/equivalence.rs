//! The equivalence check between a generated solver and the clarabel reference
//! (`mpc_spec::reference`), as one public call so that a user who writes a new spec gets the
//! same proof for it:
//!
//! ```ignore
//! let spec = mpc_spec::Spec::load("specs/my_robot.json")?;
//! let mut solver = Box::new(my_robot::Solver::new()?);
//! let report = mpc_codegen::equivalence::check(&spec, solver.as_mut(), &Options::default());
//! assert!(report.passed(), "{report}");
//! ```
//!
//! Nothing here assumes a particular robot: sizes come from the spec and the solver's dims.

use std::fmt;

use mpc_runtime::mpc::{ContactMode as RtMode, MpcStatus, PredictiveSolver};
use mpc_spec::formulation::{Formulation, SolveStatus};
use mpc_spec::params::{ContactMode, TickParams};
use mpc_spec::random::{InstanceOptions, seeded_params};
use mpc_spec::{Hardness, Spec};
use nalgebra::DVector;

/// What to check, and how tightly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Number of random instances.
    pub count: usize,
    /// Seed of the instance family (`mpc_spec::random::seeded_params`).
    pub seed: u64,
    /// Mix of special situations in the instances.
    pub instances: InstanceOptions,
    /// Plans agree when max |plan - ref| <= plan_tol (1 + max |ref|).
    pub plan_tol: f64,
    /// Objectives agree when |J - J_ref| <= objective_tol max(1, |J_ref|).
    pub objective_tol: f64,
    /// Hard rows and bounds hold to this.
    pub constraint_tol: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            count: 1000,
            seed: 1,
            instances: InstanceOptions::default(),
            plan_tol: 1e-6,
            objective_tol: 1e-7,
            constraint_tol: 1e-8,
        }
    }
}

/// One instance where the two disagree.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    pub index: usize,
    pub what: String,
}

/// Outcome of [`check`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    pub instances: usize,
    /// Instances both solved.
    pub solved: usize,
    /// Instances both reported infeasible.
    pub infeasible: usize,
    /// Instances the reference could not decide (clarabel not converged): skipped.
    pub undecided: usize,
    pub max_plan_error: f64,
    pub max_objective_error: f64,
    pub max_violation: f64,
    /// Instances whose plans differ by more than the tolerance although the generated plan
    /// is feasible and its cost, evaluated independently ([`plan_cost`]), is no higher than
    /// the reference's: the difference lies along directions the cost barely weighs, where
    /// clarabel's interior-point answer is the less accurate of the two.
    pub flat_differences: usize,
    /// Instances where the generated plan's independently evaluated cost is lower than the
    /// reference's objective by more than the tolerance: clarabel stopped short of the optimum.
    pub reference_suboptimal: usize,
    /// Mean kernel iterations of the cold and of the warm solves.
    pub cold_iterations: f64,
    pub warm_iterations: f64,
    pub mismatches: Vec<Mismatch>,
}

impl Report {
    /// True when no instance disagreed and most were decided.
    pub fn passed(&self) -> bool {
        self.mismatches.is_empty() && self.undecided * 20 <= self.instances
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} instances: {} solved, {} infeasible, {} undecided by the reference",
            self.instances, self.solved, self.infeasible, self.undecided
        )?;
        writeln!(
            f,
            "max plan error {:.3e} (relative to 1 + |plan|), max objective error {:.3e} (relative), max hard violation {:.3e}",
            self.max_plan_error, self.max_objective_error, self.max_violation
        )?;
        writeln!(
            f,
            "mean kernel iterations: cold {:.1}, warm {:.1}",
            self.cold_iterations, self.warm_iterations
        )?;
        writeln!(
            f,
            "{} plans differ beyond the tolerance only along flat directions (generated cost <= reference cost)",
            self.flat_differences
        )?;
        writeln!(
            f,
            "{} instances where the reference stopped short of the optimum (generated cost lower)",
            self.reference_suboptimal
        )?;
        for m in self.mismatches.iter().take(20) {
            writeln!(f, "instance {}: {}", m.index, m.what)?;
        }
        Ok(())
    }
}

/// Copies dynamic-size parameters into a generated solver's fixed arrays. False when the
/// sizes do not match the solver.
pub fn load_params(solver: &mut dyn PredictiveSolver, params: &TickParams) -> bool {
    let p = solver.params_mut();
    let flat = |rows: &[DVector<f64>]| {
        rows.iter()
            .flat_map(|r| r.iter().copied())
            .collect::<Vec<_>>()
    };
    let mat_rows = |ms: &[nalgebra::DMatrix<f64>]| {
        ms.iter()
            .flat_map(|m| (0..m.nrows()).flat_map(move |r| (0..m.ncols()).map(move |c| m[(r, c)])))
            .collect::<Vec<_>>()
    };
    let J_xl = &params.J_xl;
    let pairs: [(&mut [f64], Vec<f64>); 13] = [
        (p.theta, params.theta.iter().copied().collect()),
        (p.theta_dot, params.theta_dot.iter().copied().collect()),
        (p.q, flat(&params.q)),
        (p.q_dot, flat(&params.q_dot)),
        (p.q_ddot, flat(&params.q_ddot)),
        (p.q_dddot, flat(&params.q_dddot)),
        (p.J_u, mat_rows(&params.J_u)),
        (p.J_l, mat_rows(&params.J_l)),
        (p.J_xl, mat_rows(std::slice::from_ref(J_xl))),
        (p.w_task, flat(&params.w_task)),
        (p.w_task_dot, flat(&params.w_task_dot)),
        (p.w_task_ddot, flat(&params.w_task_ddot)),
        (p.tau_prev, params.tau_prev.iter().copied().collect()),
    ];
    for (dst, src) in pairs {
        if dst.len() != src.len() {
            return false;
        }
        dst.copy_from_slice(&src);
    }
    let modes: Vec<RtMode> = params
        .modes
        .iter()
        .flatten()
        .map(|m| match m {
            ContactMode::Balancing => RtMode::Balancing,
            ContactMode::Interaction => RtMode::Interaction,
        })
        .collect();
    if p.modes.len() != modes.len() {
        return false;
    }
    p.modes.copy_from_slice(&modes);
    true
}

/// The parameters a solver holds, as dynamic-size parameters (the inverse of
/// [`load_params`]): the tick a controller gave it can be checked against the reference.
pub fn read_params(solver: &mut dyn PredictiveSolver) -> TickParams {
    let d = solver.dims();
    let (n, N, nc, w, nb) = (d.joints, d.steps, d.contacts, d.wrench_dim, d.base_dofs);
    let td = d.task_dim();
    let p = solver.params_mut();
    let vec = |s: &[f64]| DVector::from_column_slice(s);
    let rows = |s: &[f64], len: usize| s.chunks_exact(len).map(vec).collect::<Vec<_>>();
    let mats = |s: &[f64], r: usize, c: usize| {
        s.chunks_exact(r * c)
            .map(|m| nalgebra::DMatrix::from_row_slice(r, c, m))
            .collect::<Vec<_>>()
    };
    TickParams {
        theta: vec(p.theta),
        theta_dot: vec(p.theta_dot),
        q: rows(p.q, n),
        q_dot: rows(p.q_dot, n),
        q_ddot: rows(p.q_ddot, n),
        q_dddot: rows(p.q_dddot, n),
        J_u: mats(p.J_u, w, nb),
        J_l: mats(p.J_l, w, w),
        J_xl: nalgebra::DMatrix::from_row_slice(nb, n, p.J_xl),
        w_task: rows(p.w_task, td),
        w_task_dot: rows(p.w_task_dot, td),
        w_task_ddot: rows(p.w_task_ddot, td),
        modes: p
            .modes
            .chunks_exact(nc.max(1))
            .take(N)
            .map(|s| {
                s.iter()
                    .map(|m| match m {
                        RtMode::Balancing => ContactMode::Balancing,
                        RtMode::Interaction => ContactMode::Interaction,
                    })
                    .collect()
            })
            .collect(),
        tau_prev: vec(p.tau_prev),
    }
}

/// Largest violation of the hard rows and of the torque bounds by `plan`.
pub fn hard_violation(spec: &Spec, params: &TickParams, plan: &DVector<f64>) -> f64 {
    let Ok(f) = Formulation::new(spec, params) else {
        return f64::INFINITY;
    };
    let Ok(traj) = mpc_spec::formulation::simulate(spec, params, plan) else {
        return f64::INFINITY;
    };
    let n = spec.n_joints();
    let mut worst: f64 = 0.0;
    for (i, v) in plan.iter().enumerate() {
        let max = spec.joints[i % n].motor_torque_max;
        worst = worst.max(v.abs() - max);
    }
    for k in 1..=spec.horizon.steps {
        let tau1 = f.tau(plan, k as isize - 1);
        let tau2 = f.tau(plan, k as isize - 2);
        for block in f.stage_rows(k) {
            if block.hardness != Hardness::Hard {
                continue;
            }
            let value = block.map.eval(&traj.Theta[k], &tau1, &tau2);
            for r in 0..value.len() {
                worst = worst
                    .max(block.lower[r] - value[r])
                    .max(value[r] - block.upper[r]);
            }
        }
    }
    worst
}

/// The full objective J of a plan evaluated from the formulation's definitions (simulation,
/// stage residuals) with every soft row's optimal slack, the distance of the row to its
/// interval: independent of any QP matrix or solver.
pub fn plan_cost(spec: &Spec, params: &TickParams, plan: &DVector<f64>) -> f64 {
    let (Ok(f), Ok(traj)) = (
        Formulation::new(spec, params),
        mpc_spec::formulation::simulate(spec, params, plan),
    ) else {
        return f64::INFINITY;
    };
    let Ok(R) = mpc_spec::formulation::weighted_residuals(spec, params, plan) else {
        return f64::INFINITY;
    };
    let rho = spec.constraints.soft_weight;
    let mut soft = 0.0;
    for k in 1..=spec.horizon.steps {
        let tau1 = f.tau(plan, k as isize - 1);
        let tau2 = f.tau(plan, k as isize - 2);
        for block in f.stage_rows(k) {
            if block.hardness != Hardness::Soft {
                continue;
            }
            let value = block.map.eval(&traj.Theta[k], &tau1, &tau2);
            for r in 0..value.len() {
                let gap = (block.lower[r] - value[r])
                    .max(value[r] - block.upper[r])
                    .max(0.0);
                soft += 0.5 * rho * gap * gap;
            }
        }
    }
    0.5 * R.norm_squared() + soft
}

/// The instance `dt` seconds later, to first order: motor and link positions advanced by
/// their velocities, task wrenches by their rates; modes unchanged.
pub fn next_tick(params: &TickParams, dt: f64) -> TickParams {
    let mut next = params.clone();
    next.theta += &params.theta_dot * dt;
    for (q, q_dot) in next.q.iter_mut().zip(&params.q_dot) {
        *q += q_dot * dt;
    }
    for (q_dot, q_ddot) in next.q_dot.iter_mut().zip(&params.q_ddot) {
        *q_dot += q_ddot * dt;
    }
    for (w, w_dot) in next.w_task.iter_mut().zip(&params.w_task_dot) {
        *w += w_dot * dt;
    }
    next
}

/// Runs `opts.count` instances through the reference and `solver`, alternating cold starts
/// on random instances and warm starts on the same instance one tick later.
pub fn check(spec: &Spec, solver: &mut dyn PredictiveSolver, opts: &Options) -> Report {
    let mut report = Report {
        instances: opts.count,
        ..Report::default()
    };
    let (mut cold, mut warm) = ((0usize, 0usize), (0usize, 0usize));
    let fail = |report: &mut Report, index: usize, what: String| {
        report.mismatches.push(Mismatch { index, what });
    };
    let mut previous: Option<TickParams> = None;
    for index in 0..opts.count {
        // Even instances start cold from a fresh random instance; odd ones warm-start on the
        // previous instance one control tick later, as the solver is used on a robot.
        let params = match previous.take() {
            Some(p) if index % 2 == 1 => next_tick(&p, 1e-3),
            _ => seeded_params(spec, opts.seed, index as u64, &opts.instances),
        };
        previous = Some(params.clone());
        let reference = mpc_spec::reference::solve(spec, &params);
        if index % 2 == 0 {
            solver.reset_warm_start();
        }
        if !load_params(solver, &params) {
            fail(
                &mut report,
                index,
                "parameter sizes do not match the solver".into(),
            );
            continue;
        }
        let result = solver.solve();
        let bucket = if index % 2 == 0 { &mut cold } else { &mut warm };
        bucket.0 += result.iterations;
        bucket.1 += 1;
        match (reference.status, result.status) {
            (SolveStatus::Infeasible, MpcStatus::Infeasible) => {
                report.infeasible += 1;
                continue;
            }
            (s, MpcStatus::Solved) if s.is_solved() => {}
            (s, _) if !s.is_solved() && s != SolveStatus::Infeasible => {
                report.undecided += 1;
                continue;
            }
            (s, got) => {
                fail(
                    &mut report,
                    index,
                    format!("reference {} but generated {got:?}", s.name()),
                );
                continue;
            }
        }
        report.solved += 1;
        let plan = DVector::from_column_slice(solver.plan());
        let scale = 1.0 + reference.plan.amax();
        let plan_error = (&plan - &reference.plan).amax() / scale;
        let violation = hard_violation(spec, &params, &plan);
        // The generated plan's cost from the formulation's definitions, not from its QP.
        let own = plan_cost(spec, &params, &plan);
        let scale = reference.objective.abs().max(1.0);
        let objective_error = (own - reference.objective).abs() / scale;
        let self_error = (solver.objective() - own).abs() / own.abs().max(1.0);
        report.max_plan_error = report.max_plan_error.max(plan_error);
        report.max_violation = report.max_violation.max(violation);
        if self_error > opts.objective_tol {
            fail(
                &mut report,
                index,
                format!(
                    "reported objective {} but the plan costs {own}",
                    solver.objective()
                ),
            );
        }
        if violation > opts.constraint_tol {
            fail(
                &mut report,
                index,
                format!("hard constraint violated by {violation:.3e}"),
            );
        }
        if own > reference.objective + opts.objective_tol * scale {
            fail(
                &mut report,
                index,
                format!(
                    "plan costs {own} against the reference's {} ({objective_error:.3e} relative)",
                    reference.objective
                ),
            );
        } else if objective_error > opts.objective_tol {
            report.reference_suboptimal += 1;
        } else {
            report.max_objective_error = report.max_objective_error.max(objective_error);
        }
        if plan_error > opts.plan_tol {
            if violation <= opts.constraint_tol
                && own <= reference.objective + opts.objective_tol * scale
            {
                report.flat_differences += 1;
            } else {
                fail(
                    &mut report,
                    index,
                    format!("plan differs by {plan_error:.3e} (relative)"),
                );
            }
        }
    }
    report.cold_iterations = cold.0 as f64 / cold.1.max(1) as f64;
    report.warm_iterations = warm.0 as f64 / warm.1.max(1) as f64;
    report
}
