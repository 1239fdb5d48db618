//! Soft rows handled natively (lazy slack coordinates) against the explicit-slack
//! formulation, solved by clarabel and by the same kernel with the slacks as variables.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{
    Active, ArrayStorage, Constraint, HARD, InputError, QpSolver, Settings, SetupError, Side,
    Status, VecStorage,
};
use qp_common::*;
use rand::RngExt;

/// A problem with row penalties (HARD or finite).
#[derive(Debug, Clone)]
struct Soft {
    p: Problem,
    rho: Vec<f64>,
}

impl Soft {
    fn soft_rows(&self) -> Vec<usize> {
        (0..self.p.m).filter(|&i| self.rho[i].is_finite()).collect()
    }

    /// The same problem with one explicit slack variable per soft row (appended after x):
    /// H gains diag(rho), soft row i reads l_i <= a_i'x - s_k <= u_i.
    fn explicit(&self) -> Problem {
        let (n, m) = (self.p.n, self.p.m);
        let soft = self.soft_rows();
        let na = n + soft.len();
        let mut H = vec![0.0; na * na];
        for i in 0..n {
            H[i * na..i * na + n].copy_from_slice(&self.p.H[i * n..(i + 1) * n]);
        }
        for (k, &i) in soft.iter().enumerate() {
            H[(n + k) * na + n + k] = self.rho[i];
        }
        let mut f = self.p.f.clone();
        f.resize(na, 0.0);
        let mut lb = self.p.lb.clone();
        lb.resize(na, f64::NEG_INFINITY);
        let mut ub = self.p.ub.clone();
        ub.resize(na, f64::INFINITY);
        let mut A = vec![0.0; m * na];
        for i in 0..m {
            A[i * na..i * na + n].copy_from_slice(&self.p.A[i * n..(i + 1) * n]);
            if let Some(k) = soft.iter().position(|&r| r == i) {
                A[i * na + n + k] = -1.0;
            }
        }
        Problem {
            n: na,
            m,
            H,
            f,
            lb,
            ub,
            A,
            l: self.p.l.clone(),
            u: self.p.u.clone(),
        }
    }

    /// The native kernel with working capacity `w`.
    fn native(&self, w: usize) -> QpSolver<VecStorage> {
        let p = &self.p;
        let mut s =
            QpSolver::new(VecStorage::with_capacity(p.n, p.m, w), Settings::default()).unwrap();
        s.load_soft(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u, &self.rho)
            .unwrap();
        s
    }
}

/// A random feasible problem, then a random subset of rows made soft (penalties 0.1..100)
/// and `conflicts` soft rows added that contradict a hard row (violated at any feasible x).
fn random_soft(rng: &mut Rng, n: usize, m: usize, conflicts: usize) -> Soft {
    let shape = Shape {
        bounds: true,
        equalities: (m / 6).min(n / 2),
        ..Shape::default()
    };
    let mut p = random_problem(rng, n, m, shape);
    let mut rho: Vec<f64> = (0..p.m)
        .map(|_| {
            if rng.random_bool(0.4) {
                10f64.powf(uniform(rng, -1.0, 2.0))
            } else {
                HARD
            }
        })
        .collect();
    for _ in 0..conflicts.min(p.m) {
        let i = rng.random_range(0..p.m);
        let a = p.row(i);
        let (lo, hi) = (p.l[i], p.u[i]);
        if hi.abs() < 1e20 {
            p.push_row(&a, hi + uniform(rng, 0.5, 2.0), f64::INFINITY);
        } else {
            p.push_row(&a, f64::NEG_INFINITY, lo - uniform(rng, 0.5, 2.0));
        }
        rho.push(10f64.powf(uniform(rng, -1.0, 2.0)));
    }
    Soft { p, rho }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// The warm solve `qp` of `sp` with f moved by `df` equals a cold solve of the same problem
/// (capacity `w`): x and slacks to 1e-8, row duals to 1e-7, objective to 1e-10.
fn matches_cold(qp: &QpSolver<VecStorage>, sp: &Soft, w: usize, df: &[f64], tick: usize) {
    let mut cold = sp.native(w);
    for (f, d) in cold.data_mut().f.iter_mut().zip(df) {
        *f += d;
    }
    assert_eq!(cold.solve(), Status::Solved, "tick {tick}");
    for (a, b) in qp.x().iter().zip(cold.x()) {
        assert!(close(*a, *b, 1e-8), "tick {tick}: x warm {a} cold {b}");
    }
    for (a, b) in qp.slacks().iter().zip(cold.slacks()) {
        assert!(close(*a, *b, 1e-8), "tick {tick}: slack warm {a} cold {b}");
    }
    for (a, b) in qp.row_duals().iter().zip(cold.row_duals()) {
        assert!(close(*a, *b, 1e-7), "tick {tick}: dual warm {a} cold {b}");
    }
    assert!(
        close(qp.objective(), cold.objective(), 1e-10),
        "tick {tick}"
    );
}

/// The solve `qp` of `sp` with f moved by `df` satisfies the KKT conditions of the explicit
/// problem (slacks as variables) to 1e-9, and every soft row's multiplier is rho_i s_i;
/// returns that explicit problem.
fn augmented_kkt_holds(qp: &QpSolver<VecStorage>, sp: &Soft, df: &[f64], tick: usize) -> Problem {
    let mut ex = sp.explicit();
    for (f, d) in ex.f.iter_mut().zip(df) {
        *f += d;
    }
    let soft = sp.soft_rows();
    let mut xa = qp.x().to_vec();
    xa.extend(soft.iter().map(|&i| qp.slacks()[i]));
    let mut z = qp.bound_duals().to_vec();
    z.resize(ex.n, 0.0);
    let kkt = kkt_residual(&ex, &xa, qp.row_duals(), &z);
    assert!(kkt < 1e-9, "tick {tick}: augmented KKT residual {kkt:e}");
    for &i in &soft {
        let (y, s) = (qp.row_duals()[i], qp.slacks()[i]);
        assert!(
            (y - sp.rho[i] * s).abs() <= 1e-12 * (1.0 + y.abs()),
            "tick {tick}"
        );
    }
    ex
}

/// Native vs explicit (kernel and clarabel): x, slacks, objective, augmented KKT and
/// y_i = rho_i s_i. Returns (iterations native, iterations explicit) when solved.
fn check(sp: &Soft, label: &str) -> Option<(usize, usize)> {
    let (n, m) = (sp.p.n, sp.p.m);
    let soft = sp.soft_rows();
    let mut nat = sp.native(n + soft.len());
    let st = nat.solve();
    let ex = sp.explicit();
    let mut exk = kernel(&ex, Settings::default());
    let st_ex = exk.solve();
    let (rst, xr, objr) = clarabel(&ex);
    match st {
        Status::Solved => {}
        Status::PrimalInfeasible { .. } => {
            assert!(
                matches!(st_ex, Status::PrimalInfeasible { .. }),
                "{label}: native infeasible, explicit {st_ex:?}"
            );
            assert_eq!(rst, RefStatus::Infeasible, "{label}: clarabel {rst:?}");
            return None;
        }
        other => panic!("{label}: native status {other:?}"),
    }
    assert_eq!(st_ex, Status::Solved, "{label}: explicit kernel");
    assert_eq!(rst, RefStatus::Solved, "{label}: clarabel");
    let (x, sl) = (nat.x(), nat.slacks());
    assert_eq!((x.len(), sl.len()), (n, m));
    let mut xa = x.to_vec();
    for (i, &s) in sl.iter().enumerate() {
        if soft.contains(&i) {
            xa.push(s);
        } else {
            assert_eq!(s, 0.0, "{label}: hard row {i} has a slack");
        }
    }
    for (j, v) in xa.iter().enumerate() {
        assert!(
            close(*v, exk.x()[j], 1e-6),
            "{label}: x[{j}] {v} vs explicit kernel {}",
            exk.x()[j]
        );
        assert!(
            close(*v, xr[j], 1e-6),
            "{label}: x[{j}] {v} vs clarabel {}",
            xr[j]
        );
    }
    let obj = nat.objective();
    assert!(
        close(obj, objr, 1e-8),
        "{label}: objective {obj} vs clarabel {objr}"
    );
    assert!(close(obj, exk.objective(), 1e-8));
    assert!(close(obj, ex.objective(&xa), 1e-10));
    let mut z = nat.bound_duals().to_vec();
    z.resize(ex.n, 0.0);
    let kkt = kkt_residual(&ex, &xa, nat.row_duals(), &z);
    assert!(kkt < 1e-9, "{label}: augmented KKT residual {kkt:e}");
    for &i in &soft {
        let (y, ys) = (nat.row_duals()[i], sp.rho[i] * sl[i]);
        assert!(
            (y - ys).abs() <= 1e-9 * (1.0 + ys.abs()),
            "{label}: row {i} dual {y} vs rho s {ys}"
        );
    }
    // A capacity for only the slacks active at the solution (plus one): coordinates of
    // soft rows that left the working set are released and reused.
    let active = soft.iter().filter(|&&i| sl[i] != 0.0).count();
    let mut small = sp.native(n + active + 1);
    match small.solve() {
        Status::Solved => {
            for (a, b) in small.x().iter().zip(x) {
                assert!(close(*a, *b, 1e-7), "{label}: small capacity x {a} vs {b}");
            }
            for (a, b) in small.slacks().iter().zip(sl) {
                assert!(close(*a, *b, 1e-7), "{label}: small capacity s {a} vs {b}");
            }
        }
        Status::CapacityExceeded => {}
        other => panic!("{label}: small capacity status {other:?}"),
    }
    Some((nat.iterations(), exk.iterations()))
}

#[test]
fn random_mixed_problems_match_explicit_slacks() {
    let mut rng = rng(7);
    let (mut solved, mut violated) = (0, 0);
    let (mut it_nat, mut it_ex) = (0, 0);
    for &(n, reps) in &[
        (2usize, 12usize),
        (3, 12),
        (5, 10),
        (8, 8),
        (13, 6),
        (21, 4),
        (34, 3),
        (55, 2),
        (80, 1),
    ] {
        for r in 0..reps {
            let m = rng.random_range(n / 2..=2 * n);
            let conflicts = rng.random_range(0..=(n / 3).max(1));
            let sp = random_soft(&mut rng, n, m, conflicts);
            if let Some((a, b)) = check(&sp, &format!("n {n} rep {r}")) {
                solved += 1;
                it_nat += a;
                it_ex += b;
                let mut nat = sp.native(n + sp.p.m);
                nat.solve();
                if nat.slacks().iter().any(|s| s.abs() > 0.1) {
                    violated += 1;
                }
            }
        }
    }
    eprintln!(
        "soft: {solved} solved ({violated} with a slack > 0.1), iterations native {it_nat} \
         explicit {it_ex}"
    );
    assert!(solved >= 50, "only {solved} solved");
    assert!(violated >= 30);
}

/// Rows contradicting each other: infeasible when hard, solvable (with large slacks) when
/// the contradicting ones are soft.
#[test]
fn hard_infeasible_becomes_solvable_when_soft() {
    let mut rng = rng(11);
    for n in [2usize, 6, 15, 40] {
        let base = random_soft(&mut rng, n, n, 0);
        let mut p = base.p.clone();
        let mut rho = vec![HARD; p.m];
        for i in 0..(n / 2).max(1) {
            let a = p.row(i);
            let v = if p.u[i].abs() < 1e20 { p.u[i] } else { p.l[i] };
            let l = if v.abs() < 1e20 { v + 3.0 } else { 3.0 };
            p.push_row(&a, l, l);
            rho.push(2.0);
            let b: Vec<f64> = a.iter().map(|v| -v).collect();
            p.push_row(&b, l, f64::INFINITY);
            rho.push(5.0);
        }
        let mut hard = kernel(&p, Settings::default());
        let hard_st = hard.solve();
        let first_conflict = n;
        let sp = Soft { p, rho };
        // The first added row is an equality a_0'x = u_0 + 3 with row 0 hard: the hard
        // problem is infeasible unless row 0 is infinite on both sides (it is not).
        assert!(
            matches!(hard_st, Status::PrimalInfeasible { .. }),
            "n {n}: hard {hard_st:?}"
        );
        check(&sp, &format!("conflict n {n}")).expect("soft version solved");
        let mut nat = sp.native(sp.p.n + sp.p.m);
        assert_eq!(nat.solve(), Status::Solved);
        assert!(
            nat.slacks()[first_conflict].abs() > 0.1,
            "n {n}: slack too small"
        );
    }
}

/// min 1/2 x^2 - 2x s.t. x <= 0 soft with penalty rho: x = s = 2 / (1 + rho), y = rho s
/// (the DAQP view: the active-set matrix a H^-1 a' + 1/rho = 1 + 1/rho).
#[test]
fn one_dimensional_soft_row_by_hand() {
    for rho in [0.01, 1.0, 3.0, 1e6] {
        let mut qp = QpSolver::new(ArrayStorage::<1, 1, 2>::new(), Settings::default()).unwrap();
        let d = qp.data_mut();
        d.H[0] = 1.0;
        d.f[0] = -2.0;
        d.A[0] = 1.0;
        d.u[0] = 0.0;
        d.rho[0] = rho;
        assert_eq!(qp.solve(), Status::Solved);
        let x = 2.0 / (1.0 + rho);
        assert!((qp.x()[0] - x).abs() < 1e-12 * (1.0 + x));
        assert!((qp.slacks()[0] - x).abs() < 1e-12 * (1.0 + x));
        let y = rho * x;
        assert!((qp.row_duals()[0] - y).abs() < 1e-10 * (1.0 + y));
        // DAQP: y = (a'x_unc - u) / (a H^-1 a' + 1/rho) with x_unc = 2.
        assert!((qp.row_duals()[0] - 2.0 / (1.0 + 1.0 / rho)).abs() < 1e-10 * (1.0 + y));
        let obj = 0.5 * x * x - 2.0 * x + 0.5 * rho * x * x;
        assert!((qp.objective() - obj).abs() < 1e-12);
    }
}

/// A soft row with a zero normal: its slack alone satisfies it, s = -clamp(0, l, u).
#[test]
fn zero_soft_row_is_met_by_its_slack() {
    let mut qp = QpSolver::new(VecStorage::with_capacity(2, 2, 4), Settings::default()).unwrap();
    qp.load_soft(
        &[1.0, 0.0, 0.0, 1.0],
        &[-1.0, 0.0],
        &[-1e20; 2],
        &[1e20; 2],
        &[0.0, 0.0, 0.0, 0.0],
        &[1.5, f64::NEG_INFINITY],
        &[f64::INFINITY, -0.5],
        &[4.0, 2.0],
    )
    .unwrap();
    assert_eq!(qp.solve(), Status::Solved);
    assert!((qp.x()[0] - 1.0).abs() < 1e-12 && qp.x()[1].abs() < 1e-12);
    assert!((qp.slacks()[0] + 1.5).abs() < 1e-12, "{:?}", qp.slacks());
    assert!((qp.slacks()[1] - 0.5).abs() < 1e-12, "{:?}", qp.slacks());
    assert!((qp.objective() - (-0.5 + 2.0 * 2.25 + 0.25)).abs() < 1e-12);
    assert!((qp.row_duals()[0] + 6.0).abs() < 1e-10 && (qp.row_duals()[1] - 1.0).abs() < 1e-10);
}

#[test]
fn capacity_is_checked_and_exceeding_it_is_a_status() {
    let err = QpSolver::new(ArrayStorage::<3, 1, 2>::new(), Settings::default()).unwrap_err();
    assert_eq!(
        err,
        SetupError::Capacity {
            capacity: 2,
            variables: 3
        }
    );
    assert!(QpSolver::new(VecStorage::with_capacity(3, 1, 2), Settings::default()).is_err());
    // x0 >= 1, x1 >= 1, x0 + x1 <= -1, all soft: all three are violated at the optimum and
    // need three slack coordinates.
    let data = |qp: &mut QpSolver<VecStorage>| {
        qp.load_soft(
            &[1.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0],
            &[-1e20; 2],
            &[1e20; 2],
            &[1.0, 0.0, 0.0, 1.0, -1.0, -1.0],
            &[1.0, 1.0, 1.0],
            &[1e20; 3],
            &[1.0, 2.0, 3.0],
        )
        .unwrap()
    };
    for w in 2..5 {
        let mut qp =
            QpSolver::new(VecStorage::with_capacity(2, 3, w), Settings::default()).unwrap();
        data(&mut qp);
        let st = qp.solve();
        assert_eq!(st, Status::CapacityExceeded, "w {w}");
        assert_eq!(st.as_str(), "numerical_error");
        assert!(qp.x().iter().all(|v| v.is_finite()));
    }
    let mut qp = QpSolver::new(VecStorage::with_capacity(2, 3, 5), Settings::default()).unwrap();
    data(&mut qp);
    assert_eq!(qp.solve(), Status::Solved);
    // Stationarity of the augmented problem: x_j = -(sum of row duals on x_j).
    let (x, y) = (qp.x(), qp.row_duals());
    assert!((x[0] + y[0] - y[2]).abs() < 1e-10 && (x[1] + y[1] - y[2]).abs() < 1e-10);
    for i in 0..3 {
        assert!(y[i] < 0.0, "row {i} pushes on its lower side");
        assert!((y[i] - [1.0, 2.0, 3.0][i] * qp.slacks()[i]).abs() < 1e-10);
    }
}

#[test]
fn bad_penalties_are_input_errors() {
    for bad in [f64::NAN, 0.0, -1.0, f64::NEG_INFINITY] {
        let mut qp =
            QpSolver::new(VecStorage::with_capacity(2, 2, 4), Settings::default()).unwrap();
        let d = qp.data_mut();
        d.H.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
        d.A.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
        d.u.fill(1.0);
        d.rho[0] = 1.0;
        d.rho[1] = bad;
        assert_eq!(
            qp.solve(),
            Status::InvalidInput(InputError::InvalidPenalty(1)),
            "rho {bad}"
        );
        assert!(qp.objective().is_nan());
    }
    let mut qp = QpSolver::new(VecStorage::new(1, 1), Settings::default()).unwrap();
    let err = qp
        .load_soft(&[1.0], &[0.0], &[0.0], &[1.0], &[1.0], &[0.0], &[1.0], &[])
        .unwrap_err();
    assert!(matches!(err, SetupError::Length { name: "rho", .. }));
}

/// Warm starts with soft rows in the working set reach the cold solution; the fixed-size
/// storage gives the same numbers as the run-time-size one.
#[test]
fn warm_starts_with_soft_rows_match_cold() {
    let mut rng = rng(23);
    const N: usize = 10;
    const M: usize = 16;
    let mut fixed = Box::new(
        QpSolver::new(
            ArrayStorage::<N, M, { 2 * N + M }>::new(),
            Settings::default(),
        )
        .unwrap(),
    );
    let mut warm_used = 0;
    let (mut it_warm, mut it_cold) = (0, 0);
    for tick in 0..30 {
        let mut sp = random_soft(&mut rng, N, M - 3, 3);
        sp.rho[0] = 1.0;
        let p = &sp.p;
        let mut cold = sp.native(2 * N + M);
        assert_eq!(cold.solve(), Status::Solved, "tick {tick}");
        let d = fixed.data_mut();
        d.H.copy_from_slice(&p.H);
        d.f.copy_from_slice(&p.f);
        d.lb.copy_from_slice(&p.lb);
        d.ub.copy_from_slice(&p.ub);
        d.A.copy_from_slice(&p.A);
        d.l.copy_from_slice(&p.l);
        d.u.copy_from_slice(&p.u);
        d.rho.copy_from_slice(&sp.rho);
        assert_eq!(fixed.solve_warm(), Status::Solved, "tick {tick}");
        for (a, b) in fixed.x().iter().zip(cold.x()) {
            assert!(close(*a, *b, 1e-8), "tick {tick}: warm {a} cold {b}");
        }
        for (a, b) in fixed.slacks().iter().zip(cold.slacks()) {
            assert!(close(*a, *b, 1e-8), "tick {tick}: slack warm {a} cold {b}");
        }
        // Perturb f slightly: the warm start from the soft working set needs few steps.
        let before: Vec<_> = fixed.working_set().collect();
        warm_used += before
            .iter()
            .filter(|a| matches!(a.constraint, mpc_runtime::qp::Constraint::Row(i) if sp.rho[i].is_finite()))
            .count();
        let d = fixed.data_mut();
        d.f[0] += 1e-3;
        assert_eq!(fixed.solve_warm(), Status::Solved);
        let mut again = sp.native(2 * N + M);
        again.data_mut().f[0] += 1e-3;
        assert_eq!(again.solve(), Status::Solved);
        for (a, b) in fixed.x().iter().zip(again.x()) {
            assert!(
                close(*a, *b, 1e-8),
                "tick {tick}: perturbed warm {a} cold {b}"
            );
        }
        it_warm += fixed.iterations();
        it_cold += again.iterations();
    }
    assert!(
        warm_used > 20,
        "soft rows rarely in the working set: {warm_used}"
    );
    assert!(
        it_warm < it_cold,
        "warm {it_warm} vs cold {it_cold} iterations"
    );
}

/// A warm start brings in the previous soft rows, whose multipliers are wrong for the new
/// data (folded, then left out of the next folded solve); the new violated soft rows fit in
/// the capacity n + 2.
#[test]
fn released_slack_coordinates_are_reused() {
    let mut qp = QpSolver::new(VecStorage::with_capacity(2, 4, 4), Settings::default()).unwrap();
    // x0 <= 0, x1 <= 0, x0 >= 0, x1 >= -0.5, all soft.
    qp.load_soft(
        &[1.0, 0.0, 0.0, 1.0],
        &[-1.0, -1.0],
        &[-1e20; 2],
        &[1e20; 2],
        &[1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0],
        &[f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0, -0.5],
        &[0.0, 0.0, f64::INFINITY, f64::INFINITY],
        &[1.0, 3.0, 2.0, 4.0],
    )
    .unwrap();
    assert_eq!(qp.solve(), Status::Solved);
    // x_j = s_j = 1 / (1 + rho_j) on the upper rows.
    assert!((qp.x()[0] - 0.5).abs() < 1e-12 && (qp.x()[1] - 0.25).abs() < 1e-12);
    assert_eq!(qp.working_dimension(), 4);
    qp.data_mut().f.copy_from_slice(&[1.0, 1.0]);
    assert_eq!(qp.solve_warm(), Status::Solved);
    // Lower rows active: x0 - s2 = 0, x0 + 1 + 2 s2 = 0 gives x0 = -1/3; x1 - s3 = -0.5,
    // x1 + 1 + 4 s3 = 0 gives x1 = -0.6.
    let (x, s) = (qp.x(), qp.slacks());
    assert!((x[0] + 1.0 / 3.0).abs() < 1e-12, "{x:?}");
    assert!((x[1] + 0.6).abs() < 1e-12, "{x:?}");
    assert!((s[2] - x[0]).abs() < 1e-12 && (s[3] - (x[1] + 0.5)).abs() < 1e-12);
    assert_eq!((s[0], s[1]), (0.0, 0.0));
    let y = qp.row_duals();
    assert!((y[2] - 2.0 * s[2]).abs() < 1e-12 && (y[3] - 4.0 * s[3]).abs() < 1e-12);
    assert!(y[0] == 0.0 && y[1] == 0.0);
    assert!(qp.working_dimension() <= 4);
}

/// A warm start folds its soft inequality members into the Hessian (no slack coordinates:
/// the working dimension stays n plus the soft equalities) and reports the same x, slacks, duals and objective as a cold solve,
/// with the augmented KKT conditions met.
#[test]
fn folded_soft_warm_members_match_cold() {
    let mut rng = rng(29);
    const N: usize = 12;
    const M: usize = 20;
    let (mut folded, mut soft_members) = (0, 0);
    for tick in 0..25 {
        let mut sp = random_soft(&mut rng, N, M - 4, 4);
        sp.p.lb.fill(-1e20);
        sp.p.ub.fill(1e20);
        // Penalties on the scale of H (larger ones are not folded: conditioning).
        let hmax = (0..N).map(|j| sp.p.H[j * N + j]).fold(0.0, f64::max);
        for i in 0..sp.p.m {
            let a2: f64 = sp.p.row(i).iter().map(|v| v * v).sum();
            if sp.rho[i].is_finite() && a2 > 0.0 {
                sp.rho[i] = sp.rho[i].min(10.0 * hmax / a2);
            }
        }
        let mut qp = sp.native(2 * N + M);
        assert_eq!(qp.solve(), Status::Solved, "tick {tick}");
        // Soft equality rows keep their coordinates; the other soft members are folded.
        let soft_eq = (0..sp.p.m)
            .filter(|&i| sp.rho[i].is_finite() && sp.p.l[i] == sp.p.u[i])
            .count();
        let soft_in = qp
            .working_set()
            .filter(|a| matches!(a.constraint, mpc_runtime::qp::Constraint::Row(i) if sp.rho[i].is_finite()))
            .count()
            - soft_eq;
        soft_members += soft_in;
        // The next tick: f moves a little, the working set stays.
        let df: Vec<f64> = (0..N).map(|_| uniform(&mut rng, -1e-4, 1e-4)).collect();
        for (f, d) in qp.data_mut().f.iter_mut().zip(&df) {
            *f += d;
        }
        assert_eq!(qp.solve_warm(), Status::Solved, "tick {tick}");
        if soft_in > 0 && qp.working_dimension() == N + soft_eq {
            folded += 1;
        }
        matches_cold(&qp, &sp, 2 * N + M, &df, tick);
        augmented_kkt_holds(&qp, &sp, &df, tick);
    }
    assert!(soft_members > 20, "soft rows rarely active: {soft_members}");
    assert!(
        folded > 10,
        "the warm start folded its soft members only {folded} times"
    );
}

/// Folded warm members whose multipliers end with the wrong sign are unfolded in place (their
/// slack coordinate enters the current factorization, no new one): the warm solve still
/// reports the x, slacks, duals and objective of a cold solve and of clarabel on the
/// explicit-slack formulation, with the augmented KKT conditions met. The ticks move f enough
/// that the previous working set is wrong for some folded rows; every other tick has finite
/// bounds, whose warm members are then factored last beside the folded rows.
#[test]
fn wrong_sign_folded_rows_unfold_in_place_and_match_cold() {
    let mut rng = rng(31);
    const N: usize = 12;
    const M: usize = 20;
    let (mut unfolded_ticks, mut unfolded_rows, mut bound_ticks) = (0, 0, 0);
    for tick in 0..60 {
        let mut sp = random_soft(&mut rng, N, M - 4, 4);
        if tick % 2 == 0 {
            sp.p.lb.fill(-1e20);
            sp.p.ub.fill(1e20);
        }
        let hmax = (0..N).map(|j| sp.p.H[j * N + j]).fold(0.0, f64::max);
        for i in 0..sp.p.m {
            let a2: f64 = sp.p.row(i).iter().map(|v| v * v).sum();
            if sp.rho[i].is_finite() && a2 > 0.0 {
                sp.rho[i] = sp.rho[i].min(10.0 * hmax / a2);
            }
        }
        let mut qp = sp.native(2 * N + M);
        assert_eq!(qp.solve(), Status::Solved, "tick {tick}");
        let fscale = sp.p.f.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let df: Vec<f64> = (0..N)
            .map(|_| uniform(&mut rng, -0.3, 0.3) * fscale)
            .collect();
        for (f, d) in qp.data_mut().f.iter_mut().zip(&df) {
            *f += d;
        }
        let bound_members = qp
            .working_set()
            .filter(|a| matches!(a.constraint, mpc_runtime::qp::Constraint::Bound(_)))
            .count();
        assert_eq!(qp.solve_warm(), Status::Solved, "tick {tick}");
        if qp.unfolded_in_place() > 0 {
            unfolded_ticks += 1;
            unfolded_rows += qp.unfolded_in_place();
            if bound_members > 0 {
                bound_ticks += 1;
            }
        }
        matches_cold(&qp, &sp, 2 * N + M, &df, tick);
        let ex = augmented_kkt_holds(&qp, &sp, &df, tick);
        let (rst, _, objr) = clarabel(&ex);
        assert_eq!(rst, RefStatus::Solved, "tick {tick}: clarabel");
        assert!(
            close(qp.objective(), objr, 1e-8),
            "tick {tick}: objective {} vs clarabel {objr}",
            qp.objective()
        );
    }
    eprintln!(
        "unfolded in place: {unfolded_rows} rows in {unfolded_ticks} of 60 ticks, \
         {bound_ticks} of them with bound members"
    );
    assert!(
        unfolded_ticks > 10,
        "rows were unfolded in place in only {unfolded_ticks} ticks"
    );
    assert!(
        bound_ticks > 3,
        "bound members beside unfolded rows in only {bound_ticks} ticks"
    );
}

/// Warm sets with soft members (their slack coordinates join them four at a time, soft
/// equalities among them, penalties too large to fold) take the blocked start
/// ([`QpSolver::warm_blocked`]) and report the x, slacks, duals and objective of a cold solve
/// with the augmented KKT conditions met to 1e-9, both when the warm set is the solution (a
/// small move of f) and when it is not (a large one: J is formed from the blocked
/// reflections and the iteration goes on); at sizes that leave remainders of the groups of
/// four. A capacity that cannot hold a slack coordinate per warm member keeps the
/// member-by-member start.
#[test]
fn soft_warm_sets_are_built_blocked_and_match_cold() {
    let mut rng = rng(37);
    let (mut blocked, mut soft_members, mut unblocked) = (0, 0, 0);
    for &(n, m) in &[(9usize, 20usize), (14, 40), (23, 60)] {
        for tick in 0..12 {
            let mut sp = random_soft(&mut rng, n, m - 4, 4);
            // Penalties far above the Hessian along their rows (as the C-Runner's): never
            // folded.
            let hmax = (0..n).map(|j| sp.p.H[j * n + j]).fold(0.0, f64::max);
            for i in 0..sp.p.m {
                let a2: f64 = sp.p.row(i).iter().map(|v| v * v).sum();
                if sp.rho[i].is_finite() && a2 > 0.0 {
                    sp.rho[i] = sp.rho[i].max(1e4 * hmax / a2);
                }
            }
            let w = 2 * n + sp.p.m;
            let mut qp = sp.native(w);
            assert_eq!(qp.solve(), Status::Solved, "n={n} tick {tick}");
            let warm: Vec<_> = qp.working_set().collect();
            let soft_in = warm
                .iter()
                .filter(|a| matches!(a.constraint, mpc_runtime::qp::Constraint::Row(i) if sp.rho[i].is_finite()))
                .count();
            let fscale = sp.p.f.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let eps = if tick % 2 == 0 { 1e-6 } else { 0.3 };
            let df: Vec<f64> = (0..n)
                .map(|_| uniform(&mut rng, -eps, eps) * fscale)
                .collect();
            for (f, d) in qp.data_mut().f.iter_mut().zip(&df) {
                *f += d;
            }
            let label = format!("n={n} tick {tick}");
            assert_eq!(qp.solve_warm(), Status::Solved, "{label}");
            if !warm.is_empty() && !qp.warm_restarted() {
                assert!(qp.warm_blocked(), "{label}: {} members", warm.len());
                blocked += 1;
                soft_members += soft_in;
            }
            matches_cold(&qp, &sp, w, &df, tick);
            // The KKT conditions of the explicit problem (y = rho s is its stationarity in s;
            // at these penalties it holds to the rounding of rho s, not to 1e-12).
            let mut ex = sp.explicit();
            for (f, d) in ex.f.iter_mut().zip(&df) {
                *f += d;
            }
            let mut xa = qp.x().to_vec();
            xa.extend(sp.soft_rows().iter().map(|&i| qp.slacks()[i]));
            let mut z = qp.bound_duals().to_vec();
            z.resize(ex.n, 0.0);
            let kkt = kkt_residual(&ex, &xa, qp.row_duals(), &z);
            assert!(kkt < 1e-9, "{label}: augmented KKT residual {kkt:e}");
            // A capacity one short of n plus the soft members: a coordinate per member does
            // not fit, and the set is not blocked.
            if soft_in >= 2 {
                let mut small = sp.native(n + soft_in - 1);
                for (f, d) in small.data_mut().f.iter_mut().zip(&df) {
                    *f += d;
                }
                small.set_working_set(&warm);
                small.solve_warm();
                assert!(!small.warm_blocked(), "{label}: capacity n + {soft_in} - 1");
                unblocked += 1;
            }
        }
    }
    assert!(blocked > 25, "blocked soft warm starts: {blocked}");
    assert!(
        soft_members > 60,
        "soft members of blocked starts: {soft_members}"
    );
    assert!(
        unblocked > 5,
        "unblocked small-capacity starts: {unblocked}"
    );
}

/// A soft warm member that leaves a deferred start with its slack coordinate (a negative
/// multiplier) and is violated at the start's x must not let the start be accepted: H = I
/// on x in R^8, x* = (-0.5, 2, 0, ..) without rows; soft rows x0 >= 0 and x1 - x0 >= 0
/// held at x = 0 have multipliers about -1.5 and -2 and both leave in one round, but x*
/// violates x0 >= 0 by 0.5; hard rows x2 >= 1, x3 >= 1 stay (half the set is kept).
#[test]
fn a_dropped_soft_member_violated_at_the_start_is_added_back() {
    let n = 8;
    let mut H = vec![0.0; n * n];
    for i in 0..n {
        H[i * n + i] = 1.0;
    }
    let mut f = vec![0.0; n];
    f[0] = 0.5;
    f[1] = -2.0;
    let mut p = Problem {
        n,
        m: 0,
        H,
        f,
        lb: vec![f64::NEG_INFINITY; n],
        ub: vec![f64::INFINITY; n],
        A: vec![],
        l: vec![],
        u: vec![],
    };
    let row = |e: &[(usize, f64)]| {
        let mut a = vec![0.0; n];
        for &(j, v) in e {
            a[j] = v;
        }
        a
    };
    p.push_row(&row(&[(0, 1.0)]), 0.0, f64::INFINITY);
    p.push_row(&row(&[(0, -1.0), (1, 1.0)]), 0.0, f64::INFINITY);
    p.push_row(&row(&[(2, 1.0)]), 1.0, f64::INFINITY);
    p.push_row(&row(&[(3, 1.0)]), 1.0, f64::INFINITY);
    let sp = Soft {
        p,
        rho: vec![1e6, 1e6, HARD, HARD],
    };
    let w = n + 4;
    let mut qp = sp.native(w);
    let set: Vec<Active> = (0..4)
        .map(|i| Active {
            constraint: Constraint::Row(i),
            side: Side::Lower,
        })
        .collect();
    assert_eq!(qp.set_working_set(&set), 4);
    assert_eq!(qp.solve_warm(), Status::Solved);
    assert!(qp.warm_blocked() && !qp.warm_restarted());
    // x0 >= 0 is met to its slack (rho 1e6: s about -5e-7), so the start was not accepted.
    assert!(qp.iterations() > 0, "iterations {}", qp.iterations());
    assert!(qp.x()[0] - qp.slacks()[0] >= -1e-12, "x0 {}", qp.x()[0]);
    matches_cold(&qp, &sp, w, &[0.0; 8], 0);
}
