//! The generated solvers' `solve` (parameters in, condensing, the kernel's warm and cold
//! paths, outputs) allocates nothing: a counting global allocator around many ticks of every
//! committed spec, on random instances that change contact modes inside the horizon.

#[path = "../../runtime/tests/alloc_counter/mod.rs"]
mod alloc_counter;

use alloc_counter::allocations;
use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::{MpcStatus, PredictiveSolver};
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Control period between two ticks of a sequence, s.
const CONTROL_DT: f64 = 1e-3;

/// Solves `sequences` x `ticks` instances, each tick warm from the previous one and then
/// again cold, with the fixed parameters copied in as a runtime fills them; returns the
/// allocations counted during the copies and solves, the solved count and the mean warm and
/// cold kernel iterations.
fn ticks<S: PredictiveSolver, P: Clone>(
    spec_file: &str,
    solver: &mut S,
    params: fn(&mut S) -> &mut P,
    sequences: u64,
    ticks: usize,
) -> (usize, usize, f64, f64) {
    let path = format!("{}/../specs/{spec_file}", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("shipped spec is valid");
    let mut fixed: Vec<Vec<P>> = vec![];
    for index in 0..sequences {
        let mut tick = seeded_params(&spec, 77, index, &InstanceOptions::default());
        let mut seq = vec![];
        for _ in 0..ticks {
            assert!(load_params(solver, &tick), "parameter sizes match");
            seq.push(params(solver).clone());
            tick = next_tick(&tick, CONTROL_DT);
        }
        fixed.push(seq);
    }
    let (mut solved, mut warm_iters, mut cold_iters) = (0, 0, 0);
    let before = allocations();
    for seq in &fixed {
        solver.reset_warm_start();
        for p in seq {
            params(solver).clone_from(p);
            let warm = solver.solve();
            solver.reset_warm_start();
            let cold = solver.solve();
            solved += usize::from(warm.status == MpcStatus::Solved);
            solved += usize::from(cold.status == MpcStatus::Solved);
            warm_iters += warm.iterations;
            cold_iters += cold.iterations;
            // Back to the warm state of this tick for the next one.
            params(solver).clone_from(p);
            solver.solve();
        }
    }
    let counted = allocations() - before;
    let n = (sequences as usize * ticks) as f64;
    (
        counted,
        solved,
        warm_iters as f64 / n,
        cold_iters as f64 / n,
    )
}

macro_rules! no_allocation_test {
    ($name:ident, $module:ident, $file:literal, $sequences:expr, $ticks:expr) => {
        #[test]
        fn $name() {
            // The solvers hold their workspace inline (megabytes): build them on a thread
            // with a large stack and keep them on the heap.
            let (counted, solved, warm, cold) = std::thread::Builder::new()
                .stack_size(512 << 20)
                .spawn(|| {
                    let mut solver =
                        Box::new(mpc_generated::$module::Solver::new().expect("solver"));
                    ticks(
                        $file,
                        solver.as_mut(),
                        |s| &mut s.params,
                        $sequences,
                        $ticks,
                    )
                })
                .expect("thread")
                .join()
                .expect("ticks");
            let total = 2 * $sequences * $ticks;
            eprintln!(
                "{}: {solved} of {total} solves solved, mean kernel iterations warm {warm:.1}, \
                 cold {cold:.1}, {counted} allocations",
                $file
            );
            assert_eq!(counted, 0, "{}: solve allocated", $file);
            // The loop did the work it claims: most solves solved, warm starts used.
            assert!(solved * 10 >= total * 9, "{}: {solved} of {total}", $file);
            assert!(cold > warm, "{}: warm {warm} cold {cold}", $file);
        }
    };
}

/// The counter sees this binary's allocations (else the tests below would pass vacuously).
#[test]
fn the_counter_counts_an_allocation() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert_eq!(allocations() - before, 1);
    drop(v);
}

no_allocation_test!(
    c_runner_sea_solve_allocates_nothing,
    c_runner_sea,
    "c_runner_sea.json",
    6,
    6
);
no_allocation_test!(
    c_runner_vea_solve_allocates_nothing,
    c_runner_vea,
    "c_runner_vea.json",
    6,
    6
);
no_allocation_test!(
    humanoid_3d_solve_allocates_nothing,
    humanoid_3d,
    "humanoid_3d.json",
    3,
    4
);
