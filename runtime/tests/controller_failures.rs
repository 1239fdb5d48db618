//! Bad input, singular configurations and a failing QP: errors with the documented safe
//! command or fallback, never a panic or a non-finite torque.
#![allow(non_snake_case)]
use crate::controller_support;

use controller_support::*;
use mpc_runtime::controller::{
    Command, Controller, DistributionStatus, Failure, Measurement, Reference, TickErrorKind,
};
use mpc_runtime::qp::Status;

fn standing_q() -> [f64; NJ] {
    let l = leg(0.3, -0.6);
    [l[0], l[1], l[2], l[0], l[1], l[2]]
}

/// A controller that has run a few nominal ticks; returns it with the last command.
fn warmed_up(max_iter: usize) -> (Controller<NJ>, Measurement<NJ>, Command<NJ>) {
    let mut cfg = config("c_runner_sea");
    cfg.max_iter = max_iter;
    let mut c = Controller::<NJ>::instantaneous(&model(), cfg).unwrap();
    let mut meas = at_rest([0.0, 0.78, 0.0], standing_q());
    meas.theta_dot = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2];
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.05, 0.75], 0.0),
        feet: &feet,
        schedule: None,
    };
    let mut last = None;
    for _ in 0..3 {
        last = Some(c.tick(&meas, &r).unwrap());
    }
    (c, meas, last.unwrap())
}

fn safe_expected(c: &Controller<NJ>, last: &Command<NJ>, theta_dot: &[f64; NJ]) -> [f64; NJ] {
    core::array::from_fn(|j| {
        let D_eta = c.config().joints[j].params.motor_damping();
        let max = c.config().joints[j].params.tau_m_max.unwrap();
        let d = if theta_dot[j].is_finite() {
            D_eta * theta_dot[j]
        } else {
            0.0
        };
        (last.tau_m[j] - d).clamp(-max, max)
    })
}

#[test]
fn non_finite_measurements_give_the_safe_command() {
    let (mut c, meas, last) = warmed_up(100);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.05, 0.75], 0.0),
        feet: &feet,
        schedule: None,
    };
    let mut cases = vec![];
    for (field, value) in [
        ("q", f64::NAN),
        ("theta", f64::INFINITY),
        ("theta_dot", f64::NAN),
    ] {
        let mut m = meas;
        match field {
            "q" => m.q[2] = value,
            "theta" => m.theta[4] = value,
            _ => m.theta_dot[1] = value,
        }
        cases.push((field, m));
    }
    let mut m = meas;
    m.base_velocity[0] = f64::NEG_INFINITY;
    cases.push(("base_velocity", m));
    for (field, m) in cases {
        let e = c.tick(&m, &r).unwrap_err();
        match &e.kind {
            TickErrorKind::NonFiniteMeasurement { field: f, .. } => assert_eq!(*f, field),
            other => panic!("{field}: {other:?}"),
        }
        let expected = safe_expected(&c, &last, &m.theta_dot);
        for j in 0..NJ {
            assert!(e.command.tau_m[j].is_finite());
            assert!(
                (e.command.tau_m[j] - expected[j]).abs() < 1e-12,
                "{field} joint {j}"
            );
        }
        assert_eq!(e.command.status.distribution, DistributionStatus::NotRun);
    }
    // The damping term really acts (theta_dot != 0) and the controller recovers.
    assert!((safe_expected(&c, &last, &meas.theta_dot)[0] - last.tau_m[0]).abs() > 1e-3);
    let ok = c.tick(&meas, &r).unwrap();
    for j in 0..NJ {
        assert!((ok.tau_m[j] - last.tau_m[j]).abs() < 1e-6 * (1.0 + last.tau_m[j].abs()));
    }
}

#[test]
fn huge_or_invalid_input_is_an_error_never_a_non_finite_torque() {
    let (mut c, meas, last) = warmed_up(100);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.05, 0.75], 0.0),
        feet: &feet,
        schedule: None,
    };
    // Finite but absurd velocities overflow downstream.
    let mut m = meas;
    m.base_velocity = [1e300, -1e300, 1e300];
    m.q_dot = [1e300; NJ];
    let e = c.tick(&m, &r).unwrap_err();
    assert!(
        e.command.tau_m.iter().all(|t| t.is_finite()),
        "{:?}",
        e.kind
    );
    assert_eq!(e.command.tau_m, safe_expected(&c, &last, &m.theta_dot));
    // A non-finite goal, a wrong number of foot references.
    let mut bad = r;
    bad.balance.com[0] = f64::NAN;
    let e = c.tick(&meas, &bad).unwrap_err();
    assert!(matches!(e.kind, TickErrorKind::InvalidReference(_)));
    let one = [feet[0]];
    let e = c.tick(&meas, &Reference { feet: &one, ..r }).unwrap_err();
    assert!(matches!(e.kind, TickErrorKind::InvalidReference(_)));
    assert!(e.command.tau_m.iter().all(|t| t.is_finite()));
}

#[test]
fn singular_configuration_gives_finite_torques_and_is_flagged() {
    let mut c = Controller::<NJ>::instantaneous(&model(), config("c_runner_vea")).unwrap();
    // Straight legs: J_C,i,l loses rank (knee singularity).
    let meas = at_rest([0.0, 0.86, 0.0], [0.0; NJ]);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.1, 0.8], 0.1),
        feet: &feet,
        schedule: None,
    };
    let cmd = c.tick(&meas, &r).unwrap();
    assert!(cmd.status.singular);
    assert!(cmd.tau_m.iter().chain(&cmd.tau_d).all(|t| t.is_finite()));
    let bent = c
        .tick(&at_rest([0.0, 0.78, 0.0], standing_q()), &r)
        .unwrap();
    assert!(!bent.status.singular);
}

#[test]
fn qp_iteration_cap_holds_the_last_torque_reference() {
    // A cap of one working-set change: a goal far outside the support needs more.
    let (mut c, meas, last) = warmed_up(1);
    assert!(matches!(
        last.status.distribution,
        DistributionStatus::Solved { .. }
    ));
    let feet = standing_feet();
    let far = Reference {
        balance: hold([1.5, 0.5], 0.4),
        feet: &feet,
        schedule: None,
    };
    let cmd = c.tick(&meas, &far).unwrap();
    assert_eq!(
        cmd.status.distribution,
        DistributionStatus::Fallback {
            failure: Failure::Qp(Status::MaxIterations),
            stage: 0
        }
    );
    assert_eq!(cmd.tau_d, last.tau_d);
    let cfg = c.config();
    for j in 0..NJ {
        let max = cfg.joints[j].params.tau_m_max.unwrap();
        assert!(cmd.tau_m[j].is_finite() && cmd.tau_m[j].abs() <= max);
    }
    // With a generous cap the same goal is solved and respects eq. 3.
    let (mut c2, _, _) = warmed_up(100);
    let cmd2 = c2.tick(&meas, &far).unwrap();
    assert!(matches!(
        cmd2.status.distribution,
        DistributionStatus::Solved { .. }
    ));
    let W = c2.contact_wrenches();
    for i in 0..2 {
        assert!(violation(&W[3 * i..3 * i + 3], &cfg.contacts[i].limits) <= 1e-6);
    }
}

#[test]
fn configuration_errors_are_reported() {
    let model = model();
    let mut cfg = config("c_runner_sea");
    cfg.joints[0].params.tau_m_max = None;
    assert!(Controller::<NJ>::instantaneous(&model, cfg).is_err());
    let mut cfg = config("c_runner_sea");
    cfg.contacts[0].frame = "no_such_frame".into();
    assert!(Controller::<NJ>::instantaneous(&model, cfg).is_err());
    let mut cfg = config("c_runner_sea");
    cfg.joints.swap(0, 1);
    assert!(Controller::<NJ>::instantaneous(&model, cfg).is_err());
    let cfg = config("c_runner_sea");
    assert!(Controller::<5>::instantaneous(&model, cfg).is_err());
}
