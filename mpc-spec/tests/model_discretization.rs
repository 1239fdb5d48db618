//! The ZOH discretization (eq. 23-25) against the closed-form per-joint solution and against
//! fine-step RK4 integration of the continuous model.
#![allow(non_snake_case)]

use mpc_spec::Spec;
use mpc_spec::model::ActuatorModel;
use nalgebra::{DMatrix, DVector};
use serde_json::json;

/// Joints (B, K, D): series-elastic (D = 0), underdamped, critically damped (D = 2 sqrt(K B)),
/// overdamped.
const JOINTS: [(f64, f64, f64); 4] = [
    (1.62, 480.0, 0.0),
    (1.62, 480.0, 10.0),
    (1.0, 400.0, 40.0),
    (0.5, 100.0, 50.0),
];

fn spec(dt: f64) -> Spec {
    let joints: Vec<_> = JOINTS
        .iter()
        .enumerate()
        .map(|(i, &(b, k, d))| {
            json!({"name": format!("j{i}"),
                "actuator": if d > 0.0 { "visco_elastic" } else { "series_elastic" },
                "motor_inertia": b, "stiffness": k, "damping": d,
                "motor_torque_max": 100.0, "motor_velocity_max": 5.0, "spring_torque_max": 50.0})
        })
        .collect();
    let s = json!({
        "name": "model_test", "horizon": {"steps": 4, "dt": dt}, "base_dofs": 3, "wrench_dim": 3,
        "joints": joints, "contacts": [],
        "cost": {"task": {"com": [1.0, 1.0, 1.0], "interaction": 1.0},
                 "regularization": {"motor_torque": 1e-4, "motor_torque_rate": 0.0, "motor_velocity": 0.0},
                 "jacobian_damping": 0.0},
        "constraints": {"motor_torque": "hard", "motor_velocity": "soft", "contact": "soft", "soft_weight": 1e4}
    });
    Spec::parse(&s.to_string()).unwrap()
}

/// Homogeneous transition matrix of b x'' + d x' + k x = 0 over t, in closed form.
/// alpha = d / 2b, w0^2 = k / b; the three damping regimes (D = 0 is the undamped case of the
/// first).
fn phi(b: f64, k: f64, d: f64, t: f64) -> [[f64; 2]; 2] {
    let alpha = d / (2.0 * b);
    let w0sq = k / b;
    let disc = w0sq - alpha * alpha;
    let e = (-alpha * t).exp();
    if disc.abs() < 1e-12 * w0sq {
        // critically damped
        [
            [e * (1.0 + alpha * t), e * t],
            [-e * alpha * alpha * t, e * (1.0 - alpha * t)],
        ]
    } else if disc > 0.0 {
        let wd = disc.sqrt();
        let (s, c) = (wd * t).sin_cos();
        [
            [e * (c + alpha / wd * s), e * s / wd],
            [-e * w0sq / wd * s, e * (c - alpha / wd * s)],
        ]
    } else {
        let beta = (-disc).sqrt();
        let (s, c) = ((beta * t).sinh(), (beta * t).cosh());
        [
            [e * (c + alpha / beta * s), e * s / beta],
            [-e * w0sq / beta * s, e * (c - alpha / beta * s)],
        ]
    }
}

/// With u, q, q_dot constant the equilibrium is theta* = (u + k q + d q_dot) / k, so
/// Theta(t) = Phi Theta0 + (I - Phi) [theta*; 0]: B_d = (I - Phi) [1/k; 0] and
/// E_d = (I - Phi) [[1, d/k]; [0, 0]] per joint.
#[test]
fn zoh_matches_closed_form_per_joint() {
    for dt in [0.001, 0.01, 0.05] {
        let model = ActuatorModel::of(&spec(dt)).unwrap();
        let disc = model.discretize(dt).unwrap();
        let n = JOINTS.len();
        let mut A = DMatrix::zeros(2 * n, 2 * n);
        let mut B = DMatrix::zeros(2 * n, n);
        let mut E = DMatrix::zeros(2 * n, 2 * n);
        for (i, &(b, k, d)) in JOINTS.iter().enumerate() {
            let p = phi(b, k, d, dt);
            let idx = [i, n + i];
            for r in 0..2 {
                for c in 0..2 {
                    A[(idx[r], idx[c])] = p[r][c];
                }
                let ip0 = if r == 0 { 1.0 } else { 0.0 } - p[r][0];
                B[(idx[r], i)] = ip0 / k;
                E[(idx[r], i)] = ip0;
                E[(idx[r], n + i)] = ip0 * d / k;
            }
        }
        let err = |X: &DMatrix<f64>, Y: &DMatrix<f64>| (X - Y).abs().max() / (1.0 + Y.abs().max());
        assert!(
            err(&disc.A_d, &A) < 1e-12,
            "dt {dt}: A_d off by {}",
            err(&disc.A_d, &A)
        );
        assert!(
            err(&disc.B_d, &B) < 1e-12,
            "dt {dt}: B_d off by {}",
            err(&disc.B_d, &B)
        );
        assert!(
            err(&disc.E_d, &E) < 1e-12,
            "dt {dt}: E_d off by {}",
            err(&disc.E_d, &E)
        );
    }
}

fn rk4(
    model: &ActuatorModel,
    x0: &DVector<f64>,
    u: &DVector<f64>,
    Q: &DVector<f64>,
    t: f64,
    steps: usize,
) -> DVector<f64> {
    let h = t / steps as f64;
    let f = |x: &DVector<f64>| model.derivative(x, u, Q);
    let mut x = x0.clone();
    for _ in 0..steps {
        let k1 = f(&x);
        let k2 = f(&(&x + &k1 * (h / 2.0)));
        let k3 = f(&(&x + &k2 * (h / 2.0)));
        let k4 = f(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[test]
fn zoh_matches_fine_rk4_with_constant_input_and_Q() {
    let dt = 0.01;
    let model = ActuatorModel::of(&spec(dt)).unwrap();
    let disc = model.discretize(dt).unwrap();
    let n = JOINTS.len();
    let x0 = DVector::from_fn(2 * n, |i, _| {
        0.1 * (i as f64 + 1.0).sin() + if i >= n { 2.0 } else { 0.3 }
    });
    let u = DVector::from_fn(n, |i, _| 40.0 * (1.7 * i as f64).cos());
    let Q = DVector::from_fn(2 * n, |i, _| {
        0.2 * (0.9 * i as f64).cos() - if i >= n { 0.5 } else { 0.0 }
    });
    let exact = rk4(&model, &x0, &u, &Q, dt, 4000);
    let zoh = disc.step(&x0, &u, &Q);
    let err = (&zoh - &exact).abs().max() / (1.0 + exact.abs().max());
    assert!(err < 1e-12, "ZOH vs RK4 differ by {err:e}");
    // Over several intervals with the same input: still the same trajectory.
    let mut x = x0.clone();
    for _ in 0..5 {
        x = disc.step(&x, &u, &Q);
    }
    let exact5 = rk4(&model, &x0, &u, &Q, 5.0 * dt, 20000);
    let err5 = (&x - &exact5).abs().max() / (1.0 + exact5.abs().max());
    assert!(err5 < 1e-11, "5 steps: ZOH vs RK4 differ by {err5:e}");
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    let mut s = spec(0.01);
    s.joints[2].motor_inertia = 0.0;
    s.joints[1].damping = f64::NAN;
    let errs = ActuatorModel::of(&s).unwrap_err();
    let paths: Vec<_> = errs.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(paths, ["joints[1].damping", "joints[2].motor_inertia"]);
    let model = ActuatorModel::of(&spec(0.01)).unwrap();
    assert_eq!(model.discretize(-1.0).unwrap_err().path, "horizon.dt");
    assert!(model.discretize(f64::INFINITY).is_err());
}
