//! 10,000 instantaneous-distribution ticks allocate nothing, and the timing statistics are
//! consistent.
#![allow(non_snake_case)]
use crate::alloc_counter;
use crate::controller_support;

use alloc_counter::allocations;
use controller_support::mock::{Mock, N};
use controller_support::*;
use mpc_runtime::balancer::BalanceReference;
use mpc_runtime::controller::{Controller, DistributionStatus, Reference, TickTimer};
use mpc_runtime::mpc::{ContactMode, MpcStatus};

#[test]
fn ten_thousand_ticks_allocate_nothing() {
    let model = model();
    let mut c = Controller::<NJ>::instantaneous(&model, config("c_runner_vea")).unwrap();
    let l = leg(0.3, -0.6);
    let q0 = [l[0], l[1], l[2], l[0], l[1], l[2]];
    let mut feet = standing_feet();
    let limits: Vec<_> = c.config().contacts.iter().map(|c| c.limits).collect();
    let before = allocations();
    let mut solved = 0;
    let mut iterations = 0;
    let mut active = 0;
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        let s = (7.0 * t).sin();
        let mut meas = at_rest([0.01 * s, 0.78, 0.02 * s], q0);
        for j in 0..NJ {
            meas.q[j] += 0.05 * s;
            meas.q_dot[j] = 0.35 * (7.0 * t).cos();
            meas.theta[j] = meas.q[j] + 0.01 * s;
        }
        // Move the CoM goal around (active CoP rows) and lift a foot now and then.
        feet[1].mode = if (k / 500) % 2 == 1 {
            ContactMode::Interaction
        } else {
            ContactMode::Balancing
        };
        let r = Reference {
            balance: BalanceReference {
                com: [0.15 * s, 0.8],
                com_vel: [0.0, 0.0],
                com_acc: [0.0, 0.0],
                pitch: 0.0,
                pitch_rate: 0.0,
                pitch_acc: 0.0,
            },
            feet: &feet,
            schedule: None,
        };
        let cmd = c.tick(&meas, &r).unwrap();
        if let DistributionStatus::Solved { iterations: i } = cmd.status.distribution {
            solved += 1;
            iterations += i;
        }
        let W = c.contact_wrenches();
        for i in 0..2 {
            if feet[i].mode == ContactMode::Balancing
                && violation(&W[3 * i..3 * i + 3], &limits[i]) > -1e-6
            {
                active += 1;
            }
        }
        if k % 1000 == 0 {
            let _ = c.timing();
        }
    }
    let stats = c.timing();
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "ticks allocated {} times",
        after - before
    );
    assert_eq!(solved, 10_000);
    // The QPs had active constraints, not only unconstrained solutions.
    assert!(
        active > 1000,
        "{active} contact-ticks with an active eq. 3 row"
    );
    assert_eq!(stats.count, 256);
    assert!(stats.median > 0.0 && stats.median <= stats.max && stats.last <= stats.max);
    eprintln!(
        "tick time (debug build): median {:.1} us, max {:.1} us, {iterations} QP iterations, {active} active contact-ticks",
        stats.median * 1e6,
        stats.max * 1e6
    );
}

#[test]
fn timer_reports_median_and_max_of_its_window() {
    let mut t = TickTimer::new(5);
    assert_eq!(t.stats().count, 0);
    for v in [4.0, 1.0, 9.0] {
        t.record(v);
    }
    let s = t.stats();
    assert_eq!((s.count, s.median, s.max, s.last), (3, 4.0, 9.0, 9.0));
    // The window keeps the last 5: 9, 2, 3, 8, 7 (4 and 1 dropped).
    for v in [2.0, 3.0, 8.0, 7.0] {
        t.record(v);
    }
    let s = t.stats();
    assert_eq!((s.count, s.median, s.max, s.last), (5, 7.0, 9.0, 7.0));
}

#[test]
fn predictive_ticks_allocate_nothing_including_the_fallback() {
    // A mock solver that fails every third solve: extrapolation, parameter filling and the
    // shifted-plan fallback all run.
    let statuses: Vec<MpcStatus> = (0..3000)
        .map(|k| {
            if k % 3 == 2 {
                MpcStatus::MaxIterations
            } else {
                MpcStatus::Solved
            }
        })
        .collect();
    let mut c =
        Controller::<NJ, Mock>::predictive(&model(), config("c_runner_sea"), Mock::new(statuses))
            .unwrap();
    let l = leg(0.3, -0.6);
    let q0 = [l[0], l[1], l[2], l[0], l[1], l[2]];
    let feet = standing_feet();
    let mut schedule = vec![ContactMode::Balancing; N * 2];
    for s in 5..N {
        schedule[2 * s + 1] = ContactMode::Interaction;
    }
    let before = allocations();
    let mut fallbacks = 0;
    for k in 0..3000 {
        let s = (k as f64 * 7e-3).sin();
        let mut meas = at_rest([0.01 * s, 0.78, 0.0], q0);
        meas.q_dot = [0.2 * s; NJ];
        let r = Reference {
            balance: hold([0.02 * s, 0.74], 0.0),
            feet: &feet,
            schedule: Some(&schedule),
        };
        let cmd = c.tick(&meas, &r).unwrap();
        if matches!(cmd.status.distribution, DistributionStatus::Fallback { .. }) {
            fallbacks += 1;
        }
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "predictive ticks allocated {} times",
        after - before
    );
    assert_eq!(fallbacks, 1000);
}
