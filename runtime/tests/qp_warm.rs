//! Warm starts: after a small perturbation of H, f and the bounds, the warm-started solve
//! from the previous working set reaches the cold solution in fewer iterations; bad warm
//! sets degrade to a correct solve.
#![allow(non_snake_case)]
use crate::qp_common;

use mpc_runtime::qp::{Active, Constraint, Settings, Side, Status};
use qp_common::*;

fn perturb(rng: &mut Rng, p: &Problem, eps: f64) -> Problem {
    let mut q = p.clone();
    let n = p.n;
    let B: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    for i in 0..n {
        for j in 0..n {
            q.H[i * n + j] += eps * B[i] * B[j];
        }
        q.f[i] += eps * uniform(rng, -1.0, 1.0);
        if q.lb[i].is_finite() {
            q.lb[i] += eps * uniform(rng, -1.0, 1.0);
        }
        if q.ub[i].is_finite() {
            q.ub[i] = (q.ub[i] + eps * uniform(rng, -1.0, 1.0)).max(q.lb[i]);
        }
    }
    for i in 0..p.m {
        let d = eps * uniform(rng, -1.0, 1.0);
        if p.l[i] == p.u[i] {
            q.l[i] += d;
            q.u[i] += d;
        } else if q.u[i].abs() < 1e20 {
            q.u[i] = (q.u[i] + d).max(q.l[i]);
        }
    }
    q
}

#[test]
fn warm_start_matches_cold_with_fewer_iterations() {
    let mut rng = rng(11);
    let (mut warm_total, mut cold_total, mut count) = (0usize, 0usize, 0usize);
    for &(n, m, reps) in &[
        (10usize, 30usize, 10usize),
        (20, 60, 8),
        (40, 150, 5),
        (60, 280, 3),
    ] {
        for rep in 0..reps {
            let shape = Shape {
                bounds: true,
                equalities: if rep % 2 == 0 { 2 } else { 0 },
                ..Shape::default()
            };
            let p0 = random_problem(&mut rng, n, m, shape);
            let mut solver = kernel(&p0, Settings::default());
            assert_eq!(solver.solve(), Status::Solved);
            let mut p = p0;
            for tick in 0..5 {
                p = perturb(&mut rng, &p, 1e-2);
                solver
                    .load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u)
                    .unwrap();
                let st = solver.solve_warm();
                let mut cold = kernel(&p, Settings::default());
                let st_cold = cold.solve();
                assert_eq!(st, st_cold, "n={n} rep={rep} tick={tick}");
                if st != Status::Solved {
                    continue;
                }
                for (a, b) in solver.x().iter().zip(cold.x()) {
                    assert!(
                        (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
                        "n={n} tick={tick}: {a} vs {b}"
                    );
                }
                let kkt = kkt_residual(&p, solver.x(), solver.row_duals(), solver.bound_duals());
                assert!(kkt < 1e-9, "KKT {kkt:e}");
                warm_total += solver.iterations();
                cold_total += cold.iterations();
                count += 1;
            }
        }
    }
    let (w, c) = (
        warm_total as f64 / count as f64,
        cold_total as f64 / count as f64,
    );
    eprintln!("average iterations over {count} perturbed solves: warm {w:.2}, cold {c:.2}");
    assert!(count > 80);
    assert!(w < c, "warm {w} should be below cold {c}");
}

#[test]
fn bad_warm_sets_degrade_to_the_cold_solution() {
    let mut rng = rng(12);
    for rep in 0..20 {
        let n = 6 + rep % 7;
        let p = random_problem(
            &mut rng,
            n,
            3 * n,
            Shape {
                bounds: true,
                equalities: 1,
                duplicates: 2,
                ..Shape::default()
            },
        );
        let mut cold = kernel(&p, Settings::default());
        assert_eq!(cold.solve(), Status::Solved);
        let mut s = kernel(&p, Settings::default());
        // Out of range, duplicated, infinite sides, dependent rows, more than n members.
        let mut set = vec![
            Active {
                constraint: Constraint::Row(p.m + 5),
                side: Side::Lower,
            },
            Active {
                constraint: Constraint::Bound(n + 1),
                side: Side::Upper,
            },
        ];
        for i in 0..p.m {
            set.push(Active {
                constraint: Constraint::Row(i),
                side: if i % 2 == 0 { Side::Lower } else { Side::Upper },
            });
            set.push(Active {
                constraint: Constraint::Row(i),
                side: Side::Upper,
            });
        }
        for i in 0..n {
            set.push(Active {
                constraint: Constraint::Bound(i),
                side: Side::Lower,
            });
        }
        let kept = s.set_working_set(&set);
        assert!(kept <= n);
        assert_eq!(s.solve_warm(), Status::Solved, "rep {rep}");
        for (a, b) in s.x().iter().zip(cold.x()) {
            assert!(
                (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
                "rep {rep}: {a} vs {b}"
            );
        }
        // The optimal working set as warm start needs no further working-set change.
        let opt: Vec<Active> = cold.working_set().collect();
        s.set_working_set(&opt);
        assert_eq!(s.solve_warm(), Status::Solved);
        assert_eq!(
            s.iterations(),
            0,
            "rep {rep}: the optimal set is already optimal"
        );
        assert!((s.objective() - cold.objective()).abs() <= 1e-10 * (1.0 + cold.objective().abs()));
    }
}

#[test]
fn an_unrelated_warm_set_costs_at_most_a_cold_start_plus_a_budget() {
    let mut rng = rng(13);
    let (mut restarts, mut within, mut count) = (0usize, 0usize, 0usize);
    for rep in 0..12 {
        let (n, m) = if rep % 2 == 0 { (30, 120) } else { (50, 220) };
        // The optimum of an independent problem of the same size as the warm set.
        let (other, _) = degenerate_problem(&mut rng, n, m, n - 2);
        let mut donor = kernel(&other, Settings::default());
        assert_eq!(donor.solve(), Status::Solved);
        let set: Vec<Active> = donor.working_set().collect();
        let (p, _) = degenerate_problem(&mut rng, n, m, n - 2);
        let mut s = kernel(&p, Settings::default());
        assert_eq!(s.solve(), Status::Solved);
        let cold = s.iterations();
        assert_eq!(s.cold_iterations(), Some(cold));
        let x_cold = s.x().to_vec();
        s.set_working_set(&set);
        assert_eq!(s.solve_warm(), Status::Solved, "rep {rep}");
        for (a, b) in s.x().iter().zip(&x_cold) {
            assert!(
                (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
                "rep {rep}: {a} vs {b}"
            );
        }
        let kkt = kkt_residual(&p, s.x(), s.row_duals(), s.bound_duals());
        assert!(kkt < 1e-9, "rep {rep}: KKT {kkt:e}");
        let warm = s.iterations();
        eprintln!(
            "rep {rep}: warm set {} members, iterations warm {warm} (restarted {}) cold {cold}",
            set.len(),
            s.warm_restarted()
        );
        // The repair is capped at 1.5 times the cold estimate plus 10, then a cold restart.
        assert!(
            warm <= cold + cold * 3 / 2 + 10,
            "rep {rep}: warm {warm}, cold {cold}"
        );
        restarts += usize::from(s.warm_restarted());
        within += usize::from(warm <= cold + 10);
        count += 1;
    }
    eprintln!("{within} of {count} unrelated warm starts within cold + 10, {restarts} restarted");
    assert!(2 * within >= count, "{within} of {count}");
}

/// A problem whose optimum x* has `active` random rows active with multipliers away from
/// zero (independent normals: a warm set close to n members), an equality row through x*,
/// some active bounds, inactive rows, and at the end a copy of row 0 (a dependent member when
/// both are in a warm set).
fn many_active(rng: &mut Rng, n: usize, m: usize, active: usize) -> Problem {
    many_active_on(rng, n, m, active, false)
}

/// [`many_active`], with `prefix` the rows supported on prefixes (zeros after), as the block
/// lower triangular rows of a condensed MPC: active row k on its first 3 + 3k/2 entries (so
/// that no s coordinates carry more than s active constraints with the bounds), the others
/// on 3 (1 + (5 k mod (n / 3))), many of each support (at most n).
fn many_active_on(rng: &mut Rng, n: usize, m: usize, active: usize, prefix: bool) -> Problem {
    let xs: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
    let mut p = Problem::free(n, random_spd(rng, n));
    // Stationarity: Hx* + f + A'y + z = 0.
    let mut g = p.hx(&xs);
    for k in 0..m {
        let mut a: Vec<f64> = (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect();
        if prefix {
            let s = if k < active {
                3 + 3 * k / 2
            } else {
                3 * (1 + (5 * k) % (n / 3).max(1))
            };
            a[s.min(n)..].fill(0.0);
        }
        let v: f64 = a.iter().zip(&xs).map(|(a, b)| a * b).sum();
        if k == active {
            p.push_row(&a, v, v);
        } else if k < active {
            let y = uniform(rng, 0.5, 2.0);
            if k % 2 == 0 {
                p.push_row(&a, v - uniform(rng, 0.1, 1.0), v);
                g.iter_mut().zip(&a).for_each(|(gc, ac)| *gc += ac * y);
            } else {
                p.push_row(&a, v, f64::INFINITY);
                g.iter_mut().zip(&a).for_each(|(gc, ac)| *gc -= ac * y);
            }
        } else {
            p.push_row(&a, v - uniform(rng, 0.1, 1.0), v + uniform(rng, 0.1, 1.0));
        }
    }
    for i in 0..n {
        if i % 5 == 1 {
            p.ub[i] = xs[i];
            g[i] += uniform(rng, 0.5, 2.0);
        } else {
            p.lb[i] = xs[i] - uniform(rng, 0.1, 1.0);
        }
    }
    p.f = g.iter().map(|v| -v).collect();
    let (a, l, u) = (p.row(0), p.l[0], p.u[0]);
    p.push_row(&a, l, u);
    p
}

/// Warm sets of nearly n members (rows, bounds, an equality, a dependent copy of a member)
/// take the blocked start ([`QpSolver::warm_blocked`]) and reach the cold solution, as
/// accurate as the member-by-member start (the tolerances of the tests above and of
/// qp_random.rs against clarabel), over sizes that leave remainders of the groups of four.
#[test]
fn large_warm_sets_are_built_blocked_and_match_cold() {
    let mut rng = rng(14);
    let mut ticks = 0;
    for &(n, reps) in &[(9usize, 4usize), (30, 3), (47, 2)] {
        for rep in 0..reps {
            let p0 = many_active(&mut rng, n, 4 * n, n - 3);
            let dup = p0.m - 1;
            let mut solver = kernel(&p0, Settings::default());
            assert_eq!(solver.solve(), Status::Solved);
            assert!(!solver.warm_blocked());
            let mut warm: Vec<Active> = solver.working_set().collect();
            assert!(warm.len() + 2 >= n, "n={n}: {} members", warm.len());
            let mut p = p0;
            for tick in 0..3 {
                let label = format!("n={n} rep={rep} tick={tick}");
                // The copy of row 0 first: row 0 is then the dependent one.
                if let Some(a) = warm.iter().find(|a| a.constraint == Constraint::Row(0)) {
                    let side = a.side;
                    warm.insert(
                        0,
                        Active {
                            constraint: Constraint::Row(dup),
                            side,
                        },
                    );
                }
                p = perturb(&mut rng, &p, 1e-2);
                solver
                    .load(&p.H, &p.f, &p.lb, &p.ub, &p.A, &p.l, &p.u)
                    .unwrap();
                warm = blocked_warm_tick(&mut solver, &p, &warm, &label);
                ticks += 1;
            }
        }
    }
    assert_eq!(ticks, 27);
}

/// Rows supported on prefixes, as a condensed MPC's (block lower triangular): the deferred
/// start factors the reversed Hessian and orders its members by support, so that most of
/// its reflections end early and J is formed from short ones. Odd and even sizes, loaded
/// dense (supports found from the trailing zeros) or with the supports given and garbage
/// beyond them; three ticks each (the later warm lists are the solver's own, already in
/// order): every warm solve reaches the cold solution.
#[test]
fn staircase_warm_sets_are_built_from_short_reflections_and_match_cold() {
    let mut rng = rng(16);
    let mut ticks = 0;
    for &(n, reps) in &[(13usize, 2usize), (30, 2), (49, 2)] {
        for rep in 0..reps {
            let p0 = many_active_on(&mut rng, n, 4 * n, n - 3, true);
            let support: Vec<usize> =
                p0.A.chunks(n)
                    .map(|r| r.iter().rposition(|v| *v != 0.0).map_or(0, |k| k + 1))
                    .collect();
            assert!(
                support.iter().filter(|&&s| s <= n / 2).count() >= n,
                "n={n}"
            );
            let given = rep == 1;
            let mut solver = kernel(&p0, Settings::default());
            assert_eq!(solver.solve(), Status::Solved);
            let mut warm: Vec<Active> = solver.working_set().collect();
            assert!(warm.len() + 2 >= n, "n={n}: {} members", warm.len());
            let mut p = p0;
            for tick in 0..3 {
                let label = format!("n={n} rep={rep} tick={tick}");
                p = perturb(&mut rng, &p, 1e-2);
                let mut A = p.A.clone();
                if given {
                    for (row, &s) in A.chunks_mut(n).zip(&support) {
                        row[s..].fill(1e3);
                    }
                }
                solver
                    .load(&p.H, &p.f, &p.lb, &p.ub, &A, &p.l, &p.u)
                    .unwrap();
                if given {
                    solver.data_mut().row_len.copy_from_slice(&support);
                }
                warm = blocked_warm_tick(&mut solver, &p, &warm, &label);
                ticks += 1;
            }
        }
    }
    assert_eq!(ticks, 18);
}

/// One warm tick of the blocked start from `warm` on p, checked against the cold solve;
/// the solver's new working set.
fn blocked_warm_tick(
    solver: &mut mpc_runtime::qp::QpSolver<mpc_runtime::qp::VecStorage>,
    p: &Problem,
    warm: &[Active],
    label: &str,
) -> Vec<Active> {
    solver.set_working_set(warm);
    let st = solver.solve_warm();
    assert!(solver.warm_blocked(), "{label}");
    check_against_cold(p, solver, st, label);
    solver.working_set().collect()
}

/// The solver's answer on p against a cold solve, the KKT residual and clarabel's objective.
fn check_against_cold(
    p: &Problem,
    solver: &mpc_runtime::qp::QpSolver<mpc_runtime::qp::VecStorage>,
    st: Status,
    label: &str,
) {
    let mut cold = kernel(p, Settings::default());
    assert_eq!(st, cold.solve(), "{label}");
    assert_eq!(st, Status::Solved, "{label}");
    for (a, b) in solver.x().iter().zip(cold.x()) {
        assert!(
            (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
            "{label}: {a} vs {b}"
        );
    }
    let kkt = kkt_residual(p, solver.x(), solver.row_duals(), solver.bound_duals());
    assert!(kkt < 1e-9, "{label}: KKT {kkt:e}");
    let (rst, _, objr) = clarabel(p);
    assert_eq!(rst, RefStatus::Solved, "{label}");
    let obj = solver.objective();
    assert!(
        (obj - objr).abs() <= 1e-8 * (1.0 + objr.abs()),
        "{label}: objective {obj} vs clarabel {objr}"
    );
}

/// Warm sets of the optimal members plus rows inactive at the optimum (placed first, in the
/// middle or last: negative multipliers at every position of R) drop the wrong members
/// before J is formed (the deferred start's rotations): the drops alone reach the optimum
/// (no iteration, the optimal set left) or leave violations for the iteration; either way
/// the cold solution, KKT conditions and clarabel's objective. A problem with a single row
/// and n bound members has fewer rotation slots (m) than its drops need: J is formed first.
#[test]
fn wrong_warm_members_are_dropped_before_j_is_formed() {
    let mut rng = rng(15);
    let (mut accepted, mut iterated, mut restarted) = (0, 0, 0);
    for &(n, reps) in &[(9usize, 6usize), (30, 4), (47, 3)] {
        for rep in 0..reps {
            let p = many_active(&mut rng, n, 4 * n, n - 3);
            let mut solver = kernel(&p, Settings::default());
            assert_eq!(solver.solve(), Status::Solved);
            let best: Vec<Active> = solver.working_set().collect();
            // Rows strictly inside their sides at the optimum (the random ones after the
            // equality), on a random side.
            let extra: Vec<Active> = (n - 2..n + rep % 3)
                .map(|i| Active {
                    constraint: Constraint::Row(i),
                    side: if uniform(&mut rng, 0.0, 1.0) < 0.5 {
                        Side::Lower
                    } else {
                        Side::Upper
                    },
                })
                .collect();
            for place in 0..3 {
                let label = format!("n={n} rep={rep} place={place}");
                let mut warm = best.clone();
                let at = [0, warm.len() / 2, warm.len()][place];
                for (k, e) in extra.iter().enumerate() {
                    warm.insert(at + k, *e);
                }
                solver.set_working_set(&warm);
                let st = solver.solve_warm();
                check_against_cold(&p, &solver, st, &label);
                if solver.warm_restarted() {
                    restarted += 1;
                } else if solver.iterations() == 0 {
                    accepted += 1;
                } else {
                    iterated += 1;
                }
            }
        }
    }
    eprintln!(
        "wrong members dropped: {accepted} solved by the drops, {iterated} iterated, {restarted} restarted"
    );
    assert!(accepted >= 10 && iterated >= 3, "{accepted} / {iterated}");
    // Bounds only (one row): all n lower bounds as the warm set, most of them wrong.
    for &n in &[8usize, 21] {
        let mut p = Problem::free(n, random_spd(&mut rng, n));
        p.f = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
        p.lb = vec![-0.1; n];
        p.ub = vec![0.3; n];
        let a: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
        p.push_row(&a, -1.0, 1.0);
        let mut solver = kernel(&p, Settings::default());
        let warm: Vec<Active> = (0..n)
            .map(|i| Active {
                constraint: Constraint::Bound(i),
                side: Side::Lower,
            })
            .collect();
        solver.set_working_set(&warm);
        let st = solver.solve_warm();
        check_against_cold(&p, &solver, st, &format!("bounds n={n}"));
    }
}
