//! Ground friction on a rigid block (planar base, no joints, contact points at the two bottom
//! edges): below the Coulomb threshold a push leaves it (almost) in place, above it the block
//! slides with acceleration (F - mu m g) / m; dropped, it bounces on a ground that never
//! pulls.

use mpc_examples::plant::{ContactGroup, ExternalForce, Ground, Plant, PlantOptions};
use mpc_runtime::robot::BaseKind;
use nalgebra::Vector3;

const MASS: f64 = 10.0;
const MU: f64 = 0.5;
const G: f64 = 9.81;
/// Slip velocity of the regularized Coulomb law in these tests (m/s).
const V_SLIP: f64 = 1e-4;

const BLOCK: &str = r#"<robot name="block">
  <link name="block"><inertial><mass value="10"/>
    <inertia ixx="0.01667" ixy="0" ixz="0" iyy="0.04167" iyz="0" izz="0.04167"/></inertial></link>
</robot>"#;

/// The block resting on the ground, pushed at its CoM by `force` along x; returns it after
/// `t` seconds along with the x velocity at 0.1 s.
fn pushed_block(force: f64, t: f64) -> (Plant, f64) {
    let options = PlantOptions {
        ground: Some(Ground {
            slip_velocity: V_SLIP,
            ..Ground::default()
        }),
        ..PlantOptions::default()
    };
    let points = vec![[-0.1, 0.0, -0.05], [0.1, 0.0, -0.05]];
    let group = ContactGroup {
        name: "block".into(),
        frame: "block".into(),
        points,
        friction: MU,
        level_joint: None,
    };
    let mut plant =
        Plant::from_parts(BLOCK, BaseKind::Planar, vec![], vec![group], options).unwrap();
    plant.set_static_stance(&[], 0.0).unwrap();
    let frame = plant.frame("block").unwrap();
    plant.set_external_forces(&[ExternalForce {
        frame,
        offset: Vector3::zeros(),
        force: Vector3::new(force, 0.0, 0.0),
    }]);
    let dt = 1e-3;
    let mut v_early = f64::NAN;
    for k in 0..(t / dt).round() as usize {
        plant.step(&[], dt).unwrap();
        if k + 1 == 100 {
            v_early = plant.nu()[0];
        }
    }
    (plant, v_early)
}

#[test]
fn block_sticks_below_friction_threshold() {
    let f = 0.5 * MU * MASS * G;
    let (plant, _) = pushed_block(f, 0.5);
    let dx = plant.y()[0];
    eprintln!("stick: dx = {dx:e} m, {:?}", plant.stats());
    // Regularized Coulomb creeps at about v_slip atanh(1/2) = 5.5e-5 m/s.
    assert!(dx.abs() < 1e-4, "block moved {dx} m");
    assert!(dx > 0.0, "the push must act");
}

#[test]
fn block_slides_above_friction_threshold() {
    let f = 1.5 * MU * MASS * G;
    let t = 0.4;
    let (plant, v_early) = pushed_block(f, t);
    let a = (plant.nu()[0] - v_early) / (t - 0.1);
    let expected = (f - MU * MASS * G) / MASS;
    eprintln!("slide: a = {a}, expected {expected}, {:?}", plant.stats());
    assert!(
        (a - expected).abs() < 0.02 * expected,
        "a = {a}, expected {expected}"
    );
    // Far more than the sticking creep.
    assert!(plant.y()[0] > 0.1);
}

/// Dropped from 5 cm, the block bounces on the compliant ground: the normal force never
/// pulls (also while the block leaves the ground), the impact peak exceeds the weight, and the
/// damped ground returns less than the impact energy (rebound below the drop height).
#[test]
fn ground_never_pulls_and_dissipates() {
    let options = PlantOptions {
        ground: Some(Ground {
            damping: 300.0,
            ..Ground::default()
        }),
        ..PlantOptions::default()
    };
    let group = ContactGroup {
        name: "block".into(),
        frame: "block".into(),
        points: vec![[-0.1, 0.0, -0.05], [0.1, 0.0, -0.05]],
        friction: MU,
        level_joint: None,
    };
    let mut plant =
        Plant::from_parts(BLOCK, BaseKind::Planar, vec![], vec![group], options).unwrap();
    plant.set_static_stance(&[], 0.0).unwrap();
    let z_rest = plant.y()[1];
    let drop = 0.05;
    plant
        .set_state(&[0.0, z_rest + drop, 0.0], &[0.0; 3], &[], &[])
        .unwrap();
    let mut m = plant.new_measurement();
    let (mut f_min, mut f_max) = (f64::INFINITY, 0.0_f64);
    let (mut left_ground, mut apex) = (false, f64::NEG_INFINITY);
    for _ in 0..250 {
        plant.step(&[], 1e-3).unwrap();
        plant.measure_into(&mut m).unwrap();
        for f in &m.contacts[0].point_forces {
            f_min = f_min.min(f.z);
        }
        f_max = f_max.max(m.contacts[0].normal_force());
        if f_max > 0.0 && m.contacts[0].normal_force() == 0.0 {
            left_ground = true;
        }
        if left_ground {
            apex = apex.max(plant.y()[1] - z_rest);
        }
    }
    eprintln!("f_min {f_min}, f_max {f_max}, rebound {apex} m");
    assert!(f_min >= 0.0, "the ground pulled: {f_min} N");
    assert!(f_max > 2.0 * MASS * G, "impact peak {f_max} N");
    assert!(left_ground, "the block must bounce");
    assert!(
        apex > 0.0 && apex < 0.9 * drop,
        "rebound {apex} m of a {drop} m drop"
    );
}
