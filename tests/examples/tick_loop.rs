//! A release loop over the tick bench's instances of one generated solver, for profiling and
//! `perf stat` A/B runs: `cargo run --release -p mpc-tests --example tick_loop -- SPEC MODE
//! ROUNDS` with SPEC c_runner_sea | c_runner_vea | humanoid_3d and MODE warm | warm_same |
//! cold | warm_repeat. One round is the 32 measured ticks of `tests/benches/tick.rs` (4
//! sequences x 8 ticks, seed 2024) in that mode, each sequence started by a cold solve of its
//! first instance (untimed); prints the mean timed tick. `warm_repeat` is for profiles of the
//! warm tick alone: each sequence is cold-started once, then its ticks run forward and back
//! (1..8, 7..0, 1..8, ..: every timed tick is a one-tick change), 32 ticks per round.

use std::hint::black_box;
use std::time::{Duration, Instant};

use mpc_spec::Spec;
use mpc_tests::tick_sequences::{Generated, SEQUENCES, TICKS, sequences};

fn run<S: Generated>(file: &str, mode: &str, rounds: usize) {
    let path = format!("{}/../specs/{file}.json", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("shipped spec is valid");
    let mut solver = S::boxed();
    let seqs = sequences(&spec, solver.as_mut());
    let (mut total, mut ticks, mut iters) = (Duration::ZERO, 0usize, 0usize);
    let mut per_round = Vec::with_capacity(rounds);
    if mode == "warm_repeat" {
        // One solver per sequence (each keeps its own warm start), cold-started once; then
        // forward and back through the sequence: tick k follows tick k - 1 or k + 1.
        let order: Vec<usize> = (1..=TICKS).chain((0..TICKS).rev()).collect();
        let mut solvers: Vec<Box<S>> = seqs.iter().map(|_| S::boxed()).collect();
        for (sv, seq) in solvers.iter_mut().zip(&seqs) {
            sv.fixed_params().clone_from(&seq.fixed[0]);
            sv.solve();
        }
        let mut pos = 0;
        for _ in 0..rounds {
            let round_start = total;
            for _ in 0..TICKS {
                for (sv, seq) in solvers.iter_mut().zip(&seqs) {
                    let start = Instant::now();
                    sv.fixed_params().clone_from(&seq.fixed[order[pos]]);
                    let r = black_box(sv.solve());
                    total += start.elapsed();
                    ticks += 1;
                    iters += r.iterations;
                }
                pos = (pos + 1) % order.len();
            }
            per_round.push((total - round_start).as_secs_f64() * 1e6 / (SEQUENCES * TICKS) as f64);
        }
    } else {
        for _ in 0..rounds {
            let round_start = total;
            for seq in &seqs {
                solver.reset_warm_start();
                solver.fixed_params().clone_from(&seq.fixed[0]);
                solver.solve();
                for fixed in &seq.fixed[1..] {
                    if mode == "warm_same" {
                        solver.fixed_params().clone_from(fixed);
                        solver.solve();
                    }
                    let start = Instant::now();
                    if mode == "cold" {
                        solver.reset_warm_start();
                    }
                    solver.fixed_params().clone_from(fixed);
                    let r = black_box(solver.solve());
                    total += start.elapsed();
                    ticks += 1;
                    iters += r.iterations;
                }
            }
            per_round.push((total - round_start).as_secs_f64() * 1e6 / (SEQUENCES * TICKS) as f64);
        }
    }
    per_round.sort_by(f64::total_cmp);
    println!(
        "{file} {mode}: {ticks} ticks, mean {:.2} us, rounds min {:.2} median {:.2} us, mean \
         kernel iterations {:.2}",
        total.as_secs_f64() * 1e6 / ticks as f64,
        per_round[0],
        per_round[per_round.len() / 2],
        iters as f64 / ticks as f64
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| "c_runner_sea".into());
    let mode = args.get(2).cloned().unwrap_or_else(|| "warm".into());
    let rounds: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(move || match spec.as_str() {
            "c_runner_sea" => run::<mpc_generated::c_runner_sea::Solver>(&spec, &mode, rounds),
            "c_runner_vea" => run::<mpc_generated::c_runner_vea::Solver>(&spec, &mode, rounds),
            "humanoid_3d" => run::<mpc_generated::humanoid_3d::Solver>(&spec, &mode, rounds),
            _ => eprintln!("unknown spec {spec}"),
        })
        .expect("thread")
        .join()
        .expect("loop");
}
