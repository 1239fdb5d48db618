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
