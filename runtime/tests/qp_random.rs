//! The kernel against clarabel on random problems of many shapes, with KKT checks.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Settings, Status};
use qp_common::*;

/// Compares with clarabel (x within `x_tol` (1 + |x_ref|)); returns the iteration count.
fn check(p: &Problem, label: &str, x_tol: f64) -> usize {
    let s = kernel(p, Settings::default());
    let mut s = s;
    let status = s.solve();
    let (rst, xr, objr) = clarabel(p);
    match status {
        Status::Solved => {
            assert_eq!(
                rst,
                RefStatus::Solved,
                "{label}: kernel solved, clarabel {rst:?}"
            );
            let x = s.x();
            for (a, b) in x.iter().zip(&xr) {
                assert!(
                    (a - b).abs() <= x_tol * (1.0 + b.abs()),
                    "{label}: x {a} vs clarabel {b}"
                );
            }
            let obj = s.objective();
            assert!(
                (obj - objr).abs() <= 1e-8 * (1.0 + objr.abs()),
                "{label}: objective {obj} vs clarabel {objr}"
            );
            assert!((obj - p.objective(x)).abs() <= 1e-10 * (1.0 + obj.abs()));
            let kkt = kkt_residual(p, x, s.row_duals(), s.bound_duals());
            assert!(kkt < 1e-9, "{label}: KKT residual {kkt:e}");
        }
        Status::PrimalInfeasible { .. } => {
            assert_eq!(
                rst,
                RefStatus::Infeasible,
                "{label}: kernel infeasible, clarabel {rst:?}"
            );
        }
        other => panic!("{label}: kernel status {other:?} (clarabel {rst:?})"),
    }
    s.iterations()
}

#[test]
fn random_problems_match_clarabel() {
    let mut rng = rng(1);
    let mut count = 0;
    for &(n, reps) in &[
        (2usize, 30usize),
        (3, 30),
        (5, 30),
        (8, 25),
        (12, 20),
        (20, 15),
        (35, 8),
        (60, 5),
        (90, 2),
        (120, 2),
    ] {
        for rep in 0..reps {
            let m = match rep % 3 {
                0 => n / 2,
                1 => 2 * n,
                _ => 4 * n,
            };
            let shape = Shape {
                bounds: rep % 2 == 0,
                equalities: if rep % 4 == 1 { (n / 3).max(1) } else { 0 },
                duplicates: if rep % 5 == 2 { 1 + n / 4 } else { 0 },
                parallel: if rep % 5 == 3 { 1 + n / 4 } else { 0 },
            };
            let p = random_problem(&mut rng, n, m, shape);
            check(&p, &format!("n={n} m={} rep={rep} {shape:?}", p.m), 1e-6);
            count += 1;
        }
    }
    assert!(count > 150);
}

#[test]
fn degenerate_vertices_reach_the_known_optimum() {
    let mut rng = rng(2);
    for &(n, reps) in &[
        (2usize, 10usize),
        (4, 10),
        (8, 10),
        (15, 8),
        (30, 5),
        (60, 2),
    ] {
        for rep in 0..reps {
            let active = n + 3;
            let (p, xs) = degenerate_problem(&mut rng, n, 2 * n + 4, active);
            let label = format!("degenerate n={n} rep={rep}");
            let mut s = kernel(&p, Settings::default());
            assert_eq!(s.solve(), Status::Solved, "{label}");
            for (a, b) in s.x().iter().zip(&xs) {
                assert!(
                    (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                    "{label}: x {a} vs x* {b}"
                );
            }
            // At a degenerate vertex clarabel's interior point is accurate to ~1e-5 only; the
            // known optimum above is the tight reference.
            check(&p, &label, 1e-4);
        }
    }
}

#[test]
fn infeasible_problems_are_detected() {
    let mut rng = rng(3);
    for &(n, reps) in &[(2usize, 10usize), (5, 10), (10, 8), (25, 5), (60, 2)] {
        for rep in 0..reps {
            let mut p = random_problem(
                &mut rng,
                n,
                2 * n,
                Shape {
                    bounds: rep % 2 == 0,
                    equalities: if rep % 3 == 0 { 1 } else { 0 },
                    ..Shape::default()
                },
            );
            let label = format!("infeasible n={n} rep={rep}");
            match rep % 3 {
                0 => {
                    // a'x >= 1 and a'x <= -1 through two rows.
                    let a = p.row(0);
                    p.push_row(&a, 1.0, f64::INFINITY);
                    p.push_row(&a, f64::NEG_INFINITY, -1.0);
                }
                1 => {
                    // Sum of two rows forced beyond the sum of their upper sides.
                    let (a, b) = (p.row(0), p.row(1));
                    let c: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
                    let (ua, ub) = (p.u[0].min(1e3), p.u[1].min(1e3));
                    p.push_row(&a, -1e20, ua.min(5.0));
                    p.push_row(&b, -1e20, ub.min(5.0));
                    p.push_row(&c, ua.min(5.0) + ub.min(5.0) + 1.0, 1e20);
                }
                _ => {
                    // Box bounds against a row.
                    for i in 0..n {
                        p.lb[i] = -1.0;
                        p.ub[i] = 1.0;
                    }
                    p.push_row(&vec![1.0; n], n as f64 + 0.5, f64::INFINITY);
                }
            }
            let mut s = kernel(&p, Settings::default());
            let st = s.solve();
            assert!(
                matches!(st, Status::PrimalInfeasible { .. }),
                "{label}: {st:?}"
            );
            check(&p, &label, 1e-6);
        }
    }
}

#[test]
fn semidefinite_hessians_with_proximal_iterations() {
    let mut rng = rng(4);
    let settings = mpc_runtime::qp::SettingsBuilder::default()
        .prox(1e-4)
        .build()
        .unwrap();
    for &(n, reps) in &[(3usize, 10usize), (6, 10), (12, 6), (25, 3)] {
        for rep in 0..reps {
            let mut p = random_problem(
                &mut rng,
                n,
                2 * n,
                Shape {
                    bounds: true,
                    ..Shape::default()
                },
            );
            // Rank n/2 (possibly 1), or 0 (an LP) every third time: singular; the box keeps
            // the problem bounded.
            let r = if rep % 3 == 2 { 0 } else { (n / 2).max(1) };
            let V: Vec<f64> = (0..n * r).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
            for i in 0..n {
                p.lb[i] = p.lb[i].max(-3.0);
                p.ub[i] = p.ub[i].min(3.0);
                for j in 0..n {
                    p.H[i * n + j] = (0..r).map(|k| V[i * r + k] * V[j * r + k]).sum();
                }
            }
            let label = format!("psd n={n} rep={rep}");
            let mut plain = kernel(&p, Settings::default());
            assert_eq!(plain.solve(), Status::NumericalError, "{label}");
            let mut s = kernel(&p, settings);
            let st = s.solve();
            let (rst, _, objr) = clarabel(&p);
            assert_eq!(rst, RefStatus::Solved, "{label}");
            assert_eq!(st, Status::Solved, "{label}");
            let obj = s.objective();
            assert!(
                (obj - objr).abs() <= 1e-8 * (1.0 + objr.abs()),
                "{label}: {obj} vs {objr}"
            );
            let kkt = kkt_residual(&p, s.x(), s.row_duals(), s.bound_duals());
            assert!(kkt < 1e-6, "{label}: KKT {kkt:e}");
        }
    }
}

#[test]
fn badly_scaled_problems_match_clarabel() {
    let mut rng = rng(5);
    let (mut compared, mut clarabel_stalled) = (0, 0);
    for &(n, reps) in &[(3usize, 12usize), (8, 10), (20, 6), (40, 3)] {
        for rep in 0..reps {
            let shape = Shape {
                bounds: true,
                equalities: if rep % 3 == 0 { 1 } else { 0 },
                ..Shape::default()
            };
            let mut p = random_problem(&mut rng, n, 3 * n, shape);
            // Variables x = D x', rows scaled by 10^[-3, 3], the objective by 10^[-2, 2].
            let D: Vec<f64> = (0..n)
                .map(|_| 10f64.powf(uniform(&mut rng, -1.5, 1.5)))
                .collect();
            let c = 10f64.powf(uniform(&mut rng, -2.0, 2.0));
            for i in 0..n {
                for j in 0..n {
                    p.H[i * n + j] *= c * D[i] * D[j];
                }
                p.f[i] *= c * D[i];
                p.lb[i] /= D[i];
                p.ub[i] /= D[i];
            }
            for r in 0..p.m {
                let s = 10f64.powf(uniform(&mut rng, -3.0, 3.0));
                for j in 0..n {
                    p.A[r * n + j] *= s * D[j];
                }
                for v in [&mut p.l[r], &mut p.u[r]] {
                    if v.abs() < 1e20 {
                        *v *= s;
                    }
                }
            }
            let label = format!("scaled n={n} rep={rep}");
            let mut s = kernel(&p, Settings::default());
            assert_eq!(s.solve(), Status::Solved, "{label}");
            let kkt = kkt_residual(&p, s.x(), s.row_duals(), s.bound_duals());
            assert!(kkt < 1e-9, "{label}: KKT {kkt:e}");
            // Should clarabel stall on one, the kernel's KKT check above is the reference;
            // it must not disagree when it finishes.
            let (rst, _, objr) = clarabel(&p);
            if rst != RefStatus::Solved {
                clarabel_stalled += 1;
                continue;
            }
            compared += 1;
            let obj = s.objective();
            assert!(
                (obj - objr).abs() <= 1e-8 * (1.0 + objr.abs()),
                "{label}: {obj} vs {objr}"
            );
        }
    }
    eprintln!(
        "scaled problems: {compared} compared with clarabel, {clarabel_stalled} where it stalled"
    );
    assert!(compared > 2 * clarabel_stalled);
}
