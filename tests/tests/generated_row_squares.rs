//! The generated solvers give the kernel the squared lengths of the constraint rows
//! (compile-time tables and d^2 . ROW_SQ, see `condense`) instead of letting it sum the rows:
//! after every tick the lengths the kernel priced with are those of the rows it was given,
//! on random instances that change contact modes inside the horizon.

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::{MpcStatus, PredictiveSolver};
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Control period between two ticks of a sequence, s.
const CONTROL_DT: f64 = 1e-3;

/// Relative agreement of a given length with the sum over the row (rounding of about ten
/// terms summed in another order).
const TOL: f64 = 1e-13;

macro_rules! row_squares_test {
    ($name:ident, $module:ident, $file:literal) => {
        #[test]
        fn $name() {
            std::thread::Builder::new()
                .stack_size(512 << 20)
                .spawn(|| {
                    use mpc_generated::$module::{ROWS, Solver, VARIABLES};
                    let path = format!("{}/../specs/{}", env!("CARGO_MANIFEST_DIR"), $file);
                    let spec = Spec::load(&path).expect("shipped spec is valid");
                    let mut solver = Box::new(Solver::new().expect("solver"));
                    let (mut checked, mut nonzero_rows, mut empty_rows) = (0, 0, 0);
                    for index in 0..8 {
                        let mut tick = seeded_params(&spec, 91, index, &InstanceOptions::default());
                        solver.reset_warm_start();
                        for _ in 0..6 {
                            assert!(load_params(solver.as_mut(), &tick), "parameter sizes match");
                            let report = solver.solve();
                            tick = next_tick(&tick, CONTROL_DT);
                            if report.status == MpcStatus::InvalidInput {
                                continue;
                            }
                            let k = solver.kernel();
                            let data = k.data();
                            for i in 0..ROWS {
                                let len = data.row_len[i].min(VARIABLES);
                                let row = &data.A[i * VARIABLES..][..len];
                                let sq: f64 = row.iter().map(|v| v * v).sum();
                                let soft = data.rho[i] < mpc_runtime::qp::INFINITY;
                                let want = (sq + if soft { 1.0 } else { 0.0 }).sqrt();
                                let got = k.row_norms()[i];
                                assert!(
                                    (got - want).abs() <= TOL * want,
                                    "{}: row {i}: {got} vs {want}",
                                    $file
                                );
                                nonzero_rows += usize::from(row.iter().any(|v| *v != 0.0));
                                empty_rows += usize::from(sq == 0.0);
                            }
                            checked += 1;
                        }
                    }
                    // The check saw solved ticks with both kinds of rows.
                    assert!(checked >= 40, "{}: {checked} ticks checked", $file);
                    assert!(nonzero_rows > 0 && empty_rows > 0, "{}", $file);
                })
                .expect("thread")
                .join()
                .expect("ticks");
        }
    };
}

row_squares_test!(
    c_runner_sea_row_squares_match_rows,
    c_runner_sea,
    "c_runner_sea.json"
);
row_squares_test!(
    c_runner_vea_row_squares_match_rows,
    c_runner_vea,
    "c_runner_vea.json"
);
row_squares_test!(
    humanoid_3d_row_squares_match_rows,
    humanoid_3d,
    "humanoid_3d.json"
);
