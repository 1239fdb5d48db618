//! A release loop over the warm ticks of the generated humanoid_3d solver (the instances of
//! `benches/tick.rs`: `seeded_params` + `next_tick`), for A/B measurements of the kernel's
//! warm path: `cargo run --release -p mpc-tests --example humanoid_ticks -- [reps] [seqs]`.
//! Prints the CPU time of this thread per warm tick (less sensitive to other jobs on the
//! machine than wall time), warm_same and cold tick, the mean kernel iterations and the folded
//! rows unfolded in place per warm tick (`QpSolver::unfolded_in_place`).

use mpc_codegen::equivalence::{load_params, next_tick};
use mpc_runtime::mpc::{MpcStatus, PredictiveSolver};
use mpc_spec::Spec;
use mpc_spec::random::{InstanceOptions, seeded_params};

type Solver = mpc_generated::humanoid_3d::Solver;
type Params = mpc_generated::humanoid_3d::Params;

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

#[allow(unsafe_code)]
unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// CPU time of the calling thread, ns (CLOCK_THREAD_CPUTIME_ID of Linux).
#[allow(unsafe_code)]
fn cpu_ns() -> u64 {
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec (two longs on x86-64 Linux) into `t`.
    let rc = unsafe { clock_gettime(3, &mut t) };
    assert_eq!(rc, 0, "clock_gettime");
    t.sec as u64 * 1_000_000_000 + t.nsec as u64
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let reps = args.first().copied().unwrap_or(5);
    let nseq = args.get(1).copied().unwrap_or(4);
    std::thread::Builder::new()
        .stack_size(512 << 20)
        .spawn(move || run(reps, nseq))
        .expect("thread")
        .join()
        .expect("run");
}

fn run(reps: usize, nseq: usize) {
    let path = format!("{}/../specs/humanoid_3d.json", env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::load(&path).expect("spec");
    let mut solver = Box::new(Solver::new().expect("solver"));
    let ticks = 8;
    let seqs: Vec<Vec<Params>> = (0..nseq)
        .map(|index| {
            let mut p = vec![seeded_params(
                &spec,
                2024,
                index as u64,
                &InstanceOptions::default(),
            )];
            for _ in 0..ticks {
                let next = next_tick(p.last().expect("non-empty"), 1e-3);
                p.push(next);
            }
            p.iter()
                .map(|t| {
                    assert!(load_params(solver.as_mut(), t));
                    solver.params.clone()
                })
                .collect()
        })
        .collect();
    let count = (nseq * ticks) as f64;
    let (mut warm_best, mut same_best, mut cold_best) = (u64::MAX, u64::MAX, u64::MAX);
    let (mut witers, mut citers, mut bad, mut unfolded) = (0, 0, 0, 0);
    for rep in 0..reps {
        let (mut warm, mut same, mut cold) = (0, 0, 0);
        for seq in &seqs {
            solver.reset_warm_start();
            solver.params.clone_from(&seq[0]);
            solver.solve();
            for p in &seq[1..] {
                solver.params.clone_from(p);
                let t0 = cpu_ns();
                let r = solver.solve();
                warm += cpu_ns() - t0;
                if rep == 0 {
                    witers += r.iterations;
                    unfolded += solver.kernel().unfolded_in_place();
                    bad += usize::from(r.status != MpcStatus::Solved);
                }
                solver.params.clone_from(p);
                let t0 = cpu_ns();
                solver.solve();
                same += cpu_ns() - t0;
            }
        }
        if rep == 0 {
            for seq in &seqs {
                for p in &seq[1..] {
                    solver.reset_warm_start();
                    solver.params.clone_from(p);
                    let t0 = cpu_ns();
                    let r = solver.solve();
                    cold += cpu_ns() - t0;
                    citers += r.iterations;
                }
            }
            cold_best = cold;
        }
        warm_best = warm_best.min(warm);
        same_best = same_best.min(same);
    }
    let us = |v: u64| v as f64 / count / 1e3;
    println!(
        "humanoid_3d {count} ticks, best of {reps}: warm {:.0} us, warm_same {:.0} us, cold {:.0} us; \
         mean iterations warm {:.2}, cold {:.1}; rows unfolded in place per warm tick {:.2}; \
         not solved {bad}",
        us(warm_best),
        us(same_best),
        us(cold_best),
        witers as f64 / count,
        citers as f64 / count,
        unfolded as f64 / count,
    );
}
