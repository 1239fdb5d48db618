//! What the generated solvers give the kernel about their rows instead of letting it read A:
//! the squared lengths (compile-time tables and d^2 . ROW_SQ, see `condense`) and the warm
//! check's row products a_i'x (`Rows`: per joint a convolution with RHO and SIGMA, a contact
//! row as d' times its stage's joint torque products). After every tick, on random instances
//! that change contact modes inside the horizon, the lengths the kernel priced with are those
//! of the rows it was given, and the products equal the stored rows' own, at the solution and
//! at a random plan, to rounding. The contact rows, which the kernel has `Rows` write when
//! it reads them, are complete after `Solver::kernel()` and the same bits row by row as all
//! at once.
//!
//! On ticks whose Jacobians change (as on a robot; `next_tick` keeps them, and with them H and
//! every contact row, fixed), the warm plan is the cold one: nothing of a tick's rows may be
//! reused for the next.

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::{MpcStatus, PredictiveSolver};
use mpc_runtime::qp::{INFINITY, RowProducts};
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Control period between two ticks of a sequence, s.
const CONTROL_DT: f64 = 1e-3;

/// Agreement of a given length relative to the sum over the row, and of a given product
/// relative to sum_j |a_ij x_j| (rounding of a few dozen terms summed in another order).
const TOL: f64 = 1e-13;

/// The solvers hold their QP workspace inline (megabytes for soft specs): `f` runs on a
/// thread with a large stack.
fn on_large_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(f)
        .expect("thread")
        .join()
        .expect("ticks");
}

/// The spec `file` of `specs/`.
fn shipped_spec(file: &str) -> Spec {
    let path = format!("{}/../specs/{file}", env!("CARGO_MANIFEST_DIR"));
    Spec::load(&path).expect("shipped spec is valid")
}

macro_rules! given_rows_test {
    ($name:ident, $module:ident, $file:literal) => {
        #[test]
        fn $name() {
            on_large_stack(|| {
                use mpc_generated::$module::{ROWS, Solver, VARIABLES};
                let spec = shipped_spec($file);
                let mut solver = Box::new(Solver::new().expect("solver"));
                let (mut checked, mut nonzero_rows, mut empty_rows, mut written_rows) =
                    (0, 0, 0, 0);
                let mut out = vec![f64::NAN; ROWS];
                for index in 0..8 {
                    let mut tick = seeded_params(&spec, 91, index, &InstanceOptions::default());
                    solver.reset_warm_start();
                    for t in 0..6 {
                        assert!(load_params(solver.as_mut(), &tick), "parameter sizes match");
                        let report = solver.solve();
                        tick = next_tick(&tick, CONTROL_DT);
                        if report.status == MpcStatus::InvalidInput {
                            continue;
                        }
                        let rows = solver.rows().clone();
                        let k = solver.kernel();
                        let data = k.data();
                        let row =
                            |i: usize| &data.A[i * VARIABLES..][..data.row_len[i].min(VARIABLES)];
                        for i in 0..ROWS {
                            let sq: f64 = row(i).iter().map(|v| v * v).sum();
                            let soft = data.rho[i] < INFINITY;
                            let want = (sq + if soft { 1.0 } else { 0.0 }).sqrt();
                            let got = k.row_norms()[i];
                            assert!(
                                (got - want).abs() <= TOL * want,
                                "{}: length of row {i}: {got} vs {want}",
                                $file
                            );
                            nonzero_rows += usize::from(sq > 0.0);
                            empty_rows += usize::from(sq == 0.0);
                            // A contact row written alone (a warm member) is the same bits
                            // as written with all the others (the iteration, `kernel()`),
                            // and a stored row is left as it is.
                            let mut alone = row(i).to_vec();
                            alone.fill(f64::NAN);
                            rows.write_row(i, &mut alone);
                            let written = alone.iter().all(|v| !v.is_nan());
                            if written {
                                assert!(
                                    alone
                                        .iter()
                                        .zip(row(i))
                                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                                    "{}: row {i} written alone differs",
                                    $file
                                );
                            }
                            written_rows += usize::from(written);
                        }
                        let random: Vec<f64> = (0..VARIABLES)
                            .map(|j| 50.0 * (0.37 * (j + 7 * t + 13 * index as usize) as f64).sin())
                            .collect();
                        for x in [k.x(), &random[..]] {
                            out.fill(f64::NAN);
                            rows.row_products(x, &mut out);
                            for i in 0..ROWS {
                                let want: f64 = row(i).iter().zip(x).map(|(a, v)| a * v).sum();
                                let mag: f64 =
                                    row(i).iter().zip(x).map(|(a, v)| (a * v).abs()).sum();
                                assert!(
                                    (out[i] - want).abs() <= TOL * mag,
                                    "{}: product of row {i}: {} vs {want}",
                                    $file,
                                    out[i]
                                );
                            }
                        }
                        checked += 1;
                    }
                }
                // The checks saw solved ticks with both kinds of rows.
                assert!(checked >= 40, "{}: {checked} ticks checked", $file);
                assert!(
                    nonzero_rows > 0 && empty_rows > 0 && written_rows > 0,
                    "{}",
                    $file
                );
            });
        }
    };
}

given_rows_test!(
    c_runner_sea_given_rows_match_rows,
    c_runner_sea,
    "c_runner_sea.json"
);
given_rows_test!(
    c_runner_vea_given_rows_match_rows,
    c_runner_vea,
    "c_runner_vea.json"
);
given_rows_test!(
    humanoid_3d_given_rows_match_rows,
    humanoid_3d,
    "humanoid_3d.json"
);

/// Agreement of the warm and the cold plan of one tick relative to 1 + |plan|: the same
/// optimum through other factorizations (folded soft rows move the humanoid's plans by up to
/// 1e-7 of that along flat directions), the equivalence harness's tolerance. A row left from
/// the tick before moves the plan by far more.
const PLAN_TOL: f64 = 1e-6;

macro_rules! moving_jacobians_test {
    ($name:ident, $module:ident, $file:literal) => {
        #[test]
        fn $name() {
            on_large_stack(|| {
                use mpc_generated::$module::Solver;
                let spec = shipped_spec($file);
                let mut warm = Box::new(Solver::new().expect("solver"));
                let mut cold = Box::new(Solver::new().expect("solver"));
                let (mut compared, mut accepted) = (0, 0);
                for index in 0..8 {
                    let mut tick = seeded_params(&spec, 57, index, &InstanceOptions::default());
                    warm.reset_warm_start();
                    for t in 0..8 {
                        if t > 0 {
                            tick = next_tick(&tick, CONTROL_DT);
                            // The legs move: every entry of J_C,i,l changes by up to 1 %.
                            for (i, jl) in tick.J_l.iter_mut().enumerate() {
                                for (e, v) in jl.iter_mut().enumerate() {
                                    *v *= 1.0 + 0.01 * (0.7 * (e + 5 * i + 11 * t) as f64).sin();
                                }
                            }
                        }
                        assert!(load_params(warm.as_mut(), &tick), "parameter sizes match");
                        assert!(load_params(cold.as_mut(), &tick), "parameter sizes match");
                        let rw = warm.solve();
                        cold.reset_warm_start();
                        let rc = cold.solve();
                        assert_eq!(rw.status, rc.status, "{}: instance {index} tick {t}", $file);
                        if rw.status != MpcStatus::Solved {
                            continue;
                        }
                        let (xw, xc) = (warm.solution(), cold.solution());
                        let scale = 1.0 + xc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                        let gap = xw
                            .iter()
                            .zip(xc)
                            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                        assert!(
                            gap <= PLAN_TOL * scale,
                            "{}: instance {index} tick {t}: warm and cold plans differ by {gap}",
                            $file
                        );
                        compared += 1;
                        accepted += usize::from(t > 0 && rw.iterations == 0);
                    }
                }
                // The comparisons include warm starts accepted without an iteration.
                assert!(
                    compared >= 40 && accepted > 0,
                    "{}: {compared} {accepted}",
                    $file
                );
            });
        }
    };
}

moving_jacobians_test!(
    c_runner_sea_warm_plan_follows_moving_jacobians,
    c_runner_sea,
    "c_runner_sea.json"
);
moving_jacobians_test!(
    c_runner_vea_warm_plan_follows_moving_jacobians,
    c_runner_vea,
    "c_runner_vea.json"
);
moving_jacobians_test!(
    humanoid_3d_warm_plan_follows_moving_jacobians,
    humanoid_3d,
    "humanoid_3d.json"
);
