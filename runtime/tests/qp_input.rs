//! Bad input, non-convex H, the iteration cap and a hand-derived optimum.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{
    Active, ArrayStorage, Constraint, InputError, QpSolver, Settings, SettingsBuilder, SetupError,
    Side, Status, VecStorage,
};
use qp_common::*;

/// minimize 1/2 |x|^2 - 2 x0 - 2 x1 s.t. x0 + x1 <= 1, 0 <= x0 <= 0.25, x1 free:
/// unconstrained (2, 2); the optimum is x = (0.25, 0.75) with the row active (y = 1.25) and
/// the upper bound of x0 active (z0 = 2 - 0.25 - 1.25 = 0.5).
fn hand_problem() -> Problem {
    Problem {
        n: 2,
        m: 1,
        H: vec![1.0, 0.0, 0.0, 1.0],
        f: vec![-2.0, -2.0],
        lb: vec![0.0, -1e20],
        ub: vec![0.25, 1e20],
        A: vec![1.0, 1.0],
        l: vec![f64::NEG_INFINITY],
        u: vec![1.0],
    }
}

#[test]
fn hand_derived_optimum_and_multipliers() {
    let p = hand_problem();
    let mut s = kernel(&p, Settings::default());
    assert_eq!(s.solve(), Status::Solved);
    let x = s.x();
    assert!(
        (x[0] - 0.25).abs() < 1e-14 && (x[1] - 0.75).abs() < 1e-14,
        "{x:?}"
    );
    assert!((s.row_duals()[0] - 1.25).abs() < 1e-14);
    assert!((s.bound_duals()[0] - 0.5).abs() < 1e-14);
    assert_eq!(s.bound_duals()[1], 0.0);
    let ws: Vec<Active> = s.working_set().collect();
    assert_eq!(ws.len(), 2);
    assert!(ws.contains(&Active {
        constraint: Constraint::Row(0),
        side: Side::Upper
    }));
    assert!(ws.contains(&Active {
        constraint: Constraint::Bound(0),
        side: Side::Upper
    }));
    // f(x) = 0.5 (0.0625 + 0.5625) - 2 = -1.6875
    assert!((s.objective() + 1.6875).abs() < 1e-14);
}

fn status_of(p: &Problem) -> Status {
    kernel(p, Settings::default()).solve()
}

#[test]
fn non_finite_and_crossed_data_are_invalid_input() {
    let base = hand_problem();
    let mut p = base.clone();
    p.H[2] = f64::NAN;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::NonFiniteHessian { row: 1, col: 0 })
    );
    let mut p = base.clone();
    p.f[1] = f64::INFINITY;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::NonFiniteLinear(1))
    );
    let mut p = base.clone();
    p.A[1] = f64::NEG_INFINITY;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::NonFiniteRow { row: 0, col: 1 })
    );
    let mut p = base.clone();
    p.lb[1] = f64::NAN;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::NanBound(Constraint::Bound(1)))
    );
    let mut p = base.clone();
    p.u[0] = f64::NAN;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::NanBound(Constraint::Row(0)))
    );
    let mut p = base.clone();
    p.lb[0] = 0.5;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::CrossedBounds(Constraint::Bound(0)))
    );
    let mut p = base.clone();
    p.l[0] = 2.0;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::CrossedBounds(Constraint::Row(0)))
    );
    let mut p = base.clone();
    p.l[0] = f64::INFINITY;
    p.u[0] = f64::INFINITY;
    assert_eq!(
        status_of(&p),
        Status::InvalidInput(InputError::CrossedBounds(Constraint::Row(0)))
    );
    let mut s = kernel(&p, Settings::default());
    s.solve();
    assert!(s.objective().is_nan() && s.x().iter().all(|v| v.is_finite()));
}

#[test]
fn singular_and_indefinite_hessians_are_reported() {
    let mut p = hand_problem();
    p.H = vec![1.0, 1.0, 1.0, 1.0];
    assert_eq!(status_of(&p), Status::NumericalError);
    p.H = vec![1.0, 0.0, 0.0, 0.0];
    assert_eq!(status_of(&p), Status::NumericalError);
    p.H = vec![1.0, 2.0, 2.0, 1.0];
    assert_eq!(status_of(&p), Status::NotConvex);
    p.H = vec![-1.0, 0.0, 0.0, 1.0];
    assert_eq!(status_of(&p), Status::NotConvex);
    // A random rank-deficient PSD H at n = 20.
    let mut rng = rng(21);
    let mut q = random_problem(&mut rng, 20, 10, Shape::default());
    let v: Vec<f64> = (0..20).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
    for i in 0..20 {
        for j in 0..20 {
            q.H[i * 20 + j] = v[i] * v[j];
        }
    }
    assert_eq!(status_of(&q), Status::NumericalError);
}

#[test]
fn zero_rows_and_equalities() {
    let mut p = hand_problem();
    p.push_row(&[0.0, 0.0], 0.5, 1.0);
    assert!(matches!(
        status_of(&p),
        Status::PrimalInfeasible {
            blocking: Active {
                constraint: Constraint::Row(1),
                ..
            }
        }
    ));
    let mut p = hand_problem();
    p.push_row(&[0.0, 0.0], -0.5, 1.0);
    assert_eq!(status_of(&p), Status::Solved);
    // Duplicate consistent equalities and an inconsistent one.
    let mut p = hand_problem();
    p.push_row(&[1.0, -1.0], 0.0, 0.0);
    p.push_row(&[2.0, -2.0], 0.0, 0.0);
    let mut s = kernel(&p, Settings::default());
    assert_eq!(s.solve(), Status::Solved);
    assert!((s.x()[0] - s.x()[1]).abs() < 1e-14 && (s.x()[0] - 0.25).abs() < 1e-14);
    p.push_row(&[-1.0, 1.0], 0.5, 0.5);
    assert!(matches!(status_of(&p), Status::PrimalInfeasible { .. }));
}

#[test]
fn iteration_cap_returns_the_last_iterate() {
    let mut rng = rng(22);
    let p = random_problem(
        &mut rng,
        30,
        120,
        Shape {
            bounds: true,
            ..Shape::default()
        },
    );
    let mut full = kernel(&p, Settings::default());
    assert_eq!(full.solve(), Status::Solved);
    assert!(full.iterations() > 3);
    let capped = SettingsBuilder::default().max_iter(3).build().unwrap();
    let mut s = kernel(&p, capped);
    assert_eq!(s.solve(), Status::MaxIterations);
    assert_eq!(s.iterations(), 3);
    assert!(s.x().iter().all(|v| v.is_finite()));
    // The dual iterate's objective is a lower bound of the optimum.
    assert!(s.objective() <= full.objective() + 1e-12);
    let zero = SettingsBuilder::default().max_iter(0).build().unwrap();
    assert_eq!(kernel(&p, zero).solve(), Status::MaxIterations);
}

#[test]
fn setup_errors() {
    assert!(matches!(
        SettingsBuilder::default().primal_tol(f64::NAN).build(),
        Err(SetupError::Setting {
            name: "primal_tol",
            ..
        })
    ));
    assert!(SettingsBuilder::default().dual_tol(0.0).build().is_err());
    let mut s = QpSolver::new(ArrayStorage::<2, 1>::new(), Settings::default()).unwrap();
    let err = s
        .load(
            &[1.0; 3],
            &[0.0; 2],
            &[0.0; 2],
            &[1.0; 2],
            &[1.0; 2],
            &[0.0],
            &[1.0],
        )
        .unwrap_err();
    assert_eq!(err.to_string(), "H: has 3 entries, expected 4");
    // A fixed-size solver solves the hand problem like the run-time one.
    let p = hand_problem();
    s.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
    assert_eq!(s.solve(), Status::Solved);
    assert!((s.x()[1] - 0.75).abs() < 1e-14);
}

/// Hock-Schittkowski 21 and 35 (classic small QPs with published optima).
#[test]
fn hock_schittkowski_21_and_35() {
    // HS21: min 0.01 x1^2 + x2^2 - 100 s.t. 10 x1 - x2 >= 10, 2 <= x1 <= 50, -50 <= x2 <= 50;
    // x* = (2, 0), f* = -99.96 (the constant -100 is added here).
    let p = Problem {
        n: 2,
        m: 1,
        H: vec![0.02, 0.0, 0.0, 2.0],
        f: vec![0.0, 0.0],
        lb: vec![2.0, -50.0],
        ub: vec![50.0, 50.0],
        A: vec![10.0, -1.0],
        l: vec![10.0],
        u: vec![f64::INFINITY],
    };
    let mut s = kernel(&p, Settings::default());
    assert_eq!(s.solve(), Status::Solved);
    assert!(
        (s.x()[0] - 2.0).abs() < 1e-12 && s.x()[1].abs() < 1e-12,
        "{:?}",
        s.x()
    );
    assert!((s.objective() - 100.0 + 99.96).abs() < 1e-12);
    // HS35: min 9 - 8x1 - 6x2 - 4x3 + 2x1^2 + 2x2^2 + x3^2 + 2x1x2 + 2x1x3
    // s.t. x1 + x2 + 2x3 <= 3, x >= 0; x* = (4/3, 7/9, 4/9), f* = 1/9.
    let p = Problem {
        n: 3,
        m: 1,
        H: vec![4.0, 2.0, 2.0, 2.0, 4.0, 0.0, 2.0, 0.0, 2.0],
        f: vec![-8.0, -6.0, -4.0],
        lb: vec![0.0; 3],
        ub: vec![f64::INFINITY; 3],
        A: vec![1.0, 1.0, 2.0],
        l: vec![f64::NEG_INFINITY],
        u: vec![3.0],
    };
    let mut s = kernel(&p, Settings::default());
    assert_eq!(s.solve(), Status::Solved);
    for (a, b) in s.x().iter().zip([4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0]) {
        assert!((a - b).abs() < 1e-12, "{:?}", s.x());
    }
    assert!((s.objective() + 9.0 - 1.0 / 9.0).abs() < 1e-12);
    assert!((s.row_duals()[0] - 2.0 / 9.0).abs() < 1e-12);
}

/// Garbage data (NaN, infinities, 1e300, zeros, crossed sides, random warm sets): every
/// solve returns a status, never panics, and a `Solved` x is finite and feasible.
#[test]
fn garbage_input_never_panics() {
    let mut rng = rng(23);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        0.0,
        1e-300,
        1e20,
        -1e20,
    ];
    let mut seen_solved = 0;
    for rep in 0..300 {
        let n = 1 + rep % 7;
        let m = rep % 9;
        let mut p = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                ..Shape::default()
            },
        );
        let k = rng_usize(&mut rng, 4);
        for _ in 0..k {
            let v = specials[rng_usize(&mut rng, specials.len())];
            match rng_usize(&mut rng, 7) {
                0 => p.H[rng_usize(&mut rng, n * n)] = v,
                1 => p.f[rng_usize(&mut rng, n)] = v,
                2 => p.lb[rng_usize(&mut rng, n)] = v,
                3 => p.ub[rng_usize(&mut rng, n)] = v,
                4 if m > 0 => p.A[rng_usize(&mut rng, m * n)] = v,
                5 if m > 0 => p.l[rng_usize(&mut rng, m)] = v,
                6 if m > 0 => p.u[rng_usize(&mut rng, m)] = v,
                _ => {}
            }
        }
        let mut s = kernel(&p, Settings::default());
        let warm: Vec<Active> = (0..rng_usize(&mut rng, 2 * n + 2))
            .map(|i| Active {
                constraint: if i % 2 == 0 {
                    Constraint::Bound(rng_usize(&mut rng, n + 2))
                } else {
                    Constraint::Row(rng_usize(&mut rng, m + 2))
                },
                side: if i % 3 == 0 { Side::Lower } else { Side::Upper },
            })
            .collect();
        s.set_working_set(&warm);
        let st = if rep % 2 == 0 {
            s.solve_warm()
        } else {
            s.solve()
        };
        if st == Status::Solved {
            seen_solved += 1;

            assert!(s.x().iter().all(|v| v.is_finite()), "rep {rep}");
            for i in 0..n {
                if p.lb[i].abs() < 1e20 {
                    assert!(
                        s.x()[i] >= p.lb[i] - 1e-6 * (1.0 + p.lb[i].abs()),
                        "rep {rep}"
                    );
                }
                if p.ub[i].abs() < 1e20 {
                    assert!(
                        s.x()[i] <= p.ub[i] + 1e-6 * (1.0 + p.ub[i].abs()),
                        "rep {rep}"
                    );
                }
            }
        }
    }
    assert!(seen_solved > 30, "{seen_solved}");
}

fn rng_usize(rng: &mut Rng, k: usize) -> usize {
    (uniform(rng, 0.0, 1.0) * k as f64) as usize % k.max(1)
}

/// H is checked by the factorization of the start, not by a pass of its own: an entry at or
/// beyond INFINITY that still factors (a diagonal of 1e21) is reported as before, by cold
/// and warm (deferred, reversed-factor, folded) starts, and before the other errors in the
/// order of the checks (H's row i before f_i, H before the sides, the rows and an infeasible
/// zero row).
#[test]
fn a_hessian_beyond_infinity_is_reported_by_every_start() {
    let hess = |row, col| Status::InvalidInput(InputError::NonFiniteHessian { row, col });
    let mut p = hand_problem();
    p.H[3] = 1e21;
    assert_eq!(status_of(&p), hess(1, 1));
    p.H[3] = 1.0;
    p.H[0] = f64::INFINITY;
    assert_eq!(status_of(&p), hess(0, 0));
    // Ordering against the other checks.
    let mut p = hand_problem();
    p.H[2] = f64::NAN;
    let mut q = p.clone();
    q.f[0] = f64::NAN;
    assert_eq!(
        status_of(&q),
        Status::InvalidInput(InputError::NonFiniteLinear(0))
    );
    let mut q = p.clone();
    q.f[1] = f64::NAN;
    assert_eq!(status_of(&q), hess(1, 0));
    let mut q = p.clone();
    q.lb[0] = f64::NAN;
    assert_eq!(status_of(&q), hess(1, 0));
    let mut q = p.clone();
    q.A[0] = f64::INFINITY;
    assert_eq!(status_of(&q), hess(1, 0));
    let mut q = p.clone();
    q.push_row(&[0.0, 0.0], 0.5, 1.0);
    assert_eq!(status_of(&q), hess(1, 0));
    // Warm starts at n 40: a deferred one (a few bound and row members, the reversed factor
    // for rows supported on a prefix), one with every member (not deferred) and a folded
    // one (soft members), each with H's entry (30, 7) at 1e21 or NaN, or its diagonal at
    // 1e21 (which factors).
    let mut rng = rng(23);
    let n = 40;
    let shape = Shape {
        bounds: true,
        ..Shape::default()
    };
    let p = random_problem(&mut rng, n, 120, shape);
    let mut folded = 0;
    for soft in [false, true] {
        let rho = vec![if soft { 10.0 } else { f64::INFINITY }; p.m];
        let solver = || {
            let storage = VecStorage::with_capacity(n, p.m, n + p.m);
            let mut s = QpSolver::new(storage, Settings::default()).unwrap();
            s.load_soft(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u, &rho)
                .unwrap();
            s
        };
        let mut solved = solver();
        assert_eq!(solved.solve(), Status::Solved);
        let full: Vec<Active> = solved.working_set().collect();
        assert!(full.len() > 8, "members {}", full.len());
        for members in [3, full.len()] {
            for (at, v) in [
                (30 * n + 7, 1e21),
                (30 * n + 7, f64::NAN),
                (30 * n + 30, 1e21),
            ] {
                let mut s = solver();
                s.set_working_set(&full[..members]);
                // Without the bad entry the same start solves (and folds, for the soft set).
                if v == 1e21 && at == 30 * n + 30 {
                    s.data_mut().H[at] *= 1.0 + 1e-9;
                    assert_eq!(s.solve_warm(), Status::Solved);
                    folded += usize::from(soft && members > 3 && s.iterations() == 0);
                    s.set_working_set(&full[..members]);
                }
                s.data_mut().H[at] = v;
                let (row, col) = (at / n, at % n);
                assert_eq!(
                    s.solve_warm(),
                    hess(row, col),
                    "{members} members, soft {soft}"
                );
                assert!(s.objective().is_nan() && s.x().iter().all(|x| *x == 0.0));
            }
        }
    }
    assert_eq!(folded, 1, "accepted folded warm starts");
}

/// A solve that ends before its duals are formed (invalid input, found by validation or by
/// the factorization; an indefinite or singular H) leaves zero multipliers and slacks, not the previous
/// solve's: every solve of the same kernel after a solved one with nonzero duals.
#[test]
fn failed_solves_leave_zero_duals() {
    let p = hand_problem();
    let rho = [10.0];
    let mut s = QpSolver::new(VecStorage::with_capacity(2, 1, 3), Settings::default()).unwrap();
    // H[4] stands for f[0] (an error of validation).
    let bad: [(usize, f64, Status); 5] = [
        (
            4,
            f64::NAN,
            Status::InvalidInput(InputError::NonFiniteLinear(0)),
        ),
        (
            0,
            f64::NAN,
            Status::InvalidInput(InputError::NonFiniteHessian { row: 0, col: 0 }),
        ),
        (
            3,
            1e21,
            Status::InvalidInput(InputError::NonFiniteHessian { row: 1, col: 1 }),
        ),
        (3, -1.0, Status::NotConvex),
        (2, 1.0, Status::NumericalError),
    ];
    for (at, v, want) in bad {
        for warm in [false, true] {
            s.load_soft(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u, &rho)
                .unwrap();
            assert_eq!(s.solve(), Status::Solved);
            let nonzero = |s: &QpSolver<VecStorage>| {
                s.row_duals()[0] != 0.0 && s.slacks()[0] != 0.0 && s.bound_duals()[0] != 0.0
            };
            assert!(nonzero(&s), "{:?} {:?}", s.row_duals(), s.bound_duals());
            if at == 4 {
                s.data_mut().f[0] = v;
            } else {
                s.data_mut().H[at] = v;
            }
            if at == 2 {
                s.data_mut().H[0] = 1.0;
                s.data_mut().H[3] = 1.0;
            }
            let st = if warm { s.solve_warm() } else { s.solve() };
            assert_eq!(st, want, "H[{at}] = {v}, warm {warm}");
            let zero = |v: &[f64]| v.iter().all(|x| *x == 0.0);
            assert!(zero(s.row_duals()) && zero(s.bound_duals()) && zero(s.slacks()));
        }
    }
}
