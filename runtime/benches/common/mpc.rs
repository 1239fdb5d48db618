//! The random MPC-shaped condensed problems of `benches/qp.rs` (shared with
//! `examples/qp_loop.rs`): H = Gamma' W Gamma + R with Gamma block lower triangular, rows from
//! prediction blocks.
#![allow(non_snake_case, dead_code)]

use mpc_runtime::qp::{Active, QpSolver, Settings, Status, VecStorage};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A condensed MPC problem with nu = 6 inputs per step over n / 6 steps, 12 states and
/// m / steps output rows per step; `tick` shifts the initial state (the next control tick).
pub struct Mpc {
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

pub fn mpc_problem(n: usize, m: usize, seed: u64, tick: f64) -> Mpc {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (nu, nx) = (6, 12);
    let steps = n / nu;
    let n = steps * nu;
    let rows_per_step = m.div_ceil(steps);
    // x+ = Ad x + Bd u with a lightly damped random Ad.
    let mut Ad = vec![0.0; nx * nx];
    for i in 0..nx {
        for j in 0..nx {
            Ad[i * nx + j] = if i == j {
                0.98
            } else {
                0.05 * rng.random_range(-1.0..1.0)
            };
        }
    }
    let Bd: Vec<f64> = (0..nx * nu)
        .map(|_| 0.1 * rng.random_range(-1.0..1.0))
        .collect();
    // Gamma: block (i, j) = Ad^(i-j) Bd for j <= i; Phi x0 the free response.
    let mut Gamma = vec![0.0; steps * nx * n];
    let mut blk = Bd.clone();
    for d in 0..steps {
        for i in d..steps {
            let j = i - d;
            for r in 0..nx {
                for c in 0..nu {
                    Gamma[(i * nx + r) * n + j * nu + c] = blk[r * nu + c];
                }
            }
        }
        let mut next = vec![0.0; nx * nu];
        for r in 0..nx {
            for c in 0..nu {
                next[r * nu + c] = (0..nx).map(|k| Ad[r * nx + k] * blk[k * nu + c]).sum();
            }
        }
        blk = next;
    }
    let x0: Vec<f64> = (0..nx)
        .map(|i| rng.random_range(-1.0..1.0) + tick * (i as f64 * 0.7).sin())
        .collect();
    let mut free = vec![0.0; steps * nx];
    let mut xs = x0.clone();
    for i in 0..steps {
        let mut nx_ = vec![0.0; nx];
        for r in 0..nx {
            nx_[r] = (0..nx).map(|k| Ad[r * nx + k] * xs[k]).sum();
        }
        xs = nx_;
        free[i * nx..(i + 1) * nx].copy_from_slice(&xs);
    }
    // H = Gamma'Gamma + 0.01 I, f = Gamma' free (track zero).
    let mut H = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..=a {
            let s: f64 = (0..steps * nx)
                .map(|k| Gamma[k * n + a] * Gamma[k * n + b])
                .sum();
            H[a * n + b] = s + if a == b {
                0.01 + 1e-3 * tick.abs()
            } else {
                0.0
            };
            H[b * n + a] = H[a * n + b];
        }
    }
    let f: Vec<f64> = (0..n)
        .map(|a| (0..steps * nx).map(|k| Gamma[k * n + a] * free[k]).sum())
        .collect();
    // Output rows C_i Gamma_i: an output of the predicted state at step i.
    let mut A = vec![];
    for i in 0..steps {
        for _ in 0..rows_per_step {
            if A.len() == m * n {
                break;
            }
            let cvec: Vec<f64> = (0..nx).map(|_| rng.random_range(-1.0..1.0)).collect();
            for c in 0..n {
                A.push(
                    (0..nx)
                        .map(|r| cvec[r] * Gamma[(i * nx + r) * n + c])
                        .sum::<f64>(),
                );
            }
        }
    }
    let m = A.len() / n;
    // Sides around a feasible point U_f = U*/2 (U* the unconstrained optimum, clipped to the
    // input bounds): half-width s |v* - v_f| with s ~ U(0.5, 3), so about a fifth of the rows
    // cut U* off.
    let lb = vec![-1.5; n];
    let ub = vec![1.5; n];
    let mut unc = QpSolver::new(VecStorage::new(n, 0), Settings::default()).unwrap();
    unc.load(&H, &f, &vec![-1e20; n], &vec![1e20; n], &[], &[], &[])
        .unwrap();
    assert_eq!(unc.solve(), Status::Solved);
    let Ustar: Vec<f64> = unc.x().iter().map(|v| v.clamp(-1.5, 1.5)).collect();
    let mut l = vec![0.0; m];
    let mut u = vec![0.0; m];
    for i in 0..m {
        let row = &A[i * n..(i + 1) * n];
        let vs: f64 = row.iter().zip(&Ustar).map(|(a, b)| a * b).sum();
        let vf = 0.5 * vs;
        let w = rng.random_range(0.5..3.0) * (vs - vf).abs() + 1e-3;
        l[i] = vf - w;
        u[i] = vf + w;
    }
    Mpc {
        n,
        m,
        H,
        f,
        lb,
        ub,
        A,
        l,
        u,
    }
}

/// The kernel loaded with `p`.
pub fn kernel_for(p: &Mpc) -> QpSolver<VecStorage> {
    let mut s = QpSolver::new(VecStorage::new(p.n, p.m), Settings::default()).unwrap();
    s.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
    s
}

/// One timed case: the problem of the tick `shift` after the one that gives the warm working
/// set, a kernel for its cold solves and one for its warm solves, each solved once.
pub struct Case {
    pub p: Mpc,
    pub cold: QpSolver<VecStorage>,
    pub warm: QpSolver<VecStorage>,
    pub set: Vec<Active>,
}

pub fn case(n: usize, m: usize, shift: f64) -> Case {
    let p0 = mpc_problem(n, m, 7, 0.0);
    let p = mpc_problem(n, m, 7, shift);
    let mut s0 = kernel_for(&p0);
    assert_eq!(s0.solve(), Status::Solved);
    let set: Vec<Active> = s0.working_set().collect();
    let mut cold = kernel_for(&p);
    assert_eq!(cold.solve(), Status::Solved);
    let mut warm = kernel_for(&p);
    warm.set_working_set(&set);
    assert_eq!(warm.solve_warm(), Status::Solved);
    Case { p, cold, warm, set }
}
