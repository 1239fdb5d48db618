//! ES-pi / VES-pi in closed loop with the true actuator dynamics (eq. 4-5), C-Runner numbers.
//! The plant is integrated with fixed-step RK4 (h = 1e-4 s). The control law is either
//! evaluated inside the ODE right-hand side ("continuous", tests the law itself) or updated at
//! 1 kHz with zero-order hold ("zoh", tests the sampled controller).
#![allow(non_snake_case)]

use mpc_runtime::joint_control::{
    EtaDamping, JointController, JointMeasurement, JointOutput, JointParams, TorqueReference,
};

const B: f64 = 1.62;
const K: f64 = 480.0;
const D_VEA: f64 = 5.0;
const H: f64 = 1e-4;
const DT_CONTROL: f64 = 1e-3;
const SUBSTEPS: usize = 10;

/// `offset + rate t + sum a sin(w t + p)` with exact derivatives.
#[derive(Clone, Copy)]
struct Signal<const L: usize> {
    offset: f64,
    rate: f64,
    terms: [(f64, f64, f64); L],
}

impl<const L: usize> Signal<L> {
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        let mut v = (self.offset + self.rate * t, self.rate, 0.0);
        for &(a, w, p) in &self.terms {
            let (s, c) = (w * t + p).sin_cos();
            v.0 += a * s;
            v.1 += a * w * c;
            v.2 -= a * w * w * s;
        }
        v
    }
}

fn clamped(q: f64) -> Signal<0> {
    Signal {
        rate: 0.0,
        offset: q,
        terms: [],
    }
}

fn smooth_torque() -> Signal<3> {
    use core::f64::consts::TAU;
    Signal {
        rate: 0.0,
        offset: 20.0,
        terms: [
            (40.0, TAU * 1.1, 0.0),
            (10.0, TAU * 3.7, 1.0),
            (5.0, TAU * 0.4, -0.5),
        ],
    }
}

fn constant_torque(tau: f64) -> Signal<0> {
    Signal {
        rate: 0.0,
        offset: tau,
        terms: [],
    }
}

fn rk4<const M: usize>(
    f: &impl Fn(f64, &[f64; M]) -> [f64; M],
    t: f64,
    y: &[f64; M],
    h: f64,
) -> [f64; M] {
    let add = |a: &[f64; M], b: &[f64; M], s: f64| core::array::from_fn(|i| a[i] + s * b[i]);
    let k1 = f(t, y);
    let k2 = f(t + h / 2.0, &add(y, &k1, h / 2.0));
    let k3 = f(t + h / 2.0, &add(y, &k2, h / 2.0));
    let k4 = f(t + h, &add(y, &k3, h));
    core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Mode {
    Continuous,
    Zoh,
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    /// Realized joint torque minus `tau_d`.
    torque_error: f64,
    /// `1/2 B eta'^2 + 1/2 K (eta - q)^2` with the ideal (continuous) `eta`.
    S: f64,
    /// Integral of port power minus dissipation.
    W: f64,
    /// Integral of |port power| plus dissipation (scale of the balance).
    scale: f64,
    /// The ideal (continuous) `eta`, `eta'`.
    eta: f64,
    eta_dot: f64,
}

/// The continuous-time law: returns the output (with the ideal `eta`, `eta'`).
fn ideal_law(
    c: &JointController,
    eta_state: f64,
    meas: &JointMeasurement,
    r: &TorqueReference,
) -> JointOutput {
    match c {
        JointController::Es(es) => es.evaluate(meas, r).expect("ES-pi law"),
        JointController::Ves(ves) => ves.evaluate(eta_state, meas, r).expect("VES-pi law"),
    }
}

/// Simulates from a start with `eta(0) - q(0) = x0`, `eta'(0) = v0` (both 0: consistent).
/// State: theta, theta', ideal eta (VES-pi), W, scale.
fn simulate<const LQ: usize, const LT: usize>(
    params: &JointParams,
    q_sig: &Signal<LQ>,
    tau_sig: &Signal<LT>,
    x0: f64,
    v0: f64,
    T: f64,
    mode: Mode,
) -> Vec<Sample> {
    let mut ctrl = JointController::new(params).expect("valid parameters");
    // Stateless use only (`evaluate`): the ideal law for the continuous mode and for `eta`.
    let law = ctrl;
    let D = params.D;
    let D_eta = ctrl.D_eta();
    let reference = |t: f64| {
        let (tau_d, tau_d_dot, tau_d_ddot) = tau_sig.eval(t);
        TorqueReference {
            tau_d,
            tau_d_dot,
            tau_d_ddot,
        }
    };
    let measurement = |t: f64, y: &[f64; 5]| {
        let (q, q_dot, _) = q_sig.eval(t);
        JointMeasurement {
            theta: y[0],
            theta_dot: y[1],
            q,
            q_dot,
        }
    };
    let (q0, _, _) = q_sig.eval(0.0);
    let r0 = reference(0.0);
    // Both controllers start with theta - eta = (tau_d - D tau_d' / K) / K and
    // theta' - eta' = tau_d' / K (D = 0 for ES-pi).
    let theta0 = q0 + x0 + (r0.tau_d - D * r0.tau_d_dot / K) / K;
    let theta_dot0 = v0 + r0.tau_d_dot / K;
    let mut y = [theta0, theta_dot0, q0 + x0, 0.0, 0.0];
    // The first zoh update at t = 0 initializes the controller consistently by itself.

    // Right-hand side; `held` is the zero-order-hold torque, `None` evaluates the law.
    let rhs = |held: Option<f64>| {
        let law = &law;
        move |t: f64, y: &[f64; 5]| -> [f64; 5] {
            let meas = measurement(t, y);
            let r = reference(t);
            let out = ideal_law(law, y[2], &meas, &r);
            let tau_m = held.unwrap_or(out.tau_m);
            let tau = K * (meas.theta - meas.q) + D * (meas.theta_dot - meas.q_dot);
            let port = -meas.q_dot * (tau - r.tau_d);
            let diss = D_eta * out.eta_dot * out.eta_dot + D * (out.eta_dot - meas.q_dot).powi(2);
            let eta_dot_state = if D > 0.0 { out.eta_dot } else { 0.0 };
            [
                y[1],
                (tau_m - tau) / B,
                eta_dot_state,
                port - diss,
                port.abs() + diss,
            ]
        }
    };
    let sample = |t: f64, y: &[f64; 5]| {
        let meas = measurement(t, y);
        let r = reference(t);
        let out = ideal_law(&law, y[2], &meas, &r);
        let tau = K * (meas.theta - meas.q) + D * (meas.theta_dot - meas.q_dot);
        Sample {
            t,
            torque_error: tau - r.tau_d,
            S: 0.5 * B * out.eta_dot.powi(2) + 0.5 * K * (out.eta - meas.q).powi(2),
            W: y[3],
            scale: y[4],
            eta: out.eta,
            eta_dot: out.eta_dot,
        }
    };

    let ticks = (T / DT_CONTROL).round() as usize;
    let mut samples = Vec::with_capacity(ticks * SUBSTEPS + 1);
    samples.push(sample(0.0, &y));
    let mut t = 0.0;
    for _ in 0..ticks {
        let held = match mode {
            Mode::Continuous => None,
            Mode::Zoh => {
                let out = ctrl
                    .update(DT_CONTROL, &measurement(t, &y), &reference(t))
                    .expect("update");
                Some(out.tau_m)
            }
        };
        let f = rhs(held);
        for _ in 0..SUBSTEPS {
            y = rk4(&f, t, &y, H);
            t += H;
            samples.push(sample(t, &y));
        }
    }
    samples
}

fn max_abs_torque_error(samples: &[Sample]) -> f64 {
    samples
        .iter()
        .map(|s| s.torque_error.abs())
        .fold(0.0, f64::max)
}

fn sea() -> JointParams {
    JointParams::series_elastic(B, K)
}

fn vea() -> JointParams {
    JointParams::visco_elastic(B, K, D_VEA)
}

#[test]
fn clamped_link_tracks_smooth_torque_exactly_with_the_continuous_law() {
    for params in [sea(), vea()] {
        let s = simulate(
            &params,
            &clamped(0.1),
            &smooth_torque(),
            0.0,
            0.0,
            2.0,
            Mode::Continuous,
        );
        let err = max_abs_torque_error(&s);
        println!(
            "{:?} continuous: max |tau - tau_d| = {err:e}",
            params.actuator
        );
        assert!(err < 1e-6, "{:?}: {err}", params.actuator);
    }
}

#[test]
fn clamped_link_tracks_smooth_torque_at_1khz_zoh() {
    for params in [sea(), vea()] {
        let s = simulate(
            &params,
            &clamped(0.1),
            &smooth_torque(),
            0.0,
            0.0,
            2.0,
            Mode::Zoh,
        );
        let err = max_abs_torque_error(&s);
        println!("{:?} zoh: max |tau - tau_d| = {err:e}", params.actuator);
        // Holding tau_m over a period delays the torque by about dt/2.
        let bound = 0.5 * DT_CONTROL * max_torque_rate();
        assert!(err < bound, "{:?}: {err} >= {bound}", params.actuator);
    }
}

/// `max |tau_d'|` of [`smooth_torque`] (all sines in phase).
fn max_torque_rate() -> f64 {
    smooth_torque().terms.iter().map(|(a, w, _)| a * w).sum()
}

/// Natural frequency and damping ratio of a decaying oscillation `A e^(-s t) cos(w_d t + p)`:
/// zero crossings and extrema are spaced exactly `pi / w_d`, extrema shrink by `e^(-s pi / w_d)`.
fn natural_frequency_and_damping(samples: &[Sample]) -> (f64, f64) {
    let e: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, s.torque_error)).collect();
    let mut crossings = Vec::new();
    let mut extrema = Vec::new();
    for w in e.windows(3) {
        let [(t0, e0), (t1, e1), (_, e2)] = [w[0], w[1], w[2]];
        if e0 * e1 < 0.0 {
            crossings.push(t0 + (t1 - t0) * e0 / (e0 - e1));
        }
        if e1.abs() > e0.abs() && e1.abs() >= e2.abs() && e1.abs() > 1e-9 {
            // parabola through the three samples
            let (a, b) = ((e0 + e2) / 2.0 - e1, (e2 - e0) / 2.0);
            let s = -b / (2.0 * a);
            extrema.push((t1 + s * (t1 - t0), e1 + b * s / 2.0));
        }
    }
    assert!(
        crossings.len() >= 3 && extrema.len() >= 3,
        "too few oscillations"
    );
    let half_periods: Vec<f64> = crossings.windows(2).map(|c| c[1] - c[0]).collect();
    let half_period = half_periods.iter().sum::<f64>() / half_periods.len() as f64;
    let w_d = core::f64::consts::PI / half_period;
    let decays: Vec<f64> = extrema
        .windows(2)
        .map(|p| (p[0].1.abs() / p[1].1.abs()).ln() / (p[1].0 - p[0].0))
        .collect();
    let sigma = decays.iter().sum::<f64>() / decays.len() as f64;
    let w_n = (w_d * w_d + sigma * sigma).sqrt();
    (w_n, sigma / w_n)
}

fn check_decay(mode: Mode, rel_tol: f64) {
    let w_n_expected = (K / B).sqrt();
    for xi in [0.2, 0.7] {
        for params in [sea().with_xi(xi), vea().with_xi(xi)] {
            let T = if xi < 0.5 { 1.5 } else { 1.0 };
            let s = simulate(
                &params,
                &clamped(-0.2),
                &constant_torque(60.0),
                0.01,
                0.0,
                T,
                mode,
            );
            let (w_n, xi_measured) = natural_frequency_and_damping(&s[1..]);
            // eta dynamics B x'' + (D + D_eta) x' + K x = 0
            let D_total = params.D + JointController::new(&params).unwrap().D_eta();
            assert!((D_total / (2.0 * (K * B).sqrt()) - xi).abs() < 1e-12);
            println!(
                "{:?} {mode:?} xi {xi}: w_n {w_n:.6} (expected {w_n_expected:.6}), xi {xi_measured:.6}",
                params.actuator
            );
            assert!((w_n / w_n_expected - 1.0).abs() < rel_tol, "w_n {w_n}");
            assert!((xi_measured / xi - 1.0).abs() < rel_tol, "xi {xi_measured}");
        }
    }
}

#[test]
fn initial_error_decays_with_natural_frequency_and_damping_ratio_continuous() {
    check_decay(Mode::Continuous, 1e-4);
}

#[test]
fn initial_error_decays_with_natural_frequency_and_damping_ratio_at_1khz_zoh() {
    check_decay(Mode::Zoh, 1e-2);
}

fn moving_link() -> Signal<2> {
    use core::f64::consts::TAU;
    Signal {
        rate: 0.0,
        offset: 0.1,
        terms: [(0.3, TAU * 0.8, 0.0), (0.05, TAU * 2.3, 0.4)],
    }
}

/// `S(T) - S(0)` against the integral of port power `-q' (tau - tau_d)` minus the dissipation
/// `D_eta eta'^2 + D (eta' - q')^2`, relative to the integral of |port power| + dissipation.
fn energy_balance(params: &JointParams, mode: Mode) -> (f64, f64) {
    let s = simulate(
        params,
        &moving_link(),
        &smooth_torque(),
        0.02,
        -0.1,
        3.0,
        mode,
    );
    let (first, last) = (s[0], s[s.len() - 1]);
    let residual = (last.S - first.S) - (last.W - first.W);
    (residual / last.scale, last.scale)
}

#[test]
fn storage_function_changes_by_port_power_and_dissipation_continuous() {
    for params in [sea(), vea()] {
        let (rel, scale) = energy_balance(&params, Mode::Continuous);
        println!(
            "{:?} continuous: relative residual {rel:e}, scale {scale:.3} J",
            params.actuator
        );
        assert!(scale > 1.0);
        assert!(rel.abs() < 1e-9, "{rel}");
    }
}

#[test]
fn storage_function_changes_by_port_power_and_dissipation_at_1khz_zoh() {
    for params in [sea(), vea()] {
        let (rel, scale) = energy_balance(&params, Mode::Zoh);
        println!(
            "{:?} zoh: relative residual {rel:e}, scale {scale:.3} J",
            params.actuator
        );
        assert!(rel.abs() < 1e-2, "{rel}");
    }
}

#[test]
fn moving_link_eta_follows_the_target_dynamics_eq_15() {
    // Independent integration of B eta'' + K (eta - q) + D (eta' - q') = -D_eta eta' with the
    // same steps; the link torque must be tau_d + tau_v(eta', eta, q', q) (eq. 14 / 18).
    let q_sig = moving_link();
    let (x0, v0) = (0.02, -0.1);
    for params in [sea(), vea()] {
        let s = simulate(
            &params,
            &q_sig,
            &smooth_torque(),
            x0,
            v0,
            3.0,
            Mode::Continuous,
        );
        let D_eta = JointController::new(&params).unwrap().D_eta();
        let D = params.D;
        let target = |t: f64, y: &[f64; 2]| {
            let (q, q_dot, _) = q_sig.eval(t);
            [
                y[1],
                (-K * (y[0] - q) - D * (y[1] - q_dot) - D_eta * y[1]) / B,
            ]
        };
        let mut y = [q_sig.eval(0.0).0 + x0, v0];
        let (mut eta_err, mut tau_err, mut excursion): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for (k, sample) in s.iter().enumerate() {
            if k > 0 {
                y = rk4(&target, s[k - 1].t, &y, H);
            }
            let (q, q_dot, _) = q_sig.eval(sample.t);
            eta_err = eta_err
                .max((sample.eta - y[0]).abs())
                .max((sample.eta_dot - y[1]).abs() / (K / B).sqrt());
            let tau_v = K * (y[0] - q) + D * (y[1] - q_dot);
            tau_err = tau_err.max((sample.torque_error - tau_v).abs());
            excursion = excursion.max(tau_v.abs());
        }
        println!(
            "{:?}: max |eta - eta_target| (and eta' / w_n) {eta_err:e} rad, max |tau - tau_d - tau_v| {tau_err:e} N m (tau_v up to {excursion:.2} N m)",
            params.actuator
        );
        assert!(excursion > 1.0);
        assert!(eta_err < 1e-9 && tau_err < 1e-6, "{eta_err} {tau_err}");
    }
}

/// A link moving at constant velocity under a constant torque reference: with eq. 15 / 18 as
/// printed the link feels the motor damping, `tau - tau_d -> -D_eta q'`; with
/// `EtaDamping::Relative` the error decays to zero (see the module docs of `joint_control`).
#[test]
fn motor_damping_drags_a_moving_link_unless_relative() {
    let v = 0.2;
    let ramp = Signal {
        offset: 0.1,
        rate: v,
        terms: [],
    };
    for params in [sea(), vea()] {
        for mode in [Mode::Continuous, Mode::Zoh] {
            let D_eta = JointController::new(&params).unwrap().D_eta();
            let last = |p: &JointParams| {
                let s = simulate(p, &ramp, &constant_torque(30.0), 0.0, 0.0, 1.5, mode);
                s[s.len() - 1].torque_error
            };
            let absolute = last(&params);
            let relative = last(&params.with_damping(EtaDamping::Relative));
            println!(
                "{:?} {mode:?}: tau - tau_d absolute {absolute:.6} (-D_eta q' = {:.6}), relative {relative:e}",
                params.actuator,
                -D_eta * v
            );
            assert!(D_eta * v > 1.0);
            assert!(
                (absolute + D_eta * v).abs() < 1e-4 * D_eta * v,
                "{absolute}"
            );
            assert!(relative.abs() < 1e-6, "{relative}");
        }
    }
}
