//! Static double stance of the C-Runner plant on the compliant ground.

use mpc_examples::plant::{C_RUNNER_SOLES, Plant, PlantOptions};

const Q_STANCE: [f64; 6] = [-0.3, 0.6, -0.3, -0.3, 0.6, -0.3];

fn c_runner(options: PlantOptions) -> Plant {
    let dir = env!("CARGO_MANIFEST_DIR");
    let urdf = std::fs::read_to_string(format!("{dir}/robots/c_runner.urdf")).unwrap();
    let spec = mpc_spec::Spec::load(format!("{dir}/../specs/c_runner_sea.json")).unwrap();
    Plant::new(&urdf, &spec, &C_RUNNER_SOLES, options).unwrap()
}

/// Settled in static stance, the ground carries the weight: sum f_z = m g within 1 %, and the
/// robot does not move.
#[test]
fn stance_normal_forces_carry_the_weight() {
    let mut plant = c_runner(PlantOptions::default());
    let tau_m = plant.set_static_stance(&Q_STANCE, 0.0).unwrap();
    let mg = plant.robot_model().total_mass() * 9.81;
    let y0 = plant.y().to_vec();
    // Disturb: drop from 1 mm higher, then settle under the holding torques.
    let mut y = y0.clone();
    y[1] += 1e-3;
    let (nu, theta, thd) = (
        plant.nu().to_vec(),
        plant.theta().to_vec(),
        plant.theta_dot().to_vec(),
    );
    plant.set_state(&y, &nu, &theta, &thd).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..300 {
        plant.step(&tau_m, 1e-3).unwrap();
    }
    eprintln!("{:?} in {:?}", plant.stats(), t.elapsed());
    let m = plant.measurement().unwrap();
    let fz: f64 = m.contacts.iter().map(|c| c.normal_force()).sum();
    eprintln!("fz {fz} mg {mg} base {:?} vs {:?}", m.base, &y0[..3]);
    assert!((fz - mg).abs() < 0.01 * mg, "sum f_z = {fz}, m g = {mg}");
    // Symmetric legs: equal load per foot.
    let (l, r) = (m.contacts[0].normal_force(), m.contacts[1].normal_force());
    assert!((l - r).abs() < 0.01 * mg, "left {l}, right {r}");
    assert!((m.base[1] - y0[1]).abs() < 1e-3);
}

/// The stance solve is an exact equilibrium: left alone under the returned holding torques
/// the robot stays put (only integration error moves it).
#[test]
fn stance_is_an_equilibrium() {
    let mut plant = c_runner(PlantOptions::default());
    let tau_m = plant.set_static_stance(&Q_STANCE, 0.0).unwrap();
    let x0 = plant.state().to_vec();
    // Feet flat: each sole is level and both its heel and its toe carry load.
    let model = plant.robot_model().clone();
    let mut rs = mpc_runtime::robot::RobotState::new(&model);
    rs.update(plant.y(), plant.nu()).unwrap();
    let m = plant.measurement().unwrap();
    for (sole, reading) in C_RUNNER_SOLES.iter().zip(&m.contacts) {
        let r = rs
            .frame_pose(model.frame(sole).unwrap())
            .unwrap()
            .rotation
            .to_rotation_matrix();
        let pitch = r[(0, 2)].atan2(r[(0, 0)]);
        assert!(pitch.abs() < 1e-9, "{sole} pitch {pitch}");
        let (heel, toe) = (reading.point_forces[0].z, reading.point_forces[1].z);
        eprintln!("{sole}: heel {heel} N, toe {toe} N, pitch {pitch:e}");
        assert!(
            heel > 10.0 && toe > 10.0,
            "{sole}: heel {heel} N, toe {toe} N"
        );
    }
    for _ in 0..50 {
        plant.step(&tau_m, 1e-3).unwrap();
    }
    let drift = plant
        .state()
        .iter()
        .zip(&x0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-8, "state moved by {drift}");
    // The springs carry the weight: hold torques equal the spring torques.
    let m = plant.measurement().unwrap();
    for (t, h) in m.tau.iter().zip(&tau_m) {
        assert!((t - h).abs() < 1e-6 * h.abs().max(1.0));
    }
}
