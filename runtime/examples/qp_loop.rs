//! A release loop over the problems of `benches/qp.rs` (without clarabel) for quick A/B runs
//! and profiles of the QP kernel: per case the least, over short batches, of the time per cold
//! solve and per warm solve (the bench's warm start: the working set of the unshifted tick).
//!
//! ```text
//! cargo run --release -p mpc-runtime --example qp_loop -- [batches] [case] [which]
//! ```
//!
//! `batches` (default 50) of about 2 ms each per case and kind; `case` (0..6, default all)
//! picks one case, `which` (`cold`, `warm`, default both) one kind (for `perf record`).
#![allow(non_snake_case)]

use std::hint::black_box;
use std::time::Instant;

#[path = "../benches/common/mpc.rs"]
mod mpc;
use mpc::{Case, case};

/// The bench's cases: (n, m, shift).
const CASES: [(usize, usize, f64); 6] = [
    (24, 112, 0.01),
    (42, 196, 0.01),
    (60, 280, 0.01),
    (60, 280, 0.05),
    (90, 420, 0.01),
    (120, 560, 0.01),
];

/// The least, over `batches` batches of about 2 ms, of the wall-clock time per call of `f`
/// (us): on a shared machine some batches run without being preempted, and the least is
/// their time (thread CPU time from /proc is only updated at scheduler ticks, too coarse).
fn time(batches: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    let mut calls = 0;
    while t.elapsed().as_secs_f64() < 0.002 {
        f();
        calls += 1;
    }
    (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batches: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(50);
    let only: Option<usize> = args.get(2).and_then(|a| a.parse().ok());
    let which = args.get(3).map(String::as_str).unwrap_or("both");
    for (k, &(n, m, shift)) in CASES.iter().enumerate() {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let Case {
            mut cold,
            warm: mut ws,
            set: warm,
            ..
        } = case(n, m, shift);
        let obj = (cold.objective(), ws.objective());
        let (ic, iw) = (cold.iterations(), ws.iterations());
        let tc = if which != "warm" {
            time(batches, || {
                black_box(cold.solve());
            })
        } else {
            f64::NAN
        };
        let tw = if which != "cold" {
            time(batches, || {
                ws.set_working_set(&warm);
                black_box(ws.solve_warm());
            })
        } else {
            f64::NAN
        };
        println!(
            "n{n}_m{m}_shift{shift} cold {tc:.2} us warm {tw:.2} us it {ic} / {iw} obj {:.12e} {:.12e}",
            obj.0, obj.1
        );
    }
}
