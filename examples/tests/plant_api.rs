//! Plant construction and stepping: bad input gives errors (never a panic), the motor torque
//! saturates at tau_m,max, and the mass mismatch scales the model.

use mpc_examples::plant::{C_RUNNER_SOLES, Plant, PlantError, PlantOptions};

fn parts() -> (String, mpc_spec::Spec) {
    let dir = env!("CARGO_MANIFEST_DIR");
    let urdf = std::fs::read_to_string(format!("{dir}/robots/c_runner.urdf")).unwrap();
    let spec = mpc_spec::Spec::load(format!("{dir}/../specs/c_runner_vea.json")).unwrap();
    (urdf, spec)
}

#[test]
fn mass_scale_scales_the_plant_model() {
    let (urdf, spec) = parts();
    let nominal = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, PlantOptions::default()).unwrap();
    let options = PlantOptions {
        mass_scale: 1.2,
        ..PlantOptions::default()
    };
    let mut heavy = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, options).unwrap();
    let (m0, m1) = (
        nominal.robot_model().total_mass(),
        heavy.robot_model().total_mass(),
    );
    assert!((m0 - 31.0).abs() < 1e-9);
    assert!((m1 - 1.2 * m0).abs() < 1e-9, "{m1} vs 1.2 * {m0}");
    // The heavier plant needs 1.2 times the holding torques of the nominal one (up to the
    // slightly different sinking and pitch on the ground).
    let q = [-0.3, 0.6, -0.3, -0.3, 0.6, -0.3];
    let mut nominal = nominal;
    let t0 = nominal.set_static_stance(&q, 0.0).unwrap();
    let t1 = heavy.set_static_stance(&q, 0.0).unwrap();
    let largest = t0.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
    assert!(largest > 10.0);
    for (a, b) in t0.iter().zip(&t1) {
        assert!((b - 1.2 * a).abs() < 5e-3 * largest, "{b} vs 1.2 * {a}");
    }
}

#[test]
fn bad_input_is_an_error() {
    let (urdf, spec) = parts();
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, PlantOptions::default()).unwrap();
    assert!(matches!(
        plant.step(&[0.0; 5], 1e-3),
        Err(PlantError::Dimension { what: "tau_m", .. })
    ));
    let mut tau = [0.0; 6];
    tau[2] = f64::NAN;
    assert!(matches!(
        plant.step(&tau, 1e-3),
        Err(PlantError::NonFiniteInput {
            what: "tau_m",
            index: 2
        })
    ));
    assert!(plant.step(&[0.0; 6], f64::NAN).is_err());
    assert!(plant.step(&[0.0; 6], -1e-3).is_err());
    assert!(
        plant
            .set_state(&[0.0; 9], &[f64::INFINITY; 9], &[0.0; 6], &[0.0; 6])
            .is_err()
    );
    assert_eq!(plant.time(), 0.0);
    let mut m = plant.new_measurement();
    m.theta_dot.pop();
    assert!(matches!(
        plant.measure_into(&mut m),
        Err(PlantError::Dimension {
            what: "measurement.theta_dot",
            ..
        })
    ));
    // Wrong sole frame, bad options.
    assert!(matches!(
        Plant::new(
            &urdf,
            &spec,
            &["left_sole", "nope"],
            PlantOptions::default()
        ),
        Err(PlantError::Robot(_))
    ));
    assert!(Plant::new(&urdf, &spec, &["left_sole"], PlantOptions::default()).is_err());
    let bad = PlantOptions {
        rtol: -1.0,
        ..PlantOptions::default()
    };
    assert!(matches!(
        Plant::new(&urdf, &spec, &C_RUNNER_SOLES, bad),
        Err(PlantError::InvalidParameter { .. })
    ));
    assert!(matches!(
        Plant::new("<robot", &spec, &C_RUNNER_SOLES, PlantOptions::default()),
        Err(PlantError::Robot(_))
    ));
}

/// A state that blows up (a huge velocity into stiff ground) ends in an error, not a panic,
/// and leaves the plant at the interval start.
#[test]
fn diverging_state_is_an_error() {
    let (urdf, spec) = parts();
    let options = PlantOptions {
        max_steps: 200,
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, options).unwrap();
    let y = [0.0, 0.9, 0.0, -0.3, 0.6, -0.3, -0.3, 0.6, -0.3];
    let mut nu = [0.0; 9];
    nu[1] = -1e6;
    plant.set_state(&y, &nu, &y[3..], &[0.0; 6]).unwrap();
    let before = plant.state().to_vec();
    let r = plant.step(&[0.0; 6], 1e-3);
    assert!(r.is_err(), "{r:?}");
    assert_eq!(plant.state(), &before[..]);
}

/// The held motor torque is clamped to +-tau_m,max = 400 N m (eq. 7): a free motor (clamped
/// link, no gravity, no friction) accelerates at tau_m,max / B.
#[test]
fn motor_torque_saturates() {
    let (urdf, spec) = parts();
    let options = PlantOptions {
        gravity: [0.0; 3],
        ..PlantOptions::lossless()
    };
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, options).unwrap();
    let mut tau = [0.0; 6];
    tau[0] = 1e4;
    tau[1] = -1e4;
    plant.step(&tau, 1e-4).unwrap();
    let m = plant.measurement().unwrap();
    assert_eq!(m.tau_m[0], 400.0);
    assert_eq!(m.tau_m[1], -400.0);
    // Over 0.1 ms the spring barely loads: theta_dot ~ tau_m,max / B * dt.
    let expected = 400.0 / 1.62 * 1e-4;
    assert!(
        (m.theta_dot[0] - expected).abs() < 1e-3 * expected,
        "{}",
        m.theta_dot[0]
    );
}
