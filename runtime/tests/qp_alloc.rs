//! The fixed-size (and the run-time-size) solve path allocates nothing after construction.
#![allow(non_snake_case)]

use mpc_runtime::qp::{ArrayStorage, QpSolver, Settings, Status, VecStorage};

use crate::alloc_counter;
use alloc_counter::allocations;

const N: usize = 12;
const M: usize = 20;

/// Deterministic pseudo-random data for tick k (no rand: it could allocate).
fn fill(
    H: &mut [f64],
    f: &mut [f64],
    lb: &mut [f64],
    ub: &mut [f64],
    A: &mut [f64],
    l: &mut [f64],
    u: &mut [f64],
    k: usize,
) {
    let mut seed = 0x9E3779B97F4A7C15u64 ^ k as u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for i in 0..N {
        for j in 0..N {
            H[i * N + j] = if i == j {
                2.0 + 0.1 * next().abs()
            } else {
                0.0
            };
        }
        f[i] = 3.0 * next();
        lb[i] = -1.0;
        ub[i] = 1.0;
    }
    for i in 0..N - 1 {
        let v = 0.3 * next();
        H[i * N + i + 1] = v;
        H[(i + 1) * N + i] = v;
    }
    for r in 0..M {
        for j in 0..N {
            A[r * N + j] = next();
        }
        l[r] = -1.0 + 0.1 * next();
        u[r] = if r % 5 == 0 { l[r] } else { 1.0 + 0.1 * next() };
    }
}

fn count_during(f: impl FnOnce()) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

#[test]
fn solves_do_not_allocate() {
    // The counter sees this thread's allocations.
    assert_eq!(count_during(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
    let mut fixed = QpSolver::new(ArrayStorage::<N, M>::new(), Settings::default()).unwrap();
    let mut dynamic = QpSolver::new(VecStorage::new(N, M), Settings::default()).unwrap();
    let mut solved = 0usize;
    let mut objective_sum = 0.0;
    let allocations = count_during(|| {
        for k in 0..300 {
            for s in 0..2 {
                let (st, obj) = if s == 0 {
                    let d = fixed.data_mut();
                    fill(d.H, d.f, d.lb, d.ub, d.A, d.l, d.u, k);
                    (
                        if k % 2 == 0 {
                            fixed.solve()
                        } else {
                            fixed.solve_warm()
                        },
                        fixed.objective(),
                    )
                } else {
                    let d = dynamic.data_mut();
                    fill(d.H, d.f, d.lb, d.ub, d.A, d.l, d.u, k);
                    (
                        if k % 2 == 0 {
                            dynamic.solve()
                        } else {
                            dynamic.solve_warm()
                        },
                        dynamic.objective(),
                    )
                };
                if st == Status::Solved {
                    solved += 1;
                    objective_sum += obj;
                }
            }
        }
    });
    assert_eq!(allocations, 0, "the solve path allocated");
    // Both storages solved the same problems identically.
    assert_eq!(fixed.x(), dynamic.x());
    assert!(solved > 300, "only {solved} solved");
    assert!(objective_sum.is_finite());
}

#[test]
fn soft_solves_do_not_allocate() {
    const W: usize = N + M;
    let mut fixed =
        Box::new(QpSolver::new(ArrayStorage::<N, M, W>::new(), Settings::default()).unwrap());
    let mut dynamic =
        QpSolver::new(VecStorage::with_capacity(N, M, W), Settings::default()).unwrap();
    let mut solved = 0usize;
    let mut slack_min = f64::INFINITY;
    let allocations = count_during(|| {
        for k in 0..200 {
            for s in 0..2 {
                let warm = k % 2 == 1;
                let d = if s == 0 {
                    fixed.data_mut()
                } else {
                    dynamic.data_mut()
                };
                fill(d.H, d.f, d.lb, d.ub, d.A, d.l, d.u, k);
                // Every third row soft; row 1 contradicts row 0 (violated at any x).
                for (i, r) in d.rho.iter_mut().enumerate() {
                    *r = if i % 3 == 1 {
                        0.5 + i as f64
                    } else {
                        f64::INFINITY
                    };
                }
                let (a0, rest) = d.A.split_at_mut(N);
                rest[..N].copy_from_slice(a0);
                d.l[1] = d.u[0] + 1.0;
                d.u[1] = f64::INFINITY;
                let st = match (s, warm) {
                    (0, false) => fixed.solve(),
                    (0, true) => fixed.solve_warm(),
                    (_, false) => dynamic.solve(),
                    (_, true) => dynamic.solve_warm(),
                };
                if st == Status::Solved {
                    solved += 1;
                    let sl = if s == 0 {
                        fixed.slacks()[1]
                    } else {
                        dynamic.slacks()[1]
                    };
                    slack_min = slack_min.min(-sl);
                }
            }
        }
    });
    assert_eq!(allocations, 0, "the soft solve path allocated");
    assert_eq!(fixed.x(), dynamic.x());
    assert_eq!(fixed.slacks(), dynamic.slacks());
    assert!(solved > 200, "only {solved} solved");
    // a_0'x <= u_0 (hard) and a_0'x - s_1 >= u_0 + 1 (soft) force s_1 <= -1.
    assert!(slack_min >= 1.0 - 1e-9, "slack {slack_min}");
}
