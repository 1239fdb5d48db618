//! With no constraint active, the QP solution is the unconstrained least-squares solution:
//! -H^-1 f of the condensed QP, and independently the least-squares solution of the stacked
//! weighted residuals R(plan) evaluated by simulation (no QP matrices).
//!
//! Only the series-elastic planar spec yields such instances here: in the visco-elastic and
//! spatial specs the weakly weighted internal wrench between the feet always ends on some
//! row (unilaterality, a sole edge or a torque limit), even with roomy soles.
#![allow(non_snake_case)]

use crate::formulation_specs as specs;

use mpc_spec::Spec;
use mpc_spec::condensed::CondensedQp;
use mpc_spec::formulation::{self, SolveStatus};
use mpc_spec::params::TickParams;
use mpc_spec::random::{InstanceOptions, random_params};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Smallest distance of any row and bound to its limits, relative to 1 + |limit|.
fn margin(qp: &CondensedQp, x: &DVector<f64>) -> f64 {
    let Ax = &qp.A * x;
    let mut m = f64::INFINITY;
    for r in 0..Ax.len() {
        m = m.min((qp.u[r] - Ax[r]) / (1.0 + qp.u[r].abs().min(1e12)));
        m = m.min((Ax[r] - qp.l[r]) / (1.0 + qp.l[r].abs().min(1e12)));
    }
    for j in 0..x.len() {
        m = m.min((qp.ub[j] - x[j]) / (1.0 + qp.ub[j].abs().min(1e12)));
        m = m.min((x[j] - qp.lb[j]) / (1.0 + qp.lb[j].abs().min(1e12)));
    }
    m
}

/// The spec with roomy soles and friction, so that a quiet instance leaves every row
/// inactive (with the real soles the weakly determined foot moments end on a CoP edge).
fn roomy(mut spec: Spec) -> Spec {
    for c in &mut spec.contacts {
        c.cop.heel = 0.5;
        c.cop.toe = 0.5;
        c.cop.side = c.cop.side.map(|_| 0.5);
        c.friction = 2.0;
    }
    spec
}

/// A quiet instance (all feet supporting, nothing near a limit) whose optimum has every row
/// strictly inside its limits.
fn inactive_instance(spec: &Spec, seed: u64) -> (TickParams, CondensedQp, DVector<f64>) {
    let opts = InstanceOptions {
        near_singular: 0.0,
        random_jacobian: 0.0,
        velocity_at_limit: 0.0,
        unrealizable_task: 0.0,
        mode_switch: 0.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..60 {
        let p = random_params(spec, &mut rng, &opts);
        let qp = CondensedQp::build(spec, &p).unwrap();
        let sol = qp.solve_clarabel();
        if sol.status == SolveStatus::Solved && margin(&qp, &sol.x) > 1e-3 {
            return (p, qp, sol.x);
        }
    }
    panic!(
        "{}: no instance without active constraints found",
        spec.name
    );
}

#[test]
fn inactive_optimum_is_the_least_squares_solution() {
    for (spec, seed) in [
        (roomy(specs::planar(false, false)), 21),
        (roomy(specs::planar(false, false)), 31),
        (roomy(specs::planar(false, false)), 41),
    ] {
        let (p, qp, x) = inactive_instance(&spec, seed);
        let scale = 1.0 + x.abs().max();
        // -H^-1 f.
        let x_ls =
            qp.H.clone()
                .cholesky()
                .expect("H is positive definite")
                .solve(&(-&qp.f));
        let d1 = (&x_ls - &x).abs().max() / scale;
        assert!(d1 < 1e-8, "{}: QP vs -H^-1 f: {d1:e}", spec.name);
        // The slacks of inactive soft rows are zero.
        let s = x.rows(qp.n_plan, qp.n_slacks);
        assert!(
            s.iter().all(|v| v.abs() < 1e-9),
            "{}: slacks {}",
            spec.name,
            s.abs().max()
        );

        // Independently: R(plan) is affine; its columns by unit steps of the plan, then the
        // least-squares solution of R0 + Jr plan = 0 (QR of Jr, same normal equations).
        let np = qp.n_plan;
        let zero = DVector::zeros(np);
        let R0 = formulation::weighted_residuals(&spec, &p, &zero).unwrap();
        let mut Jr = DMatrix::zeros(R0.len(), np);
        for j in 0..np {
            let mut e = zero.clone();
            e[j] = 1.0;
            let Rj = formulation::weighted_residuals(&spec, &p, &e).unwrap();
            Jr.set_column(j, &(Rj - &R0));
        }
        let qr = Jr.clone().qr();
        let rhs = qr.q().transpose() * (-&R0);
        let plan_ls = qr
            .r()
            .solve_upper_triangular(&rhs)
            .expect("Jr has full column rank");
        let d2 = (&plan_ls - x.rows(0, np)).abs().max() / scale;
        assert!(
            d2 < 1e-8,
            "{}: QP vs least squares of the residuals: {d2:e}",
            spec.name
        );
        // The normal equations hold at the QP's plan.
        let plan = x.rows(0, np).into_owned();
        let grad = Jr.transpose() * (&R0 + &Jr * &plan);
        let gscale = (Jr.transpose() * &R0).abs().max();
        assert!(
            grad.abs().max() < 1e-8 * gscale,
            "{}: normal equations residual {:e}",
            spec.name,
            grad.abs().max() / gscale
        );
        // And the reference agrees.
        let r = mpc_spec::reference::solve(&spec, &p);
        assert!(r.polished, "{}: reference not polished", spec.name);
        let d3 = (&r.plan - &plan).abs().max() / scale;
        assert!(d3 < 1e-6, "{}: reference vs QP: {d3:e}", spec.name);
        eprintln!(
            "{}: -H^-1 f {d1:e}, residual LS {d2:e}, reference {d3:e}",
            spec.name
        );
    }
}
