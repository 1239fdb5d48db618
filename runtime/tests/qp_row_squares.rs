//! Squared row lengths given by the caller (`QpSolver::data_and_row_squares_mut`): the exact
//! squares solve as the kernel's own, the given values are what the solve prices with, and
//! they serve the next solve only.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{QpSolver, Settings, Status, VecStorage};
use qp_common::*;

fn squares(p: &Problem) -> Vec<f64> {
    (0..p.m)
        .map(|i| p.row(i).iter().map(|v| v * v).sum())
        .collect()
}

fn give(k: &mut QpSolver<VecStorage>, sq: &[f64]) {
    k.data_and_row_squares_mut().1.copy_from_slice(sq);
}

fn max_row_violation(p: &Problem, x: &[f64]) -> f64 {
    (0..p.m)
        .map(|i| {
            let v = p.row_value(i, x);
            (p.l[i] - v).max(v - p.u[i]).max(0.0)
        })
        .fold(0.0, f64::max)
}

#[test]
fn given_row_squares_are_used_for_the_next_solve_only() {
    let mut rng = rng(41);
    let (n, m) = (17, 30);
    let mut constrained = 0;
    for _ in 0..20 {
        let p = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                ..Shape::default()
            },
        );
        let mut plain = kernel(&p, Settings::default());
        let st = plain.solve();

        // The exact squares: the same solve, the same norms to rounding.
        let mut given = kernel(&p, Settings::default());
        give(&mut given, &squares(&p));
        assert_eq!(given.solve(), st);
        assert_eq!(given.iterations(), plain.iterations());
        for (a, b) in given.x().iter().zip(plain.x()) {
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "{a} vs {b}");
        }
        for (a, b) in given.row_norms().iter().zip(plain.row_norms()) {
            assert!((a - b).abs() <= 1e-14 * b, "norm {a} vs {b}");
        }
        if st != Status::Solved || max_row_violation(&p, plain.x()) > 1e-9 {
            continue;
        }

        // Zero squares mark every row as empty: the solve ignores the rows, so the given
        // values are what it uses.
        let zeros = vec![0.0; p.m];
        let mut wrong = kernel(&p, Settings::default());
        give(&mut wrong, &zeros);
        wrong.solve();
        assert!(wrong.row_norms().iter().all(|r| *r == 0.0));
        if max_row_violation(&p, wrong.x()) <= 1e-6 {
            continue; // No row binds at the optimum: nothing to tell apart.
        }
        constrained += 1;
        // The next solve computes them again (and so does a warm one).
        assert_eq!(wrong.solve(), st);
        assert!(max_row_violation(&p, wrong.x()) <= 1e-9);
        for (a, b) in wrong.x().iter().zip(plain.x()) {
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "{a} vs {b}");
        }
        give(&mut wrong, &zeros);
        wrong.solve_warm();
        assert_eq!(wrong.solve_warm(), st);
        assert!(max_row_violation(&p, wrong.x()) <= 1e-9);

        // Any other access to the data before the solve drops the given values.
        give(&mut wrong, &zeros);
        wrong.data_mut();
        assert_eq!(wrong.solve(), st);
        assert!(max_row_violation(&p, wrong.x()) <= 1e-9);
        for (a, b) in wrong.row_norms().iter().zip(plain.row_norms()) {
            assert_eq!(a, b);
        }
    }
    assert!(
        constrained >= 10,
        "{constrained} instances with binding rows"
    );
}
