//! Shared helpers of the QP kernel tests: random problems, the clarabel reference, KKT checks.
#![allow(dead_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpc_runtime::qp::{QpSolver, Settings, VecStorage};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub type Rng = ChaCha8Rng;

pub fn rng(seed: u64) -> Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// minimize 1/2 x'Hx + f'x s.t. lb <= x <= ub, l <= Ax <= u (dense row-major).
#[derive(Debug, Clone)]
pub struct Problem {
    pub n: usize,
    pub m: usize,
    pub H: Vec<f64>,
    pub f: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    pub A: Vec<f64>,
    pub l: Vec<f64>,
    pub u: Vec<f64>,
}

impl Problem {
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let mut v = 0.0;
        for i in 0..n {
            let hx: f64 = (0..n).map(|j| self.H[i * n + j] * x[j]).sum();
            v += x[i] * (0.5 * hx + self.f[i]);
        }
        v
    }
    /// No rows, no bounds, f = 0: the start of a problem built around a chosen optimum.
    pub fn free(n: usize, H: Vec<f64>) -> Problem {
        Problem {
            n,
            m: 0,
            H,
            f: vec![0.0; n],
            lb: vec![f64::NEG_INFINITY; n],
            ub: vec![f64::INFINITY; n],
            A: vec![],
            l: vec![],
            u: vec![],
        }
    }
    /// H x.
    pub fn hx(&self, x: &[f64]) -> Vec<f64> {
        let n = self.n;
        (0..n)
            .map(|i| (0..n).map(|j| self.H[i * n + j] * x[j]).sum())
            .collect()
    }
    pub fn row_value(&self, i: usize, x: &[f64]) -> f64 {
        (0..self.n).map(|j| self.A[i * self.n + j] * x[j]).sum()
    }
    /// Appends a row.
    pub fn push_row(&mut self, a: &[f64], l: f64, u: f64) {
        self.A.extend_from_slice(a);
        self.l.push(l);
        self.u.push(u);
        self.m += 1;
    }
    pub fn row(&self, i: usize) -> Vec<f64> {
        self.A[i * self.n..(i + 1) * self.n].to_vec()
    }
}

/// Options of [`random_problem`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Shape {
    pub bounds: bool,
    pub equalities: usize,
    pub duplicates: usize,
    pub parallel: usize,
}

pub fn uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// A random SPD H = MM'/n + 0.1 I.
pub fn random_spd(rng: &mut Rng, n: usize) -> Vec<f64> {
    let M: Vec<f64> = (0..n * n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    let mut H = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (0..n).map(|k| M[i * n + k] * M[j * n + k]).sum();
            H[i * n + j] = s / n as f64 + if i == j { 0.1 } else { 0.0 };
        }
    }
    H
}

/// A feasible random problem: constraints are built around a random point x0 that satisfies
/// them all (strictly the inequalities); f is large enough that many are active.
pub fn random_problem(rng: &mut Rng, n: usize, m: usize, shape: Shape) -> Problem {
    let H = random_spd(rng, n);
    let x0: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    let f: Vec<f64> = (0..n).map(|_| uniform(rng, -5.0, 5.0)).collect();
    let (mut lb, mut ub) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    if shape.bounds {
        for i in 0..n {
            match rng.random_range(0..4) {
                0 => {}
                1 => lb[i] = x0[i] - uniform(rng, 0.05, 1.0),
                2 => ub[i] = x0[i] + uniform(rng, 0.05, 1.0),
                _ => {
                    lb[i] = x0[i] - uniform(rng, 0.05, 1.0);
                    ub[i] = x0[i] + uniform(rng, 0.05, 1.0);
                }
            }
        }
    }
    let mut p = Problem {
        n,
        m: 0,
        H,
        f,
        lb,
        ub,
        A: vec![],
        l: vec![],
        u: vec![],
    };
    for k in 0..m {
        let a: Vec<f64> = (0..n)
            .map(|_| {
                if rng.random_bool(0.6) {
                    uniform(rng, -1.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect();
        let v: f64 = a.iter().zip(&x0).map(|(a, b)| a * b).sum();
        if k < shape.equalities {
            p.push_row(&a, v, v);
            continue;
        }
        let (mut lo, mut hi) = (v - uniform(rng, 0.05, 1.0), v + uniform(rng, 0.05, 1.0));
        match rng.random_range(0..3) {
            0 => lo = -1e20,
            1 => hi = f64::INFINITY,
            _ => {}
        }
        p.push_row(&a, lo, hi);
    }
    for _ in 0..shape.duplicates.min(p.m) {
        let i = rng.random_range(0..p.m);
        let a = p.row(i);
        let (l, u) = (p.l[i], p.u[i]);
        p.push_row(&a, l, u);
    }
    for _ in 0..shape.parallel.min(p.m) {
        let i = rng.random_range(0..p.m);
        let s = if rng.random_bool(0.5) { 2.5 } else { -0.7 };
        let a: Vec<f64> = p.row(i).iter().map(|v| s * v).collect();
        let v: f64 = a.iter().zip(&x0).map(|(a, b)| a * b).sum();
        // Looser than the original row on one side, tight-ish on the other.
        p.push_row(&a, v - uniform(rng, 0.0, 0.5), v + uniform(rng, 0.0, 0.5));
    }
    p
}

/// A problem with a known optimum x* at which `active` rows (possibly more than n) and some
/// bounds are active, half of them with zero multiplier: a degenerate vertex.
pub fn degenerate_problem(rng: &mut Rng, n: usize, m: usize, active: usize) -> (Problem, Vec<f64>) {
    let H = random_spd(rng, n);
    let xs: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    let mut p = Problem::free(n, H);
    // Stationarity: Hx* + f + A'y + z = 0.
    let mut g = p.hx(&xs);
    // A few parent rows; the active rows are combinations of them, so they are dependent.
    let parents = (n / 2).max(1);
    let base: Vec<Vec<f64>> = (0..parents)
        .map(|_| (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect())
        .collect();
    for k in 0..m {
        let a: Vec<f64> = if k < active {
            let i = rng.random_range(0..parents);
            let j = rng.random_range(0..parents);
            let (s, t) = (uniform(rng, 0.5, 1.5), uniform(rng, -1.0, 1.0));
            (0..n).map(|c| s * base[i][c] + t * base[j][c]).collect()
        } else {
            (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect()
        };
        let v: f64 = a.iter().zip(&xs).map(|(a, b)| a * b).sum();
        if k < active {
            let y = if rng.random_bool(0.5) {
                0.0
            } else {
                uniform(rng, 0.1, 2.0)
            };
            if rng.random_bool(0.5) {
                // Upper side active: y >= 0.
                p.push_row(&a, v - uniform(rng, 0.1, 1.0), v);
                for c in 0..n {
                    g[c] += a[c] * y;
                }
            } else {
                p.push_row(&a, v, f64::INFINITY);
                for c in 0..n {
                    g[c] -= a[c] * y;
                }
            }
        } else {
            p.push_row(&a, v - uniform(rng, 0.1, 1.0), v + uniform(rng, 0.1, 1.0));
        }
    }
    for i in 0..n {
        if rng.random_bool(0.3) {
            let z = if rng.random_bool(0.5) {
                0.0
            } else {
                uniform(rng, 0.1, 2.0)
            };
            p.ub[i] = xs[i];
            g[i] += z;
        } else if rng.random_bool(0.3) {
            p.lb[i] = xs[i] - uniform(rng, 0.1, 1.0);
        }
    }
    p.f = g.iter().map(|v| -v).collect();
    (p, xs)
}

/// The kernel on p (run-time size).
pub fn kernel(p: &Problem, settings: Settings) -> QpSolver<VecStorage> {
    let mut s = QpSolver::new(VecStorage::new(p.n, p.m), settings).unwrap();
    s.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
    s
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefStatus {
    Solved,
    Infeasible,
    Other,
}

/// The clarabel reference with tightened tolerances: (status, x, objective).
pub fn clarabel(p: &Problem) -> (RefStatus, Vec<f64>, f64) {
    clarabel_tol(p, 1e-11)
}

/// The clarabel reference with gap and feasibility tolerances `tol`.
pub fn clarabel_tol(p: &Problem, tol: f64) -> (RefStatus, Vec<f64>, f64) {
    let n = p.n;
    let fin = |v: f64| v.abs() < 1e20;
    let mut eq_rows: Vec<(Vec<f64>, f64)> = vec![];
    let mut ineq_rows: Vec<(Vec<f64>, f64)> = vec![];
    let mut push = |a: Vec<f64>, lo: f64, hi: f64| {
        if lo == hi {
            eq_rows.push((a, lo));
            return;
        }
        if fin(hi) {
            ineq_rows.push((a.clone(), hi));
        }
        if fin(lo) {
            ineq_rows.push((a.iter().map(|v| -v).collect(), -lo));
        }
    };
    for i in 0..p.m {
        push(p.row(i), p.l[i], p.u[i]);
    }
    for i in 0..n {
        let mut e = vec![0.0; n];
        e[i] = 1.0;
        push(e, p.lb[i], p.ub[i]);
    }
    let rows: Vec<Vec<f64>> = eq_rows
        .iter()
        .chain(&ineq_rows)
        .map(|(a, _)| a.clone())
        .collect();
    let b: Vec<f64> = eq_rows.iter().chain(&ineq_rows).map(|(_, b)| *b).collect();
    let A = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(rows.iter().map(|r| r.iter()))
    };
    let Hrows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { p.H[i * n + j] } else { 0.0 })
                .collect()
        })
        .collect();
    let P = CscMatrix::from(Hrows.iter().map(|r| r.iter()));
    let mut cones = vec![];
    if !eq_rows.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq_rows.len()));
    }
    if !ineq_rows.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq_rows.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .max_iter(400)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&P, &p.f, &A, &b, &cones, settings).unwrap();
    solver.solve();
    let st = match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => RefStatus::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            RefStatus::Infeasible
        }
        _ => RefStatus::Other,
    };
    (st, solver.solution.x.clone(), solver.solution.obj_val)
}

/// Largest KKT residual of the kernel's solution, each relative to the data's scale:
/// stationarity, primal feasibility, complementarity and dual sign.
pub fn kkt_residual(p: &Problem, x: &[f64], y: &[f64], z: &[f64]) -> f64 {
    let n = p.n;
    let scale = 1.0 + p.f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut worst = 0.0f64;
    for j in 0..n {
        let mut g = p.f[j] + z[j];
        for i in 0..n {
            g += p.H[j * n + i] * x[i];
        }
        for i in 0..p.m {
            g += p.A[i * n + j] * y[i];
        }
        worst = worst.max(g.abs() / scale);
    }
    let mut side = |v: f64, lo: f64, hi: f64, mult: f64, nrm: f64| {
        let nrm = nrm.max(1e-300);
        if lo.abs() < 1e20 {
            worst = worst.max((lo - v) / nrm);
        }
        if hi.abs() < 1e20 {
            worst = worst.max((v - hi) / nrm);
        }
        // Complementarity with the sign convention: y > 0 at hi, y < 0 at lo.
        if mult > 0.0 {
            let gap = if hi.abs() < 1e20 {
                (hi - v).abs()
            } else {
                f64::INFINITY
            };
            worst = worst.max((mult * gap / nrm).min(mult));
        } else if mult < 0.0 {
            let gap = if lo.abs() < 1e20 {
                (v - lo).abs()
            } else {
                f64::INFINITY
            };
            worst = worst.max((-mult * gap / nrm).min(-mult));
        }
    };
    for i in 0..p.m {
        let a = p.row(i);
        let nrm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        side(p.row_value(i, x), p.l[i], p.u[i], y[i], nrm);
    }
    for j in 0..n {
        side(x[j], p.lb[j], p.ub[j], z[j], 1.0);
    }
    worst
}
