//! The objective of a solve that ends with an accepted deferred warm start comes from the
//! deferred solve (|L'x|^2, no pass over H): it equals 1/2 x'Hx + f'x of the returned x.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Settings, Status};
use qp_common::*;

#[test]
fn accepted_warm_starts_report_the_objective_of_their_x() {
    let mut rng = rng(44);
    let (mut accepted, mut iterated) = (0, 0);
    for rep in 0..60 {
        let (n, m) = if rep % 2 == 0 { (17, 30) } else { (40, 90) };
        let p0 = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                ..Shape::default()
            },
        );
        let mut k = kernel(&p0, Settings::default());
        if k.solve() != Status::Solved {
            continue;
        }
        // A small move of f keeps the working set (accepted warm start), a large one not.
        let eps = if rep % 3 == 0 { 0.3 } else { 1e-4 };
        let mut p = p0.clone();
        for f in &mut p.f {
            *f += eps * uniform(&mut rng, -1.0, 1.0);
        }
        k.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
        if k.solve_warm() != Status::Solved {
            continue;
        }
        let x = k.x();
        let want = p.objective(x);
        let scale: f64 = 1.0
            + (0..n)
                .map(|i| (x[i] * p.f[i]).abs() + (x[i] * p.hx(x)[i]).abs())
                .sum::<f64>();
        assert!(
            (k.objective() - want).abs() <= 1e-12 * scale,
            "rep {rep}: {} vs {want}",
            k.objective()
        );
        if k.iterations() == 0 {
            accepted += 1;
        } else {
            iterated += 1;
        }
    }
    assert!(
        accepted >= 20 && iterated >= 5,
        "{accepted} accepted, {iterated} iterated"
    );
}
