//! The generated tick's AVX2 copy (`mpc_runtime::linalg::with_simd`) does the operations of
//! the baseline copy in the same order: every solution, predicted state, torque reference and
//! objective of warm and cold tick sequences of every committed spec is the same bit for bit
//! with the copy turned off. (On a CPU without AVX2 both runs take the baseline copy.)

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_generated::{c_runner_sea, c_runner_vea, humanoid_3d};
use mpc_runtime::linalg::set_simd;
use mpc_runtime::mpc::PredictiveSolver;
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

/// Every output of `sequences` x `ticks` solves (warm along each sequence, cold at its start),
/// as bits.
fn outputs<S: PredictiveSolver>(spec_file: &str, solver: &mut S, sequences: u64) -> Vec<u64> {
    let path = format!("{}/../specs/{spec_file}", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("shipped spec is valid");
    let mut bits = vec![];
    for index in 0..sequences {
        solver.reset_warm_start();
        let mut tick = seeded_params(&spec, 91, index, &InstanceOptions::default());
        for _ in 0..6 {
            assert!(load_params(solver, &tick), "parameter sizes match");
            let report = solver.solve();
            bits.push(report.iterations as u64);
            let (tau_d, tau_d_dot, tau_d_ddot) = solver.torque_reference();
            let values = solver.solution().iter().chain(solver.states()).chain(tau_d);
            let values = values.chain(tau_d_dot).chain(tau_d_ddot);
            bits.extend(values.map(|v| v.to_bits()));
            bits.push(solver.objective().to_bits());
            tick = next_tick(&tick, 1e-3);
        }
    }
    bits
}

fn same_bits<S: PredictiveSolver>(spec_file: &str, solver: &mut S, sequences: u64) {
    set_simd(true);
    let simd = outputs(spec_file, solver, sequences);
    set_simd(false);
    let plain = outputs(spec_file, solver, sequences);
    set_simd(true);
    assert_eq!(simd.len(), plain.len());
    let differ = simd.iter().zip(&plain).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ,
        0,
        "{spec_file}: {differ} of {} outputs differ",
        simd.len()
    );
}

/// One test for all specs: the switch is process-wide, and the tests of a binary run in
/// parallel. The solvers hold their workspace inline (megabytes): built on a thread with a
/// large stack and kept on the heap.
#[test]
fn the_avx2_copy_gives_the_baseline_bits() {
    std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(|| {
            same_bits(
                "c_runner_sea.json",
                &mut *Box::new(c_runner_sea::Solver::new().unwrap()),
                6,
            );
            same_bits(
                "c_runner_vea.json",
                &mut *Box::new(c_runner_vea::Solver::new().unwrap()),
                6,
            );
            same_bits(
                "humanoid_3d.json",
                &mut *Box::new(humanoid_3d::Solver::new().unwrap()),
                2,
            );
        })
        .expect("thread")
        .join()
        .expect("same bits");
}
