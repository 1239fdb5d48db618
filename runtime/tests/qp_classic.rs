//! Classic QP test problems with published optimal objectives: the Hock-Schittkowski QPs
//! that are also in the Maros-Meszaros set (HS51, HS52, HS53, HS76, HS118) and TAME, written
//! out from their definitions (the set's files are not reachable from this machine). Each is
//! checked against its published optimum, against clarabel, and for its KKT residual.
//! HS51-53 have singular Hessians (their objectives are strictly convex only on the
//! constraints' null space), which a Goldfarb-Idnani method cannot factor: the kernel reports
//! them by default and solves them with its proximal setting.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Settings, SettingsBuilder, Status};
use qp_common::*;

const INF: f64 = f64::INFINITY;

/// A problem, the constant of its objective (dropped by the QP form 1/2 x'Hx + f'x) and
/// its published optimal objective.
struct Classic {
    name: &'static str,
    p: Problem,
    constant: f64,
    optimum: f64,
}

/// Dense H from its upper triangle (i, j, value) entries of the QP form's 1/2 x'Hx.
fn hessian(n: usize, entries: &[(usize, usize, f64)]) -> Vec<f64> {
    let mut H = vec![0.0; n * n];
    for &(i, j, v) in entries {
        H[i * n + j] = v;
        H[j * n + i] = v;
    }
    H
}

fn empty(n: usize, H: Vec<f64>, f: Vec<f64>) -> Problem {
    Problem {
        n,
        m: 0,
        H,
        f,
        lb: vec![-INF; n],
        ub: vec![INF; n],
        A: vec![],
        l: vec![],
        u: vec![],
    }
}

/// (x1 - x2)^2 or (4 x1 - x2)^2 (HS52), plus (x2 + x3 - 2)^2 + (x4 - 1)^2 + (x5 - 1)^2.
fn hs5x_objective(a: f64) -> (Vec<f64>, Vec<f64>) {
    let H = hessian(
        5,
        &[
            (0, 0, 2.0 * a * a),
            (0, 1, -2.0 * a),
            (1, 1, 4.0),
            (1, 2, 2.0),
            (2, 2, 2.0),
            (3, 3, 2.0),
            (4, 4, 2.0),
        ],
    );
    (H, vec![0.0, -4.0, -4.0, -2.0, -2.0])
}

fn hs5x(name: &'static str, a: f64, rhs: f64, bounds: f64, optimum: f64) -> Classic {
    let (H, f) = hs5x_objective(a);
    let mut p = empty(5, H, f);
    p.push_row(&[1.0, 3.0, 0.0, 0.0, 0.0], rhs, rhs);
    p.push_row(&[0.0, 0.0, 1.0, 1.0, -2.0], 0.0, 0.0);
    p.push_row(&[0.0, 1.0, 0.0, 0.0, -1.0], 0.0, 0.0);
    p.lb = vec![-bounds; 5];
    p.ub = vec![bounds; 5];
    Classic {
        name,
        p,
        constant: 6.0,
        optimum,
    }
}

fn hs76() -> Classic {
    let H = hessian(
        4,
        &[
            (0, 0, 2.0),
            (1, 1, 1.0),
            (2, 2, 2.0),
            (3, 3, 1.0),
            (0, 2, -1.0),
            (2, 3, 1.0),
        ],
    );
    let mut p = empty(4, H, vec![-1.0, -3.0, 1.0, -1.0]);
    p.push_row(&[1.0, 2.0, 1.0, 1.0], -INF, 5.0);
    p.push_row(&[3.0, 1.0, 2.0, -1.0], -INF, 4.0);
    p.push_row(&[0.0, 1.0, 4.0, 0.0], 1.5, INF);
    p.lb = vec![0.0; 4];
    Classic {
        name: "HS76",
        p,
        constant: 0.0,
        optimum: -4.681818181818182,
    }
}

/// Five periods of three production levels with ramp limits between periods and a demand
/// per period.
fn hs118() -> Classic {
    let n = 15;
    let quad = [0.0002, 0.0002, 0.0003];
    let lin = [2.3, 1.7, 2.2];
    let H = hessian(n, &(0..n).map(|i| (i, i, quad[i % 3])).collect::<Vec<_>>());
    let mut p = empty(n, H, (0..n).map(|i| lin[i % 3]).collect());
    let ramp_up = [6.0, 7.0, 6.0];
    for period in 1..5 {
        for r in 0..3 {
            let mut a = vec![0.0; n];
            a[3 * period + r] = 1.0;
            a[3 * (period - 1) + r] = -1.0;
            p.push_row(&a, -7.0, ramp_up[r]);
        }
    }
    for (period, demand) in [60.0, 50.0, 70.0, 85.0, 100.0].into_iter().enumerate() {
        let mut a = vec![0.0; n];
        a[3 * period..3 * period + 3].fill(1.0);
        p.push_row(&a, demand, INF);
    }
    p.lb = vec![8.0, 43.0, 3.0];
    p.ub = vec![21.0, 57.0, 16.0];
    for _ in 1..5 {
        p.lb.extend([0.0, 0.0, 0.0]);
        p.ub.extend([90.0, 120.0, 60.0]);
    }
    Classic {
        name: "HS118",
        p,
        constant: 0.0,
        optimum: 664.8204500,
    }
}

fn classics() -> Vec<Classic> {
    vec![
        hs5x("HS51", 1.0, 4.0, INF, 0.0),
        hs5x("HS52", 4.0, 0.0, INF, 1859.0 / 349.0),
        hs5x("HS53", 1.0, 0.0, 10.0, 176.0 / 43.0),
        hs76(),
        hs118(),
    ]
}

#[test]
fn hock_schittkowski_qps_reach_their_published_optima() {
    for c in classics() {
        // HS51-53 have singular (positive semidefinite) Hessians: the default settings must
        // say so, and the proximal iteration then solves them.
        let min_eig = nalgebra::DMatrix::from_row_slice(c.p.n, c.p.n, &c.p.H)
            .symmetric_eigenvalues()
            .min();
        let mut s = kernel(&c.p, Settings::default());
        let mut status = s.solve();
        if min_eig < 1e-12 {
            assert_eq!(status, Status::NumericalError, "{}: singular H", c.name);
            s = kernel(&c.p, SettingsBuilder::default().prox(1e-6).build().unwrap());
            status = s.solve();
        }
        assert_eq!(
            status,
            Status::Solved,
            "{} (min eigenvalue of H {min_eig:e})",
            c.name
        );
        let x = s.x().to_vec();
        let objective = c.p.objective(&x) + c.constant;
        let kkt = kkt_residual(&c.p, &x, s.row_duals(), s.bound_duals());
        let (ref_status, xr, _) = clarabel(&c.p);
        let dx = x
            .iter()
            .zip(&xr)
            .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max);
        println!(
            "{}: f = {objective:.10} (published {:.10}), KKT {kkt:.1e}, |x - x_clarabel| {dx:.1e}, {} iterations",
            c.name,
            c.optimum,
            s.iterations()
        );
        // The published optima are given to 7-10 digits.
        assert!(
            (objective - c.optimum).abs() <= 1e-7 * (1.0 + c.optimum.abs()),
            "{}: {objective} vs {}",
            c.name,
            c.optimum
        );
        assert!(kkt < 1e-9, "{}: KKT residual {kkt}", c.name);
        assert_eq!(ref_status, RefStatus::Solved, "{}", c.name);
        assert!(dx < 1e-6, "{}: {dx}", c.name);
    }
}

/// TAME: min (x - y)^2 s.t. x + y = 1, x, y >= 0. Its Hessian is singular (positive
/// semidefinite): the default settings report that instead of dividing by it, and the
/// proximal iteration finds an optimum (f* = 0 on the whole segment x = y = 1/2).
#[test]
fn tame_has_a_singular_hessian_reported_by_default_and_solved_with_prox() {
    let mut p = empty(
        2,
        hessian(2, &[(0, 0, 2.0), (0, 1, -2.0), (1, 1, 2.0)]),
        vec![0.0; 2],
    );
    p.push_row(&[1.0, 1.0], 1.0, 1.0);
    p.lb = vec![0.0; 2];
    let mut s = kernel(&p, Settings::default());
    assert_eq!(s.solve(), Status::NumericalError);
    let settings = SettingsBuilder::default().prox(1e-6).build().unwrap();
    let mut s = kernel(&p, settings);
    assert_eq!(s.solve(), Status::Solved);
    let x = s.x();
    println!("TAME with prox: x = {x:?}, f = {:e}", p.objective(x));
    assert!(p.objective(x).abs() < 1e-10);
    assert!((x[0] + x[1] - 1.0).abs() < 1e-10 && x[0] >= 0.0 && x[1] >= 0.0);
}
