//! Row products given by the caller (`QpSolver::solve_warm_with_rows`): exact products
//! (summed in another order) solve as the kernel's own, they are what the warm start's
//! violation check uses, and the iteration still prices from A.
#![allow(non_snake_case)]
use crate::qp_common;

use std::cell::Cell;

use mpc_runtime::qp::{QpSolver, RowProducts, Settings, Status, VecStorage};
use qp_common::*;

/// A x column by column (another summation order than the kernel's row pass), counting calls.
struct Columns<'a> {
    p: &'a Problem,
    calls: Cell<usize>,
}

impl RowProducts for Columns<'_> {
    fn row_products(&self, x: &[f64], out: &mut [f64]) {
        self.calls.set(self.calls.get() + 1);
        let (n, m) = (self.p.n, self.p.m);
        assert_eq!((x.len(), out.len()), (n, m));
        out.fill(0.0);
        for j in (0..n).rev() {
            for (i, o) in out.iter_mut().enumerate() {
                *o += self.p.A[i * n + j] * x[j];
            }
        }
    }
}

/// Claims every row sits inside its sides (a wrong operator).
struct Inside<'a>(&'a Problem);

impl RowProducts for Inside<'_> {
    fn row_products(&self, _x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = 0.0f64.clamp(self.0.l[i], self.0.u[i]);
        }
    }
}

fn max_row_violation(p: &Problem, x: &[f64]) -> f64 {
    (0..p.m)
        .map(|i| {
            let v = p.row_value(i, x);
            (p.l[i] - v).max(v - p.u[i]).max(0.0)
        })
        .fold(0.0, f64::max)
}

/// p with f moved by up to `eps` per entry.
fn shifted(rng: &mut Rng, p: &Problem, eps: f64) -> Problem {
    let mut q = p.clone();
    for f in &mut q.f {
        *f += eps * uniform(rng, -1.0, 1.0);
    }
    q
}

fn reload(k: &mut QpSolver<VecStorage>, p: &Problem) {
    k.load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u).unwrap();
}

#[test]
fn given_row_products_decide_the_warm_check() {
    let mut rng = rng(43);
    let (n, m) = (17, 30);
    let (mut compared, mut believed, mut calls) = (0, 0, 0);
    for rep in 0..40 {
        let p0 = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                ..Shape::default()
            },
        );
        let mut plain = kernel(&p0, Settings::default());
        let mut given = kernel(&p0, Settings::default());
        let mut lied = kernel(&p0, Settings::default());
        if plain.solve() != Status::Solved {
            continue;
        }
        given.solve();
        lied.solve();
        // The next problem: f moved (small or large), or (every third) one row that is
        // slack at the solution tightened past it, which leaves the warm set's x and
        // multipliers as they were and only the violation check can see.
        let mut p = shifted(&mut rng, &p0, if rep % 2 == 0 { 1e-3 } else { 0.5 });
        if rep % 3 == 0 {
            p = p0.clone();
            let x = plain.x().to_vec();
            let slack = (0..m).find(|&i| {
                let v = p.row_value(i, &x);
                p.u[i].abs() < 1e20 && p.u[i] - v > 0.2 && v - p.l[i] > 0.2
            });
            if let Some(i) = slack {
                p.u[i] = p.row_value(i, &x) - 0.1;
            }
        }
        for k in [&mut plain, &mut given, &mut lied] {
            reload(k, &p);
        }

        // Exact products: the same warm solve (status, iterations, x to rounding).
        let st = plain.solve_warm();
        let cols = Columns {
            p: &p,
            calls: Cell::new(0),
        };
        assert_eq!(given.solve_warm_with_rows(&cols), st, "rep {rep}");
        calls += cols.calls.get();
        assert_eq!(given.iterations(), plain.iterations(), "rep {rep}");
        for (a, b) in given.x().iter().zip(plain.x()) {
            assert!(
                (a - b).abs() <= 1e-10 * (1.0 + b.abs()),
                "rep {rep}: {a} vs {b}"
            );
        }
        if st != Status::Solved {
            continue;
        }
        compared += 1;
        assert!(max_row_violation(&p, given.x()) <= 1e-9);

        // Products that hide every violated row: where the warm set needed iterations
        // because a row was violated, the kernel now accepts the warm x, which violates it.
        lied.solve_warm_with_rows(&Inside(&p));
        if plain.iterations() > 0 && lied.iterations() == 0 {
            let viol = max_row_violation(&p, lied.x());
            if viol > 1e-6 {
                believed += 1;
            }
        }
        // The next solve without them is correct again.
        assert_eq!(lied.solve_warm(), st);
        assert!(max_row_violation(&p, lied.x()) <= 1e-9);
    }
    assert!(compared >= 30, "{compared} solved instances compared");
    assert!(
        calls >= compared / 2,
        "the given products were used {calls} times"
    );
    assert!(
        believed >= 3,
        "{believed} warm checks decided by the wrong products"
    );
}

/// The odd rows of A left to the source ([`RowProducts::unwritten_rows`]), written from p on
/// demand; products column by column as [`Columns`].
struct OddRows<'a> {
    cols: Columns<'a>,
    on_demand: bool,
}

impl RowProducts for OddRows<'_> {
    fn row_products(&self, x: &[f64], out: &mut [f64]) {
        self.cols.row_products(x, out);
    }
    fn unwritten_rows(&self) -> bool {
        self.on_demand
    }
    fn write_row(&self, i: usize, row: &mut [f64]) {
        if self.on_demand && i % 2 == 1 {
            let n = self.cols.p.n;
            row.copy_from_slice(&self.cols.p.A[i * n..][..row.len()]);
        }
    }
}

/// Loads p with the caller's squared row lengths, every row soft (rho 100) with `soft`; with
/// `poison`, the odd rows of A are NaN (what a solve must never read before the source
/// writes them).
fn load_with_squares(k: &mut QpSolver<VecStorage>, p: &Problem, soft: bool, poison: bool) {
    reload(k, p);
    let n = p.n;
    let (d, sq) = k.data_and_row_squares_mut();
    if soft {
        d.rho.fill(100.0);
    }
    for (i, s) in sq.iter_mut().enumerate() {
        *s = p.A[i * n..][..n].iter().map(|v| v * v).sum();
        if poison && i % 2 == 1 {
            d.A[i * n..][..n].fill(f64::NAN);
        }
    }
}

#[test]
fn unwritten_rows_are_written_before_they_are_read() {
    let mut rng = rng(47);
    let (n, m) = (17, 30);
    let (mut accepted_unwritten, mut iterated) = (0, 0);
    for rep in 0..40 {
        let p0 = random_problem(
            &mut rng,
            n,
            m,
            Shape {
                bounds: true,
                ..Shape::default()
            },
        );
        // Every fourth instance with soft rows, whose larger warm sets are folded.
        let soft = rep % 4 == 3;
        let mut full = kernel(&p0, Settings::default());
        let mut given = kernel(&p0, Settings::default());
        load_with_squares(&mut full, &p0, soft, false);
        load_with_squares(&mut given, &p0, soft, false);
        if full.solve() != Status::Solved {
            continue;
        }
        given.solve();
        let p = shifted(&mut rng, &p0, if rep % 2 == 0 { 1e-3 } else { 0.5 });
        load_with_squares(&mut full, &p, soft, false);
        load_with_squares(&mut given, &p, soft, true);
        let stored = OddRows {
            cols: Columns {
                p: &p,
                calls: Cell::new(0),
            },
            on_demand: false,
        };
        let on_demand = OddRows {
            cols: Columns {
                p: &p,
                calls: Cell::new(0),
            },
            on_demand: true,
        };
        // The same solve, bit for bit: the rows read are the same numbers.
        let st = full.solve_warm_with_rows(&stored);
        assert_eq!(given.solve_warm_with_rows(&on_demand), st, "rep {rep}");
        assert_eq!(given.iterations(), full.iterations(), "rep {rep}");
        assert_eq!(given.objective().to_bits(), full.objective().to_bits());
        let bits = |k: &QpSolver<VecStorage>| k.x().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&given), bits(&full), "rep {rep}");
        let complete = !given.data().A.iter().any(|v| v.is_nan());
        if given.iterations() > 0 {
            // The iteration prices every row: all were written.
            assert!(complete, "rep {rep}");
            iterated += 1;
        } else if !complete {
            accepted_unwritten += 1;
        }
        // The rest on request: then A is p's.
        given.write_unwritten_rows(&on_demand);
        let a_bits = |a: &[f64]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(a_bits(given.data().A), a_bits(&p.A), "rep {rep}");
    }
    assert!(
        accepted_unwritten >= 5 && iterated >= 5,
        "{accepted_unwritten} accepted warm starts left rows unwritten, {iterated} iterated"
    );
}
