//! ES-pi / VES-pi: parameter and input validation, state integrity on errors, saturation, the
//! exact VES-pi state propagation and the multi-joint wrapper (C-Runner numbers).
#![allow(non_snake_case)]

use mpc_runtime::joint_control::{
    ActuatorType, EsPi, JointControlError, JointController, JointControllers, JointError,
    JointMeasurement, JointParams, TorqueReference, VesPi,
};

const B: f64 = 1.62;
const K: f64 = 480.0;
const D_VEA: f64 = 5.0;
const DT: f64 = 1e-3;

fn sea() -> JointParams {
    JointParams::series_elastic(B, K)
}

fn vea() -> JointParams {
    JointParams::visco_elastic(B, K, D_VEA)
}

fn meas() -> JointMeasurement {
    JointMeasurement {
        theta: 0.15,
        theta_dot: -0.3,
        q: 0.05,
        q_dot: 0.2,
    }
}

fn reference() -> TorqueReference {
    TorqueReference {
        tau_d: 40.0,
        tau_d_dot: 120.0,
        tau_d_ddot: -900.0,
    }
}

fn is_invalid_parameter(r: Result<JointController, JointControlError>, name: &str) -> bool {
    matches!(r, Err(JointControlError::InvalidParameter { name: n, .. }) if n.starts_with(name))
}

#[test]
fn rejects_bad_parameters() {
    for base in [sea(), vea()] {
        for v in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            assert!(is_invalid_parameter(
                JointController::new(&JointParams { B: v, ..base }),
                "B"
            ));
            assert!(is_invalid_parameter(
                JointController::new(&JointParams { K: v, ..base }),
                "K"
            ));
            assert!(is_invalid_parameter(
                JointController::new(&base.with_torque_limit(v)),
                "tau_m_max"
            ));
        }
        for xi in [-0.1, f64::NAN, f64::INFINITY] {
            assert!(is_invalid_parameter(
                JointController::new(&base.with_xi(xi)),
                "xi"
            ));
        }
        let D_nan = JointParams {
            D: f64::NAN,
            ..base
        };
        assert!(is_invalid_parameter(JointController::new(&D_nan), "D"));
        assert!(JointController::new(&base).is_ok());
        assert!(JointController::new(&base.with_xi(0.0).with_torque_limit(400.0)).is_ok());
    }
    for D in [1e-3, 5.0, -1.0] {
        assert!(is_invalid_parameter(
            JointController::new(&JointParams { D, ..sea() }),
            "D"
        ));
    }
    for D in [0.0, -5.0] {
        assert!(is_invalid_parameter(
            JointController::new(&JointParams { D, ..vea() }),
            "D"
        ));
    }
    assert_eq!(
        EsPi::new(&vea()),
        Err(JointControlError::WrongActuator {
            expected: ActuatorType::SeriesElastic,
            got: ActuatorType::ViscoElastic
        })
    );
    assert_eq!(
        VesPi::new(&sea()),
        Err(JointControlError::WrongActuator {
            expected: ActuatorType::ViscoElastic,
            got: ActuatorType::SeriesElastic
        })
    );
}

#[test]
fn motor_damping_gives_the_damping_ratio_of_the_clamped_eta_dynamics() {
    // 2 sqrt(K B) = 2 sqrt(777.6) = 55.7709...
    let critical = 2.0 * (480.0f64 * 1.62).sqrt();
    assert!((critical - 55.770960).abs() < 1e-5);
    let es = JointController::new(&sea()).unwrap();
    assert!((es.D_eta() - 0.7 * critical).abs() < 1e-12);
    let ves = JointController::new(&vea()).unwrap();
    assert!((ves.D_eta() - (0.7 * critical - 5.0)).abs() < 1e-12);
    // A damper stronger than the target ratio needs no motor damping.
    let strong = JointController::new(&JointParams::visco_elastic(B, K, 50.0)).unwrap();
    assert_eq!(strong.D_eta(), 0.0);
}

fn corrupted_measurements() -> Vec<(&'static str, JointMeasurement)> {
    let mut out = Vec::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let m = meas();
        out.push(("theta", JointMeasurement { theta: bad, ..m }));
        out.push((
            "theta_dot",
            JointMeasurement {
                theta_dot: bad,
                ..m
            },
        ));
        out.push(("q", JointMeasurement { q: bad, ..m }));
        out.push(("q_dot", JointMeasurement { q_dot: bad, ..m }));
    }
    out
}

fn corrupted_references(with_ddot: bool) -> Vec<(&'static str, TorqueReference)> {
    let mut out = Vec::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let r = reference();
        out.push(("tau_d", TorqueReference { tau_d: bad, ..r }));
        out.push((
            "tau_d_dot",
            TorqueReference {
                tau_d_dot: bad,
                ..r
            },
        ));
        if with_ddot {
            out.push((
                "tau_d_ddot",
                TorqueReference {
                    tau_d_ddot: bad,
                    ..r
                },
            ));
        }
    }
    out
}

/// Runs a few good updates, then bad input, then compares the next good update with a twin
/// that never saw the bad input.
fn check_rejection_keeps_state(params: &JointParams) {
    let mut c = JointController::new(params).unwrap();
    let mut twin = c;
    for k in 0..3 {
        let r = TorqueReference {
            tau_d: 10.0 * k as f64,
            ..reference()
        };
        assert_eq!(c.update(DT, &meas(), &r), twin.update(DT, &meas(), &r));
    }
    let with_ddot = params.actuator == ActuatorType::SeriesElastic;
    for (name, m) in corrupted_measurements() {
        assert_eq!(
            c.update(DT, &m, &reference()),
            Err(JointControlError::NonFiniteInput { name })
        );
        assert_eq!(
            c.reset(&m, &reference()),
            Err(JointControlError::NonFiniteInput { name })
        );
    }
    for (name, r) in corrupted_references(with_ddot) {
        assert_eq!(
            c.update(DT, &meas(), &r),
            Err(JointControlError::NonFiniteInput { name })
        );
    }
    for dt in [0.0, -DT, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            c.update(dt, &meas(), &reference()),
            Err(JointControlError::InvalidTimeStep { .. })
        ));
    }
    // Finite but huge: the torque overflows.
    let huge = TorqueReference {
        tau_d: f64::MAX,
        tau_d_dot: f64::MAX,
        tau_d_ddot: f64::MAX,
    };
    assert_eq!(
        c.update(DT, &meas(), &huge),
        Err(JointControlError::NonFiniteOutput)
    );
    let next = c.update(DT, &meas(), &reference()).unwrap();
    assert_eq!(next, twin.update(DT, &meas(), &reference()).unwrap());
    assert!(next.tau_m.is_finite());
}

#[test]
fn rejects_non_finite_input_and_keeps_its_state() {
    check_rejection_keeps_state(&sea());
    check_rejection_keeps_state(&vea());
}

#[test]
fn ves_pi_ignores_the_second_derivative_it_does_not_need() {
    let mut a = VesPi::new(&vea()).unwrap();
    let mut b = a;
    let r = reference();
    let r_nan = TorqueReference {
        tau_d_ddot: f64::NAN,
        ..r
    };
    for _ in 0..3 {
        assert_eq!(a.update(DT, &meas(), &r), b.update(DT, &meas(), &r_nan));
    }
}

#[test]
fn saturation_clamps_and_reports() {
    for base in [sea(), vea()] {
        let limit = 10.0;
        let mut free = JointController::new(&base).unwrap();
        let mut limited = JointController::new(&base.with_torque_limit(limit)).unwrap();
        for tau_d in [40.0, -40.0, 3.0] {
            let r = TorqueReference {
                tau_d,
                tau_d_dot: 0.0,
                tau_d_ddot: 0.0,
            };
            let m = JointMeasurement {
                theta_dot: 0.0,
                ..meas()
            };
            let f = free.update(DT, &m, &r).unwrap();
            let l = limited.update(DT, &m, &r).unwrap();
            assert_eq!(l.saturated, f.tau_m.abs() > limit);
            assert_eq!(l.tau_m, f.tau_m.clamp(-limit, limit));
            assert_eq!((l.eta, l.eta_dot), (f.eta, f.eta_dot));
            assert!(!f.saturated);
        }
    }
}

#[test]
fn es_pi_output_matches_eq_17_and_37() {
    let es = EsPi::new(&sea()).unwrap();
    let (m, r) = (meas(), reference());
    let out = es.evaluate(&m, &r).unwrap();
    let eta = m.theta - r.tau_d / K;
    let eta_dot = m.theta_dot - r.tau_d_dot / K;
    let tau_m = B / K * r.tau_d_ddot + r.tau_d - es.D_eta() * eta_dot;
    assert!((out.eta - eta).abs() < 1e-15);
    assert!((out.eta_dot - eta_dot).abs() < 1e-15);
    assert!((out.tau_m - tau_m).abs() < 1e-12);
}

/// Exact `delta = theta - eta` for `D delta' = u0 + s t - K delta` from `delta0`.
fn exact_delta(t: f64, u0: f64, s: f64, delta0: f64) -> f64 {
    let particular = |t: f64| (u0 + s * t - D_VEA * s / K) / K;
    particular(t) + (delta0 - particular(0.0)) * (-K * t / D_VEA).exp()
}

#[test]
fn ves_pi_state_propagation_is_exact_for_a_linear_reference() {
    let mut c = VesPi::new(&vea()).unwrap();
    let (u0, s) = (10.0, 200.0);
    // Start at rest (tau_d' = 0), then ramp: a transient with time constant D / K.
    let start = TorqueReference {
        tau_d: u0,
        tau_d_dot: 0.0,
        tau_d_ddot: 0.0,
    };
    c.reset(&meas(), &start).unwrap();
    let delta0 = u0 / K;
    assert_eq!(c.delta(), Some(delta0));
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    // Irregular steps, from much shorter to much longer than D / K ~ 10 ms.
    for k in 0..200 {
        let dt = [1e-4, 1e-3, 3e-3, 2e-2, 0.5][k % 5];
        t += dt;
        let r = TorqueReference {
            tau_d: u0 + s * t,
            tau_d_dot: s,
            tau_d_ddot: 0.0,
        };
        let m = JointMeasurement {
            theta: 0.3,
            ..meas()
        };
        let out = c.update(dt, &m, &r).unwrap();
        let exact = exact_delta(t, u0, s, delta0);
        worst = worst.max((c.delta().unwrap() - exact).abs() / exact.abs());
        assert!((m.theta - out.eta - c.delta().unwrap()).abs() < 1e-15);
        // eq. 16: K (theta - eta) + D (theta' - eta') = tau_d
        let tau_check = K * (m.theta - out.eta) + D_VEA * (m.theta_dot - out.eta_dot);
        assert!((tau_check - r.tau_d).abs() < 1e-9 * r.tau_d.abs());
    }
    println!("worst relative delta error {worst:e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn first_update_without_reset_starts_consistently() {
    let mut c = VesPi::new(&vea()).unwrap();
    assert_eq!(c.delta(), None);
    let (m, r) = (meas(), reference());
    let out = c.update(DT, &m, &r).unwrap();
    let delta = (r.tau_d - D_VEA / K * r.tau_d_dot) / K;
    assert!((c.delta().unwrap() - delta).abs() < 1e-15);
    // theta' - eta' = tau_d' / K as for ES-pi
    assert!((m.theta_dot - out.eta_dot - r.tau_d_dot / K).abs() < 1e-12);
}

#[test]
fn multi_joint_wrapper_matches_single_joints_and_is_atomic_on_error() {
    let params = [sea(), vea(), sea().with_xi(0.3)];
    let mut all = JointControllers::<3>::new(&params).unwrap();
    let mut single = params.map(|p| JointController::new(&p).unwrap());
    let m = [meas(), JointMeasurement { q: 0.4, ..meas() }, meas()];
    let mut r = [reference(); 3];
    for k in 0..5 {
        r[1].tau_d = -30.0 + k as f64;
        let out = all.update(DT, &m, &r).unwrap();
        for j in 0..3 {
            assert_eq!(out[j], single[j].update(DT, &m[j], &r[j]).unwrap());
        }
    }
    let before = all;
    let mut bad = m;
    bad[2].q_dot = f64::NAN;
    assert_eq!(
        all.update(DT, &bad, &r),
        Err(JointError {
            joint: 2,
            error: JointControlError::NonFiniteInput { name: "q_dot" }
        })
    );
    assert_eq!(all, before);
    let mut bad_params = params;
    bad_params[1].D = 0.0;
    assert!(matches!(
        JointControllers::<3>::new(&bad_params),
        Err(JointError { joint: 1, .. })
    ));
    assert!(JointControllers::<0>::new(&[]).is_ok());
}

#[test]
fn ves_pi_law_equals_eq_12_for_constant_damping_and_a_linear_spring() {
    // eq. 12 with D' = 0 and local stiffness kappa = K, tau_hat of eq. 13:
    // tau_m = B D^-1 (-D q'' + K (eta' - q')) + B D^-1 tau_hat' + tau_d - D_eta eta',
    // tau_hat' = D q'' - K (theta' - q') + tau_d'. The link acceleration q'' must cancel.
    let mut c = VesPi::new(&vea()).unwrap();
    let D = D_VEA;
    for k in 0..4 {
        let m = JointMeasurement {
            theta: 0.1 * k as f64,
            theta_dot: 1.5 - k as f64,
            q: -0.2,
            q_dot: 0.3 * k as f64,
        };
        let r = TorqueReference {
            tau_d: 25.0 - 10.0 * k as f64,
            tau_d_dot: 300.0 * (k as f64 - 1.5),
            tau_d_ddot: 0.0,
        };
        let out = c.update(DT, &m, &r).unwrap();
        for q_ddot in [-50.0, 0.0, 80.0] {
            let tau_hat_dot = D * q_ddot - K * (m.theta_dot - m.q_dot) + r.tau_d_dot;
            let eq12 =
                B / D * (-D * q_ddot + K * (out.eta_dot - m.q_dot)) + B / D * tau_hat_dot + r.tau_d
                    - c.D_eta() * out.eta_dot;
            assert!(
                (out.tau_m - eq12).abs() < 1e-9 * eq12.abs().max(1.0),
                "{k} {q_ddot}"
            );
        }
    }
}
