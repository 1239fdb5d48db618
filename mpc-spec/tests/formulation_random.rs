//! The random tick instances: reproducible, valid for any spec, and plausible (torques
//! within limits, derivatives consistent with the values, leg Jacobians well scaled, and the
//! special situations present in a batch).
#![allow(non_snake_case)]

use crate::formulation_specs as specs;

use mpc_spec::Spec;
use mpc_spec::model::ActuatorModel;
use mpc_spec::params::ContactMode;
use mpc_spec::random::{InstanceOptions, random_params, seeded_params};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn all_specs() -> Vec<Spec> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs");
    let mut v = vec![
        specs::planar(false, false),
        specs::planar(true, true),
        specs::spatial(false),
    ];
    for f in ["c_runner_sea.json", "c_runner_vea.json", "humanoid_3d.json"] {
        let p = dir.join(f);
        if p.exists() {
            v.push(Spec::load(&p).unwrap());
        }
    }
    v
}

#[test]
fn reproducible_and_valid() {
    for spec in all_specs() {
        let o = InstanceOptions::default();
        assert_eq!(
            seeded_params(&spec, 5, 3, &o),
            seeded_params(&spec, 5, 3, &o)
        );
        assert_ne!(
            seeded_params(&spec, 5, 3, &o),
            seeded_params(&spec, 5, 4, &o)
        );
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20 {
            let p = random_params(&spec, &mut rng, &o);
            assert_eq!(p.validate(&spec), Ok(()), "{}", spec.name);
        }
    }
}

#[test]
fn plausible_values() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for spec in all_specs() {
        let model = ActuatorModel::of(&spec).unwrap();
        let (N, dt, nb) = (spec.horizon.steps, spec.horizon.dt, spec.base_dofs);
        let (mut at_limit, mut switches, mut all_bal, mut beyond_friction) = (0, 0, 0, 0);
        for _ in 0..150 {
            let p = random_params(&spec, &mut rng, &InstanceOptions::default());
            // Joint torque at t_0 within 90 % of the spring limit; tau_-1 within the motor's.
            let tau_hat = &model.C * (p.Theta_0() - p.Q(0));
            for (j, jt) in spec.joints.iter().enumerate() {
                assert!(tau_hat[j].abs() <= 0.9 * jt.spring_torque_max + 1e-9);
                assert!(p.tau_prev[j].abs() <= jt.motor_torque_max);
                if p.theta_dot[j].abs() >= 0.95 * jt.motor_velocity_max {
                    at_limit += 1;
                }
            }
            // Cubic link motion: (q_k+1 - q_k-1) / 2dt = q_dot_k + q_dddot dt^2 / 6 exactly.
            for k in 1..N {
                let cd = (&p.q[k + 1] - &p.q[k - 1]) / (2.0 * dt);
                let expect = &p.q_dot[k] + &p.q_dddot[k] * (dt * dt / 6.0);
                assert!((cd - expect).abs().max() < 1e-9);
                let cdd = (&p.q_dot[k + 1] - &p.q_dot[k - 1]) / (2.0 * dt);
                assert!((cdd - &p.q_ddot[k]).abs().max() < 1e-8);
            }
            // Quadratic base task wrench: central differences are exact.
            for k in 1..N - 1 {
                let cd = (p.w_task[k + 1].rows(0, nb) - p.w_task[k - 1].rows(0, nb)) / (2.0 * dt);
                let scale = 1.0 + p.w_task_dot[k].abs().max();
                assert!((cd - p.w_task_dot[k].rows(0, nb)).abs().max() < 1e-9 * scale);
            }
            let modes_switch = p.modes.iter().any(|m| m != &p.modes[0]);
            switches += usize::from(modes_switch);
            all_bal += usize::from(
                p.modes
                    .iter()
                    .flatten()
                    .all(|m| *m == ContactMode::Balancing),
            );
            let vertical = if nb == 3 { 1 } else { 2 };
            let mu = spec.contacts[0].friction;
            let W = &p.w_task[0];
            beyond_friction += usize::from(W[0].abs() > mu * W[vertical]);
            // Weight support between 20 and 80 kg (with the +-10 % and its rate over t_1).
            let m = W[vertical] / 9.81;
            assert!(m > 15.0 && m < 95.0, "{}: base load {m} kg", spec.name);
        }
        assert!(
            at_limit > 5,
            "{}: {at_limit} motors at their velocity limit",
            spec.name
        );
        assert!(
            switches > 20 && all_bal > 20,
            "{}: {switches} switches, {all_bal} all-balancing",
            spec.name
        );
        assert!(
            beyond_friction > 5,
            "{}: {beyond_friction} unrealizable tasks",
            spec.name
        );
    }
}

/// Planar leg Jacobians have singular values in a realistic range unless asked to be nearly
/// singular.
#[test]
fn leg_jacobians_are_well_scaled() {
    let spec = specs::planar(false, false);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let regular = InstanceOptions {
        near_singular: 0.0,
        random_jacobian: 0.0,
        ..Default::default()
    };
    let singular = InstanceOptions {
        near_singular: 1.0,
        random_jacobian: 0.0,
        ..Default::default()
    };
    for _ in 0..50 {
        for J in random_params(&spec, &mut rng, &regular).J_l {
            let s = J.singular_values();
            // Lengths 0.05..1 m, and the rotation row adds up to ~1: max ~ sqrt(1 + l^2).
            assert!(s.min() > 0.02 && s.max() < 2.5, "{s}");
        }
        for J in random_params(&spec, &mut rng, &singular).J_l {
            let s = J.singular_values();
            assert!(s.min() < 0.02, "near-singular leg has {s}");
        }
    }
}
