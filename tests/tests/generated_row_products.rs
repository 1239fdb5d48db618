//! The generated solvers give the kernel's warm check the row products a_i'x from the rows'
//! structure (`Rows`: per joint a convolution with RHO and SIGMA, a contact row as d' times
//! its stage's joint torque products) instead of a pass over A: after every tick those
//! products equal the stored rows' own, at the solution and at a random plan, to rounding, on
//! random instances that change contact modes inside the horizon.

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::{MpcStatus, PredictiveSolver};
use mpc_runtime::qp::RowProducts;
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Control period between two ticks of a sequence, s.
const CONTROL_DT: f64 = 1e-3;

/// Agreement relative to sum_j |a_ij x_j| (rounding of a few dozen terms summed in another
/// order).
const TOL: f64 = 1e-13;

macro_rules! row_products_test {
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
                    let (mut checked, mut nonzero, mut zero) = (0, 0, 0);
                    let mut out = vec![f64::NAN; ROWS];
                    for index in 0..8 {
                        let mut tick = seeded_params(&spec, 92, index, &InstanceOptions::default());
                        solver.reset_warm_start();
                        for t in 0..6 {
                            assert!(load_params(solver.as_mut(), &tick), "parameter sizes match");
                            let report = solver.solve();
                            tick = next_tick(&tick, CONTROL_DT);
                            if report.status == MpcStatus::InvalidInput {
                                continue;
                            }
                            let k = solver.kernel();
                            let random: Vec<f64> = (0..VARIABLES)
                                .map(|j| {
                                    50.0 * (0.37 * (j + 7 * t + 13 * index as usize) as f64).sin()
                                })
                                .collect();
                            for x in [k.x(), &random[..]] {
                                out.fill(f64::NAN);
                                solver.rows().row_products(x, &mut out);
                                let data = k.data();
                                for i in 0..ROWS {
                                    let len = data.row_len[i].min(VARIABLES);
                                    let row = &data.A[i * VARIABLES..][..len];
                                    let want: f64 = row.iter().zip(x).map(|(a, v)| a * v).sum();
                                    let mag: f64 =
                                        row.iter().zip(x).map(|(a, v)| (a * v).abs()).sum();
                                    assert!(
                                        (out[i] - want).abs() <= TOL * mag,
                                        "{}: row {i}: {} vs {want}",
                                        $file,
                                        out[i]
                                    );
                                    nonzero += usize::from(mag > 0.0);
                                    zero += usize::from(row.iter().all(|v| *v == 0.0));
                                }
                            }
                            checked += 1;
                        }
                    }
                    // The check saw solved ticks with both kinds of rows.
                    assert!(checked >= 40, "{}: {checked} ticks checked", $file);
                    assert!(nonzero > 0 && zero > 0, "{}", $file);
                })
                .expect("thread")
                .join()
                .expect("ticks");
        }
    };
}

row_products_test!(
    c_runner_sea_row_products_match_rows,
    c_runner_sea,
    "c_runner_sea.json"
);
row_products_test!(
    c_runner_vea_row_products_match_rows,
    c_runner_vea,
    "c_runner_vea.json"
);
row_products_test!(
    humanoid_3d_row_products_match_rows,
    humanoid_3d,
    "humanoid_3d.json"
);
