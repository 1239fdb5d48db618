//! The choice of the entering constraint is measured in the H^-1 metric, so a change of
//! variables x = D y (D diagonal > 0) leaves the sequence of working sets unchanged: the same
//! iterations and y = D^-1 x. A Euclidean choice would depend on the units of x.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Settings, Status};
use qp_common::*;

fn rescaled(p: &Problem, D: &[f64]) -> Problem {
    let n = p.n;
    let mut q = p.clone();
    for i in 0..n {
        for j in 0..n {
            q.H[i * n + j] = D[i] * p.H[i * n + j] * D[j];
        }
        q.f[i] = D[i] * p.f[i];
        q.lb[i] = p.lb[i] / D[i];
        q.ub[i] = p.ub[i] / D[i];
    }
    for r in 0..p.m {
        for j in 0..n {
            q.A[r * n + j] = p.A[r * n + j] * D[j];
        }
    }
    q
}

#[test]
fn a_change_of_units_keeps_the_iterations() {
    let mut rng = rng(21);
    let (mut same, mut count) = (0usize, 0usize);
    for rep in 0..16 {
        let n = 10 + 2 * (rep % 8);
        let shape = Shape {
            bounds: true,
            equalities: rep % 3,
            ..Shape::default()
        };
        let p = random_problem(&mut rng, n, 4 * n, shape);
        let D: Vec<f64> = (0..n)
            .map(|_| 10f64.powf(uniform(&mut rng, -1.5, 1.5)))
            .collect();
        let q = rescaled(&p, &D);
        let mut a = kernel(&p, Settings::default());
        let mut b = kernel(&q, Settings::default());
        let (sa, sb) = (a.solve(), b.solve());
        assert_eq!(sa, sb, "rep {rep}");
        if sa != Status::Solved {
            continue;
        }
        for ((x, y), d) in a.x().iter().zip(b.x()).zip(&D) {
            assert!(
                (x - d * y).abs() <= 1e-7 * (1.0 + x.abs()),
                "rep {rep}: {x} vs {}",
                d * y
            );
        }
        eprintln!(
            "rep {rep}: iterations {} vs {}",
            a.iterations(),
            b.iterations()
        );
        same += usize::from(a.iterations() == b.iterations());
        count += 1;
    }
    // Rounding can break a near tie between two candidates now and then.
    assert!(
        count >= 12 && 10 * same >= 9 * count,
        "{same} of {count} the same"
    );
}
