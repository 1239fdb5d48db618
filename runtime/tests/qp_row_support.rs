//! Row supports (`QpData::row_len`): a row is read only up to its support, so a problem
//! whose rows carry garbage beyond their supports solves exactly as the one with zeros there.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Settings, Status};
use qp_common::*;

#[test]
fn entries_beyond_a_row_support_are_not_read() {
    let mut rng = rng(29);
    let (n, m) = (23, 40);
    let (mut solved, mut active_rows) = (0, 0);
    for _ in 0..20 {
        let mut p = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                equalities: 2,
                ..Shape::default()
            },
        );
        // Block-lower-triangular supports as in a condensed MPC (1..=n, some empty rows).
        let support: Vec<usize> = (0..p.m).map(|i| (i * 7) % (n + 1)).collect();
        // Sides around x = 0 (feasible whatever the supports), two equalities.
        for i in 0..p.m {
            for v in &mut p.A[i * n + support[i]..(i + 1) * n] {
                *v = 0.0;
            }
            if i < 2 {
                (p.l[i], p.u[i]) = (0.0, 0.0);
            } else {
                p.l[i] = -uniform(&mut rng, 0.05, 1.0);
                p.u[i] = uniform(&mut rng, 0.05, 1.0);
            }
        }
        for j in 0..n {
            p.lb[j] = -uniform(&mut rng, 0.5, 2.0);
            p.ub[j] = uniform(&mut rng, 0.5, 2.0);
        }
        let mut dense = kernel(&p, Settings::default());
        let st = dense.solve();

        let mut garbage = p.clone();
        for i in 0..p.m {
            for v in &mut garbage.A[i * n + support[i]..(i + 1) * n] {
                *v = 1e3;
            }
        }
        let mut sparse = kernel(&garbage, Settings::default());
        sparse.data_mut().row_len.copy_from_slice(&support);
        assert_eq!(sparse.solve(), st);
        assert_eq!(sparse.iterations(), dense.iterations());
        if st != Status::Solved {
            continue;
        }
        solved += 1;
        for (a, b) in sparse.x().iter().zip(dense.x()) {
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "{a} vs {b}");
        }
        let res = kkt_residual(&p, sparse.x(), sparse.row_duals(), sparse.bound_duals());
        assert!(res < 1e-7, "KKT residual {res}");
        active_rows += sparse.row_duals().iter().filter(|y| **y != 0.0).count();

        // A warm start reads the supports too.
        sparse.data_mut().f[0] += 0.1;
        dense.data_mut().f[0] += 0.1;
        assert_eq!(sparse.solve_warm(), dense.solve_warm());
        for (a, b) in sparse.x().iter().zip(dense.x()) {
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
    assert!(
        solved >= 15 && active_rows >= 40,
        "{solved} solved, {active_rows} active rows"
    );

    // load() makes every row dense again.
    let p = random_problem(&mut rng, n, m, Shape::default());
    let mut s = kernel(&p, Settings::default());
    s.data_mut().row_len.fill(1);
    s.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
    assert!(s.data().row_len.iter().all(|&l| l == n));
}
