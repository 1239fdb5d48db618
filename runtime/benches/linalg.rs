//! The dense factorization and the explicit inverse factor of the QP kernel at the sizes of
//! the shipped MPCs (n = 60: C-Runner, n = 180: humanoid_3d's folded Hessian) and of the
//! kernel bench's smallest and largest cases (n = 24, 120): `cholesky`
//! alone and `cholesky_inverse` (the factor, then L^-1 and L^-T as the solver uses them; the
//! replaced kernels with the solver's former transposition of L^-1), the current and the
//! replaced kernels side by side, each as dispatched (AVX2+FMA copies where the CPU
//! has them) and with the baseline arithmetic (`_plain`):
//! `cargo bench -p mpc-runtime --features bench-kernels --bench linalg`.
#![allow(non_snake_case)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mpc_runtime::qp::kernels::{self, Kernel};

/// B B' + 0.5 I with B's entries sin(1 + 0.37 k): symmetric positive definite.
fn spd(n: usize) -> Vec<f64> {
    let B: Vec<f64> = (0..n * n).map(|k| (1.0 + 0.37 * k as f64).sin()).collect();
    let mut H = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            H[i * n + j] = (0..n).map(|k| B[i * n + k] * B[j * n + k]).sum::<f64>();
        }
        H[i * n + i] += 0.5;
    }
    H
}

fn factor(c: &mut Criterion) {
    let mut g = c.benchmark_group("linalg");
    for n in [24, 60, 120, 180] {
        // The solver's J has row stride W >= n (the capacity: n plus slack coordinates).
        let ld = n + 4;
        let H = spd(n);
        let (mut U, mut out, mut tmp) = (vec![0.0; n * n], vec![0.0; n * ld], vec![0.0; n]);
        let variants = [
            ("new", Kernel::Dispatched),
            ("previous", Kernel::PreviousDispatched),
            ("new_plain", Kernel::Plain),
            ("previous_plain", Kernel::PreviousPlain),
        ];
        for (name, kernel) in variants {
            g.bench_function(BenchmarkId::new(format!("cholesky_{name}"), n), |b| {
                b.iter(|| black_box(kernels::cholesky(black_box(&H), n, &mut U, kernel)))
            });
            // The inverse factor overwrites the factor: timed with it (the solver's use).
            g.bench_function(
                BenchmarkId::new(format!("cholesky_inverse_{name}"), n),
                |b| {
                    b.iter(|| {
                        assert!(kernels::cholesky(black_box(&H), n, &mut U, kernel));
                        kernels::invert_factor(&mut U, n, ld, &mut out, &mut tmp, kernel);
                        black_box(&out);
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(30);
    targets = factor
}
criterion_main!(benches);
