//! The QP kernel (cold and warm) against clarabel on MPC-shaped condensed problems:
//! H = Gamma' W Gamma + R with Gamma block lower triangular, rows from prediction blocks.
#![allow(non_snake_case)]

use std::hint::black_box;
use std::time::Duration;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mpc_runtime::qp::Constraint;

#[path = "common/mpc.rs"]
mod mpc;
use mpc::{Case, Mpc, case};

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
    let Case {
        p: p1,
        mut cold,
        warm: mut warm_solver,
        set: warm,
    } = case(n, m, shift);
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
