//! The QP kernel (cold and warm) against clarabel on MPC-shaped condensed problems:
//! H = Gamma' W Gamma + R with Gamma block lower triangular, rows from prediction blocks.
#![allow(non_snake_case)]

use std::hint::black_box;
use std::time::Duration;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mpc_runtime::qp::{Active, Constraint, QpSolver, Settings, Status, VecStorage};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A condensed MPC problem with nu = 6 inputs per step over n / 6 steps, 12 states and
/// m / steps output rows per step; `tick` shifts the initial state (the next control tick).
struct Mpc {
    n: usize,
    m: usize,
    H: Vec<f64>,
    f: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    A: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
}

fn mpc_problem(n: usize, m: usize, seed: u64, tick: f64) -> Mpc {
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

fn kernel_for(p: &Mpc) -> QpSolver<VecStorage> {
    let mut s = QpSolver::new(VecStorage::new(p.n, p.m), Settings::default()).unwrap();
    s.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
    s
}

/// clarabel data of the same problem (setup and solve are timed together per call).
struct ClarabelQp {
    P: CscMatrix<f64>,
    q: Vec<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

fn clarabel_for(p: &Mpc) -> ClarabelQp {
    let n = p.n;
    let mut rows: Vec<Vec<f64>> = vec![];
    let mut b = vec![];
    for i in 0..p.m {
        let a = &p.A[i * n..(i + 1) * n];
        rows.push(a.to_vec());
        b.push(p.u[i]);
        rows.push(a.iter().map(|v| -v).collect());
        b.push(-p.l[i]);
    }
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        rows.push(e.clone());
        b.push(p.ub[j]);
        e[j] = -1.0;
        rows.push(e);
        b.push(-p.lb[j]);
    }
    let upper: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { p.H[i * n + j] } else { 0.0 })
                .collect()
        })
        .collect();
    ClarabelQp {
        P: CscMatrix::from(upper.iter().map(|r| r.iter())),
        q: p.f.clone(),
        A: CscMatrix::from(rows.iter().map(|r| r.iter())),
        cones: vec![SupportedConeT::NonnegativeConeT(b.len())],
        b,
    }
}

fn clarabel_solve(c: &ClarabelQp) -> f64 {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(&c.P, &c.q, &c.A, &c.b, &c.cones, settings).unwrap();
    s.solve();
    s.solution.obj_val
}

/// `shift` perturbs the initial state (and H) of the timed tick relative to the tick that
/// gives the warm working set: 0.01 is roughly 10 ms of motion, 0.05 a large jump.
fn bench_case(c: &mut Criterion, group: &str, n: usize, m: usize, shift: f64) {
    let p0 = mpc_problem(n, m, 7, 0.0);
    let p1 = mpc_problem(n, m, 7, shift);
    let mut s0 = kernel_for(&p0);
    assert_eq!(s0.solve(), Status::Solved);
    let warm: Vec<Active> = s0.working_set().collect();
    let mut cold = kernel_for(&p1);
    assert_eq!(cold.solve(), Status::Solved);
    let mut warm_solver = kernel_for(&p1);
    warm_solver.set_working_set(&warm);
    assert_eq!(warm_solver.solve_warm(), Status::Solved);
    let cq = clarabel_for(&p1);
    let obj_ref = clarabel_solve(&cq);
    assert!((obj_ref - cold.objective()).abs() < 1e-6 * (1.0 + obj_ref.abs()));
    let bounds = cold
        .working_set()
        .filter(|a| matches!(a.constraint, Constraint::Bound(_)))
        .count();
    eprintln!(
        "{group} n={} m={} shift={shift}: active {} ({bounds} bounds; warm start set {}), iterations cold {} warm {}",
        p1.n,
        p1.m,
        cold.working_set().count(),
        warm.len(),
        cold.iterations(),
        warm_solver.iterations()
    );
    let mut g = c.benchmark_group(group);
    let id = format!("n{}_m{}_shift{shift}", p1.n, p1.m);
    g.bench_function(BenchmarkId::new("kernel_cold", &id), |b| {
        b.iter(|| black_box(cold.solve()))
    });
    g.bench_function(BenchmarkId::new("kernel_warm", &id), |b| {
        b.iter(|| {
            warm_solver.set_working_set(&warm);
            black_box(warm_solver.solve_warm())
        })
    });
    g.bench_function(BenchmarkId::new("clarabel", &id), |b| {
        b.iter(|| black_box(clarabel_solve(&cq)))
    });
    g.finish();
}

fn mpc_60_280(c: &mut Criterion) {
    bench_case(c, "mpc", 60, 280, 0.01);
    bench_case(c, "mpc", 60, 280, 0.05);
}

fn sweep(c: &mut Criterion) {
    for n in [24, 42, 90, 120] {
        bench_case(c, "sweep", n, n * 14 / 3, 0.01);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(20);
    targets = mpc_60_280, sweep
}
criterion_main!(benches);
