//! Elastic joint oscillation frequencies: motor against a clamped link, sqrt(K / B); motor
//! against a free link of inertia I, sqrt(K (1/B + 1/I)). Measured from zero crossings of the
//! simulated spring deflection theta - q.

use mpc_examples::plant::{JointActuator, Plant, PlantOptions};
use mpc_runtime::robot::BaseKind;

const B: f64 = 1.62;
const K: f64 = 480.0;

/// Fixed base, one revolute joint about y, link inertia `i_link` about the joint axis.
fn one_joint(i_link: f64) -> Plant {
    let urdf = format!(
        r#"<robot name="one">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="{i_link}" iyz="0" izz="1"/></inertial></link>
</robot>"#
    );
    let actuator = JointActuator {
        name: "j".into(),
        B,
        K,
        D: 0.0,
        tau_m_max: 400.0,
    };
    let options = PlantOptions {
        gravity: [0.0; 3],
        rtol: 1e-10,
        atol: 1e-12,
        ..PlantOptions::lossless()
    };
    Plant::from_parts(&urdf, BaseKind::Fixed, vec![actuator], vec![], options).unwrap()
}

/// Angular frequency of theta - q from its zero crossings (linear interpolation) over 2 s.
fn measured_frequency(plant: &mut Plant) -> f64 {
    plant.set_state(&[0.0], &[0.0], &[0.1], &[0.0]).unwrap();
    let dt = 1e-3;
    let defl = |p: &Plant| p.theta()[0] - p.y()[0];
    let mut prev = defl(plant);
    let mut crossings = Vec::new();
    for k in 0..2000 {
        plant.step(&[0.0], dt).unwrap();
        let d = defl(plant);
        if prev.signum() != d.signum() && d != 0.0 {
            crossings.push(k as f64 * dt + dt * prev / (prev - d));
        }
        prev = d;
    }
    assert!(
        crossings.len() >= 6,
        "too few crossings: {}",
        crossings.len()
    );
    let n = crossings.len();
    let half_period = (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    std::f64::consts::PI / half_period
}

#[test]
fn clamped_link_oscillates_at_sqrt_k_over_b() {
    // A link inertia 1e9 times B stands in for the clamp.
    let mut plant = one_joint(1.62e9);
    let w = measured_frequency(&mut plant);
    let expected = (K / B).sqrt();
    eprintln!("clamped: {w} vs {expected}");
    assert!((w - expected).abs() < 0.005 * expected, "{w} vs {expected}");
    assert!(plant.y()[0].abs() < 1e-6, "the clamped link moved");
}

#[test]
fn free_link_oscillates_at_two_mass_frequency() {
    let i_link = 0.5;
    let mut plant = one_joint(i_link);
    let w = measured_frequency(&mut plant);
    let expected = (K * (1.0 / B + 1.0 / i_link)).sqrt();
    eprintln!("free: {w} vs {expected}");
    assert!((w - expected).abs() < 0.005 * expected, "{w} vs {expected}");
    // Not the clamped frequency: the test distinguishes the two.
    assert!((w - (K / B).sqrt()).abs() > 0.1 * expected);
}
