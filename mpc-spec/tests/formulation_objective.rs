//! The stage definitions and the condensing algebra without any solver: P (eq. 22), the
//! damped inverse, the full objective evaluated three ways, the torque outputs, and the
//! validation of the tick parameters.
#![allow(non_snake_case)]

use crate::formulation_specs as specs;

use mpc_spec::Spec;
use mpc_spec::condensed::CondensedQp;
use mpc_spec::formulation::{self, Formulation, damped_inverse_transpose};
use mpc_spec::model::ActuatorModel;
use mpc_spec::params::{ContactMode, TickParams};
use mpc_spec::random::{InstanceOptions, random_params};
use mpc_spec::reference::ReferenceQp;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn all_specs() -> Vec<Spec> {
    vec![
        specs::planar(false, false),
        specs::planar(true, false),
        specs::planar(true, true),
        specs::spatial(false),
        specs::spatial(true),
    ]
}

fn random_plan(spec: &Spec, rng: &mut ChaCha8Rng) -> DVector<f64> {
    let n = spec.n_joints();
    DVector::from_fn(spec.horizon.steps * n, |i, _| {
        let m = spec.joints[i % n].motor_torque_max;
        rng.random_range(-0.6 * m..0.6 * m)
    })
}

#[test]
fn P_with_zero_damping_is_the_inverse_transpose() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for mut spec in [specs::planar(true, false), specs::spatial(false)] {
        spec.cost.jacobian_damping = 0.0;
        let opts = InstanceOptions {
            near_singular: 0.0,
            ..Default::default()
        };
        for _ in 0..10 {
            let p = random_params(&spec, &mut rng, &opts);
            let f = Formulation::new(&spec, &p).unwrap();
            let model = ActuatorModel::of(&spec).unwrap();
            let n = spec.n_joints();
            let Theta = DVector::from_fn(2 * n, |_, _| rng.random_range(-1.0..1.0));
            let Q = p.Q(1);
            let tau_hat = &model.C * (&Theta - &Q);
            let W_T = &f.P * (&Theta - &Q);
            let (w, nb, nc) = (spec.wrench_dim, spec.base_dofs, spec.n_contacts());
            // J_C,l: each contact's rows see every joint through the base coordinates
            // (J_C,i,u J_x,l) and their own joints through J_l (eq. 2, 10), built here
            // entry by entry.
            let mut J_C = DMatrix::zeros(w * nc, n);
            for (i, c) in spec.contacts.iter().enumerate() {
                for r in 0..w {
                    for j in 0..n {
                        J_C[(i * w + r, j)] = -(0..nb)
                            .map(|b| p.J_u[i][(r, b)] * p.J_xl[(b, j)])
                            .sum::<f64>();
                    }
                    for (k, name) in c.joints.iter().enumerate() {
                        let j = spec.joints.iter().position(|jt| &jt.name == name).unwrap();
                        J_C[(i * w + r, j)] += p.J_l[i][(r, k)];
                    }
                }
            }
            assert!(
                p.J_xl.abs().max() > 1e-3,
                "the instances must exercise the coupling"
            );
            // J_C,l' W_C = -tau_hat (link statics, eq. 10), solved independently.
            let W_C = J_C.transpose().lu().solve(&(-&tau_hat)).unwrap();
            let mut base = DVector::zeros(nb);
            for i in 0..nc {
                let Wi = W_C.rows(i * w, w);
                let got = W_T.rows(nb + i * w, w);
                let err = (got - Wi).abs().max() / (1.0 + Wi.abs().max());
                assert!(err < 1e-9, "contact {i}: W_C off by {err:e}");
                base += p.J_u[i].transpose() * Wi;
            }
            let err = (W_T.rows(0, nb) - &base).abs().max() / (1.0 + base.abs().max());
            assert!(err < 1e-9, "base rows off by {err:e}");
        }
    }
}

#[test]
fn damped_inverse_tends_to_the_inverse() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for d in [3, 6] {
        let J = DMatrix::from_fn(d, d, |r, c| {
            rng.random_range(-0.3..0.3) + if r == c { 0.6 } else { 0.0 }
        });
        let inv_t = J.transpose().try_inverse().unwrap();
        let mut prev = f64::INFINITY;
        for lambda in [1e-1, 1e-2, 1e-3, 1e-4] {
            let X = damped_inverse_transpose(&J, lambda).unwrap();
            let err = (&X - &inv_t).abs().max();
            // X - J^-T = O(lambda^2).
            assert!(
                err < prev / 50.0 || err < 1e-12,
                "lambda {lambda}: {err:e} vs {prev:e}"
            );
            assert!(err < 1e3 * lambda * lambda, "lambda {lambda}: {err:e}");
            prev = err;
        }
        let X0 = damped_inverse_transpose(&J, 0.0).unwrap();
        assert!((&X0 * J.transpose() - DMatrix::identity(d, d)).abs().max() < 1e-12);
    }
    // Singular without damping: an error, not a panic.
    let J = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0]);
    assert!(damped_inverse_transpose(&J, 0.0).is_none());
    assert!(damped_inverse_transpose(&J, 1e-3).is_some());
}

/// objective() simulates and sums the stage terms from their definitions; the condensed
/// 1/2 x'Hx + f'x + c and the reference's cost at the simulated states must agree.
#[test]
fn objective_three_ways_agree_on_random_plans() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let opts = InstanceOptions::default();
    let mut worst: f64 = 0.0;
    for spec in all_specs() {
        for _ in 0..12 {
            let p = random_params(&spec, &mut rng, &opts);
            let qp = CondensedQp::build(&spec, &p).unwrap();
            let reference = ReferenceQp::build(&spec, &p).unwrap();
            assert_eq!(qp.n_slacks, reference.n_slacks);
            let plan = random_plan(&spec, &mut rng);
            let slacks = DVector::from_fn(qp.n_slacks, |_, _| rng.random_range(-0.1..0.1));
            let J = formulation::objective(&spec, &p, &plan, &slacks).unwrap();
            let x = DVector::from_iterator(
                plan.len() + slacks.len(),
                plan.iter().chain(slacks.iter()).copied(),
            );
            let Jc = qp.objective(&x);
            let traj = formulation::simulate(&spec, &p, &plan).unwrap();
            let v = reference.variables(&traj.Theta, &plan, &slacks);
            let Jr = reference.cost(&v);
            let (eq, _) = reference.violations(&v);
            assert!(
                eq < 1e-9,
                "simulated states violate the reference dynamics by {eq:e}"
            );
            for (name, other) in [("condensed", Jc), ("reference", Jr)] {
                let rel = (other - J).abs() / J.abs().max(1e-300);
                worst = worst.max(rel);
                assert!(
                    rel < 1e-9,
                    "{}: {name} {other} vs direct {J} (rel {rel:e})",
                    spec.name
                );
            }
        }
    }
    eprintln!("objective: worst relative difference {worst:e}");
}

/// The condensed rows evaluated at x equal the stage rows evaluated at the simulated states.
#[test]
fn condensed_rows_match_stage_rows_at_simulated_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for spec in [specs::planar(true, true), specs::spatial(true)] {
        let p = random_params(&spec, &mut rng, &InstanceOptions::default());
        let qp = CondensedQp::build(&spec, &p).unwrap();
        let f = Formulation::new(&spec, &p).unwrap();
        let plan = random_plan(&spec, &mut rng);
        let traj = formulation::simulate(&spec, &p, &plan).unwrap();
        let Ax = &qp.A * &plan;
        let mut r = 0;
        for k in 1..=spec.horizon.steps {
            for block in f.stage_rows(k) {
                let a = block.map.eval(
                    &traj.Theta[k],
                    &f.tau(&plan, k as isize - 1),
                    &f.tau(&plan, k as isize - 2),
                );
                for j in 0..a.len() {
                    // Hard spec: one row per stage row, bounds shifted by the constant.
                    let shift = a[j] - Ax[r];
                    if block.upper[j].is_finite() {
                        assert!(
                            (qp.u[r] + shift - block.upper[j]).abs()
                                < 1e-8 * (1.0 + block.upper[j].abs())
                        );
                    }
                    if block.lower[j].is_finite() {
                        assert!(
                            (qp.l[r] + shift - block.lower[j]).abs()
                                < 1e-8 * (1.0 + block.lower[j].abs())
                        );
                    }
                    r += 1;
                }
            }
        }
        assert_eq!(r, qp.A.nrows());
    }
}

/// Stage 0 of the torque outputs is the right limit of the continuous motion: compare with
/// finite differences of C (Theta(t) - Q(t)) along an RK4 solution with the true (cubic)
/// Q(t) and input tau_0 (= tau_-1, so that the backward-difference rate term vanishes).
#[test]
fn torque_reference_stage_0_is_the_right_limit() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for spec in [specs::planar(false, false), specs::planar(true, false)] {
        let p = random_params(&spec, &mut rng, &InstanceOptions::default());
        let n = spec.n_joints();
        let mut plan = random_plan(&spec, &mut rng);
        plan.rows_mut(0, n).copy_from(&p.tau_prev);
        let out = formulation::torque_reference(&spec, &p, &plan).unwrap();
        let traj = formulation::simulate(&spec, &p, &plan).unwrap();
        let model = ActuatorModel::of(&spec).unwrap();
        for k in 1..=spec.horizon.steps {
            let expect = &model.C * (&traj.Theta[k] - p.Q(k));
            assert!((&out.tau_d[k] - expect).abs().max() < 1e-9);
        }
        let Q_at = |t: f64| {
            let q = &p.q[0]
                + &p.q_dot[0] * t
                + &p.q_ddot[0] * (t * t / 2.0)
                + &p.q_dddot[0] * (t * t * t / 6.0);
            let qd = &p.q_dot[0] + &p.q_ddot[0] * t + &p.q_dddot[0] * (t * t / 2.0);
            DVector::from_iterator(2 * n, q.iter().chain(qd.iter()).copied())
        };
        let u = p.tau_prev.clone();
        let h = 1e-4;
        let sub = 20;
        let mut x = p.Theta_0();
        let mut taus = vec![&model.C * (&x - Q_at(0.0))];
        for s in 0..3 * sub {
            let hh = h / sub as f64;
            let t = s as f64 * hh;
            let f = |t: f64, x: &DVector<f64>| model.derivative(x, &u, &Q_at(t));
            let k1 = f(t, &x);
            let k2 = f(t + hh / 2.0, &(&x + &k1 * (hh / 2.0)));
            let k3 = f(t + hh / 2.0, &(&x + &k2 * (hh / 2.0)));
            let k4 = f(t + hh, &(&x + &k3 * hh));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (hh / 6.0);
            if (s + 1) % sub == 0 {
                taus.push(&model.C * (&x - Q_at(t + hh)));
            }
        }
        // One-sided differences of third and second order.
        let d1 = (&taus[1] * 18.0 - &taus[0] * 11.0 - &taus[2] * 9.0 + &taus[3] * 2.0) / (6.0 * h);
        let d2 = (&taus[0] * 2.0 - &taus[1] * 5.0 + &taus[2] * 4.0 - &taus[3]) / (h * h);
        let e1 = (&d1 - &out.tau_d_dot[0]).abs().max() / (1.0 + d1.abs().max());
        assert!(e1 < 1e-6, "{}: tau_d_dot[0] off by {e1:e}", spec.name);
        let e2 = (&d2 - &out.tau_d_ddot[0]).abs().max() / (1.0 + d2.abs().max());
        eprintln!("{}: stage-0 derivative errors {e1:e} {e2:e}", spec.name);
        assert!(e2 < 1e-4, "{}: tau_d_ddot[0] off by {e2:e}", spec.name);
        assert!((&out.tau_d[0] - &taus[0]).abs().max() < 1e-9);
    }
}

#[test]
fn bad_params_are_reported_with_paths() {
    let spec = specs::planar(false, false);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let good = random_params(&spec, &mut rng, &InstanceOptions::default());
    assert_eq!(good.validate(&spec), Ok(()));
    let mut p: TickParams = good.clone();
    p.q[3][2] = f64::NAN;
    p.J_l[1] = DMatrix::zeros(2, 3);
    p.w_task.pop();
    p.modes[4] = vec![ContactMode::Balancing];
    p.tau_prev = DVector::zeros(5);
    p.J_u[0][(1, 2)] = f64::INFINITY;
    let errs = p.validate(&spec).unwrap_err();
    let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
    for expected in [
        "q[3][2]",
        "J_l[1]",
        "w_task",
        "modes[4]",
        "tau_prev",
        "J_u[0][1][2]",
    ] {
        assert!(paths.contains(&expected), "{expected} missing in {paths:?}");
    }
    // Every entry point reports instead of panicking.
    let plan = DVector::zeros(spec.horizon.steps * spec.n_joints());
    assert!(formulation::simulate(&spec, &p, &plan).is_err());
    assert!(CondensedQp::build(&spec, &p).is_err());
    let sol = mpc_spec::reference::solve(&spec, &p);
    assert!(matches!(sol.status, formulation::SolveStatus::Failed(ref m) if m.contains("q[3][2]")));
    let short = DVector::zeros(3);
    let errs = formulation::objective(&spec, &good, &short, &DVector::zeros(0)).unwrap_err();
    assert_eq!(errs[0].path, "plan");
}
