//! Every committed generated solver against the clarabel reference (docs/formulation.md) on
//! random plausible instances: same status, same plan, same objective, hard rows satisfied.

use mpc_codegen::equivalence::{Options, check};
use mpc_runtime::mpc::PredictiveSolver;
use mpc_spec::Spec;

/// The solvers hold their dense QP workspace inline (megabytes for soft specs): build and run
/// them on a thread with a large stack, then keep them on the heap.
fn run<S: PredictiveSolver + 'static>(spec_file: &str, count: usize, make: fn() -> S) {
    run_seeded(spec_file, count, Options::default().seed, make);
}

/// `count` instances of the family `seed`.
fn run_seeded<S: PredictiveSolver + 'static>(
    spec_file: &str,
    count: usize,
    seed: u64,
    make: fn() -> S,
) {
    let path = format!("{}/../specs/{spec_file}", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("shipped spec is valid");
    let report = std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(move || {
            let mut solver = Box::new(make());
            check(
                &spec,
                solver.as_mut(),
                &Options {
                    count,
                    seed,
                    ..Options::default()
                },
            )
        })
        .expect("thread")
        .join()
        .expect("equivalence run");
    eprintln!("{spec_file}:\n{report}");
    assert!(report.passed(), "{spec_file}:\n{report}");
    assert!(
        report.solved > count / 2,
        "{spec_file}: too few solved instances\n{report}"
    );
}

#[test]
fn c_runner_sea_matches_the_reference() {
    run("c_runner_sea.json", 1000, || {
        mpc_generated::c_runner_sea::Solver::new().expect("solver")
    });
}

#[test]
fn c_runner_vea_matches_the_reference() {
    run("c_runner_vea.json", 1000, || {
        mpc_generated::c_runner_vea::Solver::new().expect("solver")
    });
}

/// The humanoid's 1000 instances in two families of 500, so that both halves run at once.
#[test]
fn humanoid_3d_matches_the_reference() {
    run_seeded("humanoid_3d.json", 500, 1, || {
        mpc_generated::humanoid_3d::Solver::new().expect("solver")
    });
}

#[test]
fn humanoid_3d_matches_the_reference_second_family() {
    run_seeded("humanoid_3d.json", 500, 2, || {
        mpc_generated::humanoid_3d::Solver::new().expect("solver")
    });
}
