//! Energy conservation of the lossless plant: C-Runner in free flight (no ground, no friction,
//! D = 0 springs, zero motor torque) keeps link kinetic + potential + motor kinetic + spring
//! energy constant.

use mpc_examples::plant::{C_RUNNER_SOLES, Plant, PlantOptions};

#[test]
fn lossless_free_flight_conserves_energy() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let urdf = std::fs::read_to_string(format!("{dir}/robots/c_runner.urdf")).unwrap();
    let spec = mpc_spec::Spec::load(format!("{dir}/../specs/c_runner_sea.json")).unwrap();
    assert!(spec.joints.iter().all(|j| j.damping == 0.0));
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, PlantOptions::lossless()).unwrap();
    let y = [0.0, 1.0, 0.1, -0.4, 0.7, -0.2, 0.2, 0.3, 0.1];
    let nu = [0.3, 0.5, -0.4, 1.0, -0.5, 2.0, -1.0, 0.8, -1.5];
    let theta = [-0.3, 0.6, -0.3, 0.1, 0.4, 0.0];
    let theta_dot = [0.5, -0.5, 0.2, 0.0, 1.0, -0.3];
    plant.set_state(&y, &nu, &theta, &theta_dot).unwrap();
    let e0 = plant.energy().unwrap();
    // Scale: the energy in motion and in the springs (the potential energy's reference is
    // arbitrary and would make the relative drift look smaller).
    let scale = e0.link_kinetic + e0.motor_kinetic + e0.spring;
    assert!(scale > 10.0, "test needs energy exchange, have {scale} J");
    let tau_m = [0.0; 6];
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..2000 {
        plant.step(&tau_m, 1e-3).unwrap();
        let e = plant.energy().unwrap();
        worst = worst.max((e.total() - e0.total()).abs() / scale);
        swing = swing.max((e.spring - e0.spring).abs());
    }
    eprintln!(
        "drift {worst:e}, spring swing {swing} J, {:?}",
        plant.stats()
    );
    assert!(swing > 1.0, "energy must actually move between terms");
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
}

/// With every loss on (visco-elastic knees and ankles, joint and motor friction, ground
/// damping and friction) and no input, the plant is passive: dropped onto the ground it never
/// gains energy (E - work of the held torques never rises from one step to the next),
/// and it loses some.
#[test]
fn lossy_plant_is_passive() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let urdf = std::fs::read_to_string(format!("{dir}/robots/c_runner.urdf")).unwrap();
    let spec = mpc_spec::Spec::load(format!("{dir}/../specs/c_runner_vea.json")).unwrap();
    assert!(spec.joints.iter().any(|j| j.damping > 0.0));
    let options = PlantOptions {
        rtol: 1e-9,
        atol: 1e-11,
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, options).unwrap();
    let q = [-0.3, 0.6, -0.3, -0.3, 0.6, -0.3];
    let tau_hold = plant.set_static_stance(&q, 0.0).unwrap();
    // Drop from 2 cm with a forward push and swinging motors.
    let mut y = plant.y().to_vec();
    y[1] += 0.02;
    let mut nu = vec![0.0; 9];
    nu[0] = 0.2;
    let theta = plant.theta().to_vec();
    let theta_dot = [0.5, -0.5, 0.3, -0.2, 0.4, -0.3];
    plant.set_state(&y, &nu, &theta, &theta_dot).unwrap();
    // Zero motor torque would let the robot fold; hold the stance torques instead and count
    // their work: E(t) - E(0) <= int tau_m theta_dot dt.
    let dt = 1e-3;
    let e0 = plant.energy().unwrap().total();
    let mut work = 0.0;
    // Largest one-step rise of E - work (passivity: it never rises).
    let mut worst_gain: f64 = f64::NEG_INFINITY;
    let mut balance_prev = e0;
    let mut theta_prev = plant.theta().to_vec();
    for _ in 0..300 {
        plant.step(&tau_hold, dt).unwrap();
        // Work of the held torque over the step, exactly tau_m (theta(t + dt) - theta(t)).
        let theta = plant.theta();
        work += tau_hold
            .iter()
            .zip(theta.iter().zip(&theta_prev))
            .map(|(t, (a, b))| t * (a - b))
            .sum::<f64>();
        theta_prev.copy_from_slice(theta);
        let e = plant.energy().unwrap().total();
        worst_gain = worst_gain.max(e - work - balance_prev);
        balance_prev = e - work;
    }
    let e = plant.energy().unwrap().total();
    eprintln!(
        "lost {} J, worst gain {worst_gain:e} J, {:?}",
        e0 + work - e,
        plant.stats()
    );
    assert!(
        worst_gain < 1e-6,
        "energy gained: {worst_gain} J in one step"
    );
    assert!(e0 + work - e > 1.0, "nothing dissipated");
}
