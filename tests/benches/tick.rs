//! One control tick of every committed generated solver (parameters in, condensing, solve)
//! beside the sparse reference formulation built and solved with clarabel
//! (docs/formulation.md), on the same random instances.
//!
//! Instances: `SEQUENCES` random instances of `mpc_spec::random::seeded_params` (fixed seed),
//! each followed by `TICKS` control ticks of `next_tick`. The measured set is ticks 1..=TICKS
//! of every sequence, the same for all three measurements:
//! - `warm`: the tick as on the robot, warm-started from the previous tick's working set;
//! - `warm_same`: the same instance solved a second time, warm from its own solution: the
//!   tick's cost without active-set changes;
//! - `cold`: the same tick after `reset_warm_start`;
//! - `reference`: `mpc_spec::reference::solve` (build + clarabel) on the same instance;
//! - `clarabel_qp`: clarabel alone (setup and solve, default settings, no polish) on the dense
//!   condensed QP of the same instance (`mpc_spec::condensed::CondensedQp`, slacks as
//!   variables), built before the clock starts: the QP-solver comparison of the kernel issue,
//!   against the `cold` tick (condensing included).
//!
//! "Parameters in" is the copy of the solver's fixed `Params` struct, as a runtime fills it;
//! the allocating adapter `load_params` (dynamic `TickParams` to fixed arrays) is measured
//! apart as `load_params`. Before criterion runs, a pass over the set prints the statuses,
//! the kernel iterations and the largest plan difference to the reference.

use std::hint::black_box;
use std::time::{Duration, Instant};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use criterion::Criterion;
use mpc_codegen::equivalence::load_params;
use mpc_runtime::mpc::MpcStatus;
use mpc_spec::Spec;
use mpc_spec::condensed::CondensedQp;
use mpc_tests::tick_sequences::{Generated, Sequence, TICKS, sequences};

/// Statuses, iterations and agreement with the reference over the measured set.
fn summary<S: Generated>(
    name: &str,
    spec: &Spec,
    solver: &mut S,
    seqs: &[Sequence<S::Params>],
    qps: &[Vec<ClarabelQp>],
) {
    let (mut warm_iters, mut cold_iters, mut count, mut solved) = (0, 0, 0, 0);
    let (mut plan_diff, mut above, mut below): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let (mut qp_solved, mut qp_diff) = (0, 0.0f64);
    for (seq, seq_qps) in seqs.iter().zip(qps) {
        solver.reset_warm_start();
        solver.fixed_params().clone_from(&seq.fixed[0]);
        solver.solve();
        for ((params, fixed), qp) in seq.ticks.iter().zip(&seq.fixed).zip(seq_qps).skip(1) {
            solver.fixed_params().clone_from(fixed);
            let warm = solver.solve();
            warm_iters += warm.iterations;
            let warm_plan = solver.plan().to_vec();
            let warm_objective = solver.objective();
            // The cold solve, then the warm state back for the next tick of the sequence.
            solver.reset_warm_start();
            let cold = solver.solve();
            cold_iters += cold.iterations;
            solver.fixed_params().clone_from(fixed);
            solver.solve();
            let reference = mpc_spec::reference::solve(spec, params);
            let qp_objective = clarabel_solve(qp);
            if qp_objective.is_finite() {
                qp_solved += 1;
                qp_diff = qp_diff
                    .max((qp_objective - warm_objective).abs() / warm_objective.abs().max(1.0));
            }
            count += 1;
            if warm.status == MpcStatus::Solved
                && cold.status == MpcStatus::Solved
                && reference.status.is_solved()
            {
                solved += 1;
                let scale = 1.0 + reference.plan.amax();
                for (a, b) in warm_plan.iter().zip(reference.plan.iter()) {
                    plan_diff = plan_diff.max((a - b).abs() / scale);
                }
                let diff =
                    (warm_objective - reference.objective) / reference.objective.abs().max(1.0);
                above = above.max(diff);
                below = below.max(-diff);
            } else {
                eprintln!(
                    "{name}: warm {:?}, cold {:?}, reference {}",
                    warm.status,
                    cold.status,
                    reference.status.name()
                );
            }
        }
    }
    let d = solver.dims();
    eprintln!(
        "{name}: {} variables, {} rows; {count} ticks, {solved} solved by all three; mean kernel \
         iterations warm {:.1}, cold {:.1}; warm objective above the reference's by at most \
         {above:.1e}, below by at most {below:.1e} (relative), max plan difference {plan_diff:.1e} (relative to \
         1 + |plan|; the cost is flat along some plan directions); clarabel alone on the \
         condensed QP solved {qp_solved}, its objective within {qp_diff:.1e} (relative) of the \
         warm tick's",
        d.variables,
        d.rows,
        warm_iters as f64 / count as f64,
        cold_iters as f64 / count as f64,
    );
}

/// clarabel's data of one condensed QP: P upper triangular, every finite side of a row or a
/// bound as a row of `A x <= b` (all in the nonnegative cone), and the objective's constant.
#[allow(non_snake_case)]
struct ClarabelQp {
    P: CscMatrix<f64>,
    q: Vec<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    c: f64,
}

#[allow(non_snake_case)]
fn clarabel_qp(qp: &CondensedQp) -> ClarabelQp {
    let nx = qp.H.nrows();
    let upper: Vec<Vec<f64>> = (0..nx)
        .map(|i| {
            (0..nx)
                .map(|j| if j >= i { qp.H[(i, j)] } else { 0.0 })
                .collect()
        })
        .collect();
    let (mut rows, mut b): (Vec<Vec<f64>>, Vec<f64>) = (vec![], vec![]);
    let mut side = |a: Vec<f64>, lo: f64, hi: f64| {
        if hi.is_finite() {
            rows.push(a.clone());
            b.push(hi);
        }
        if lo.is_finite() {
            rows.push(a.iter().map(|v| -v).collect());
            b.push(-lo);
        }
    };
    for r in 0..qp.A.nrows() {
        side(qp.A.row(r).iter().copied().collect(), qp.l[r], qp.u[r]);
    }
    for j in 0..nx {
        let mut e = vec![0.0; nx];
        e[j] = 1.0;
        side(e, qp.lb[j], qp.ub[j]);
    }
    ClarabelQp {
        P: CscMatrix::from(upper.iter().map(|r| r.iter())),
        q: qp.f.iter().copied().collect(),
        A: CscMatrix::from(rows.iter().map(|r| r.iter())),
        cones: vec![SupportedConeT::NonnegativeConeT(b.len())],
        b,
        c: qp.c,
    }
}

/// clarabel's setup and solve with its default settings: the full objective (constant
/// included) if it solved, else NaN.
fn clarabel_solve(c: &ClarabelQp) -> f64 {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("default settings");
    match DefaultSolver::new(&c.P, &c.q, &c.A, &c.b, &c.cones, settings) {
        Ok(mut s) => {
            s.solve();
            match s.solution.status {
                SolverStatus::Solved => s.solution.obj_val + c.c,
                _ => f64::NAN,
            }
        }
        Err(_) => f64::NAN,
    }
}

/// Runs the next `iters` ticks of the measured set in turn (`cursor` keeps the place) and sums
/// the time from the instant `prepare` returns to the end of the tick (parameters copied in,
/// solved): `prepare` does the untimed set-up of tick `t` of `seq` and may start the clock
/// earlier by returning an earlier instant.
fn timed_ticks<S: Generated>(
    solver: &mut S,
    seqs: &[Sequence<S::Params>],
    measured: &[(usize, usize)],
    cursor: &mut usize,
    iters: u64,
    prepare: impl Fn(&mut S, &Sequence<S::Params>, usize) -> Instant,
) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        let (s, t) = measured[*cursor % measured.len()];
        *cursor += 1;
        let seq = &seqs[s];
        let start = prepare(solver, seq, t);
        solver.fixed_params().clone_from(&seq.fixed[t]);
        black_box(solver.solve());
        total += start.elapsed();
    }
    total
}

fn bench_spec<S: Generated>(c: &mut Criterion, file: &str, summarize: bool) {
    let path = format!("{}/../specs/{file}.json", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("shipped spec is valid");
    let mut solver = S::boxed();
    let seqs = sequences(&spec, solver.as_mut());
    let qps: Vec<Vec<ClarabelQp>> = seqs
        .iter()
        .map(|seq| {
            seq.ticks
                .iter()
                .map(|p| clarabel_qp(&CondensedQp::build(&spec, p).expect("valid instance")))
                .collect()
        })
        .collect();
    if summarize {
        summary(file, &spec, solver.as_mut(), &seqs, &qps);
    }
    let measured: Vec<(usize, usize)> = (0..seqs.len())
        .flat_map(|s| (1..=TICKS).map(move |t| (s, t)))
        .collect();

    let mut group = c.benchmark_group(format!("tick/{file}"));
    group.sample_size(30);
    group.measurement_time(Duration::from_secs(4));

    let mut cursor = 0;
    group.bench_function("warm", |b| {
        b.iter_custom(|iters| {
            timed_ticks(
                solver.as_mut(),
                &seqs,
                &measured,
                &mut cursor,
                iters,
                |solver, seq, t| {
                    if t == 1 {
                        // A new sequence: its first instance sets the working set.
                        solver.reset_warm_start();
                        solver.fixed_params().clone_from(&seq.fixed[0]);
                        solver.solve();
                    }
                    Instant::now()
                },
            )
        })
    });
    // The same instance again, warm from its own solution: the tick's fixed cost.
    let mut cursor = 0;
    group.bench_function("warm_same", |b| {
        b.iter_custom(|iters| {
            timed_ticks(
                solver.as_mut(),
                &seqs,
                &measured,
                &mut cursor,
                iters,
                |solver, seq, t| {
                    solver.fixed_params().clone_from(&seq.fixed[t]);
                    solver.solve();
                    Instant::now()
                },
            )
        })
    });
    let mut cursor = 0;
    group.bench_function("cold", |b| {
        b.iter_custom(|iters| {
            timed_ticks(
                solver.as_mut(),
                &seqs,
                &measured,
                &mut cursor,
                iters,
                |solver, _, _| {
                    let start = Instant::now();
                    solver.reset_warm_start();
                    start
                },
            )
        })
    });

    let mut cursor = 0;
    group.bench_function("load_params", |b| {
        b.iter(|| {
            let (s, t) = measured[cursor % measured.len()];
            cursor += 1;
            black_box(load_params(solver.as_mut(), &seqs[s].ticks[t]))
        })
    });

    let mut cursor = 0;
    group.sample_size(10);
    group.bench_function("reference", |b| {
        b.iter(|| {
            let (s, t) = measured[cursor % measured.len()];
            cursor += 1;
            black_box(mpc_spec::reference::solve(&spec, &seqs[s].ticks[t]))
        })
    });
    let mut cursor = 0;
    group.bench_function("clarabel_qp", |b| {
        b.iter(|| {
            let (s, t) = measured[cursor % measured.len()];
            cursor += 1;
            black_box(clarabel_solve(&qps[s][t]))
        })
    });
    group.finish();
}

fn main() {
    // `cargo bench` passes --bench; without it (`cargo test --benches`) criterion runs every
    // benchmark once, and the summary pass is skipped.
    let summarize = std::env::args().any(|a| a == "--bench");
    // The solvers hold their dense QP workspace inline (megabytes): build them on a thread
    // with a large stack, then keep them on the heap.
    std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(move || {
            let mut c = Criterion::default().configure_from_args();
            bench_spec::<mpc_generated::c_runner_sea::Solver>(&mut c, "c_runner_sea", summarize);
            bench_spec::<mpc_generated::c_runner_vea::Solver>(&mut c, "c_runner_vea", summarize);
            bench_spec::<mpc_generated::humanoid_3d::Solver>(&mut c, "humanoid_3d", summarize);
            c.final_summary();
        })
        .expect("thread")
        .join()
        .expect("benchmarks");
}
