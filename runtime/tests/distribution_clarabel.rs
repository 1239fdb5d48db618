//! The instantaneous force distribution (eq. 11) against clarabel on random instances, and
//! the contact constraints (eq. 3) of its solutions.
#![allow(non_snake_case)]
use crate::controller_support;

use controller_support::{clarabel_distribution, violation};
use mpc_runtime::distribution::{
    ContactLimits, DistributionConfig, DistributionError, ForceDistribution,
};
use mpc_runtime::mpc::ContactMode;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_limits(rng: &mut ChaCha8Rng) -> ContactLimits {
    let f_min = rng.random_range(0.0..20.0);
    ContactLimits {
        friction: rng.random_range(0.2..1.0),
        normal_force_min: f_min,
        normal_force_max: f_min + rng.random_range(50.0..800.0),
        heel: rng.random_range(0.0..0.1),
        toe: rng.random_range(0.05..0.2),
        side: 0.0,
    }
}

/// A planar contact Jacobian's base block in sole axes: rotation by phi of
/// [1 0 r_z; 0 1 -r_x; 0 0 1] (sole origin at (r_x, r_z) from the pelvis).
fn random_J_u(rng: &mut ChaCha8Rng) -> [f64; 9] {
    let (rx, rz) = (rng.random_range(-0.4..0.4), rng.random_range(-1.0..-0.5));
    let phi: f64 = rng.random_range(-0.5..0.5);
    let (c, s) = (phi.cos(), phi.sin());
    // World rows (v_x, v_z, w_y) of the sole per base velocity (v_x, v_z, w_y).
    let world = [[1.0, 0.0, rz], [0.0, 1.0, -rx], [0.0, 0.0, 1.0]];
    // Local = R^T world for the linear rows (R = R_y(phi): x' = c x - s z, z' = s x + c z).
    let mut J = [0.0; 9];
    for k in 0..3 {
        J[k] = c * world[0][k] - s * world[1][k];
        J[3 + k] = s * world[0][k] + c * world[1][k];
        J[6 + k] = world[2][k];
    }
    J
}

#[test]
fn random_instances_match_clarabel_and_keep_the_constraints() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut max_err: f64 = 0.0;
    let mut active = 0;
    for case in 0..150 {
        let nc = rng.random_range(1..=3);
        let limits: Vec<ContactLimits> = (0..nc).map(|_| random_limits(&mut rng)).collect();
        let com_weight = [
            rng.random_range(0.5..2.0),
            rng.random_range(0.5..2.0),
            rng.random_range(0.5..2.0),
        ];
        let interaction_weight = rng.random_range(1.0..100.0);
        // eps well above clarabel's tolerances: with eps = 1e-4 the weakly curved directions
        // are resolved by the kernel (lower objective) but not by clarabel.
        let eps = 1e-3;
        let mut dist = ForceDistribution::new(DistributionConfig {
            base_dofs: 3,
            wrench_dim: 3,
            contacts: limits.clone(),
            com_weight: com_weight.to_vec(),
            interaction_weight,
            regularization: eps,
            max_iter: 200,
        })
        .unwrap();
        let J: Vec<[f64; 9]> = (0..nc).map(|_| random_J_u(&mut rng)).collect();
        let J_flat: Vec<f64> = J.iter().flatten().copied().collect();
        let modes: Vec<ContactMode> = (0..nc)
            .map(|_| {
                if rng.random_range(0.0..1.0) < 0.7 {
                    ContactMode::Balancing
                } else {
                    ContactMode::Interaction
                }
            })
            .collect();
        let mut W_T = vec![0.0; 3 + 3 * nc];
        W_T[0] = rng.random_range(-150.0..150.0);
        W_T[1] = rng.random_range(-50.0..500.0);
        W_T[2] = rng.random_range(-60.0..60.0);
        for v in &mut W_T[3..] {
            *v = rng.random_range(-50.0..50.0);
        }
        // Solve twice: the second (warm) solve must give the same answer.
        for _ in 0..2 {
            let x = dist.solve(&J_flat, &W_T, &modes).unwrap().to_vec();
            let xr = clarabel_distribution(
                &J,
                &W_T,
                &modes,
                &limits,
                com_weight,
                interaction_weight,
                eps,
            );
            for (a, b) in x.iter().zip(&xr) {
                let err = (a - b).abs() / (1.0 + b.abs());
                max_err = max_err.max(err);
                assert!(err <= 1e-6, "case {case}: kernel {a} vs clarabel {b}");
            }
            for (i, (m, c)) in modes.iter().zip(&limits).enumerate() {
                if *m == ContactMode::Balancing {
                    let v = violation(&x[3 * i..3 * i + 3], c);
                    assert!(v <= 1e-7 * (1.0 + c.normal_force_max), "case {case}: {v}");
                    if v > -1e-9 {
                        active += 1;
                    }
                }
            }
        }
    }
    // The instances exercise active constraints, not only interior solutions.
    assert!(active > 20, "only {active} contacts with an active row");
    eprintln!("max relative deviation from clarabel: {max_err:e}");
}

#[test]
fn configuration_and_input_errors() {
    let limits = ContactLimits {
        friction: 0.7,
        normal_force_min: 0.0,
        normal_force_max: 1000.0,
        heel: 0.05,
        toe: 0.15,
        side: 0.0,
    };
    let cfg = DistributionConfig {
        base_dofs: 3,
        wrench_dim: 3,
        contacts: vec![limits],
        com_weight: vec![1.0; 3],
        interaction_weight: 10.0,
        regularization: 1e-6,
        max_iter: 50,
    };
    for bad in [
        DistributionConfig {
            regularization: 0.0,
            ..cfg.clone()
        },
        DistributionConfig {
            wrench_dim: 6,
            ..cfg.clone()
        },
        DistributionConfig {
            com_weight: vec![1.0; 2],
            ..cfg.clone()
        },
        DistributionConfig {
            contacts: vec![ContactLimits {
                normal_force_min: 10.0,
                normal_force_max: 5.0,
                ..limits
            }],
            ..cfg.clone()
        },
    ] {
        assert!(matches!(
            ForceDistribution::new(bad),
            Err(DistributionError::Config(_))
        ));
    }
    let mut d = ForceDistribution::new(cfg).unwrap();
    let J = [1.0, 0.0, -0.8, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let modes = [ContactMode::Balancing];
    let ok = d
        .solve(&J, &[0.0, 300.0, 0.0, 0.0, 0.0, 0.0], &modes)
        .unwrap()[1];
    assert!((ok - 300.0).abs() < 1e-3);
    assert!(matches!(
        d.solve(&J, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], &modes),
        Err(DistributionError::NonFinite {
            what: "W_T",
            index: 1
        })
    ));
    assert!(matches!(
        d.solve(&J[..8], &[0.0; 6], &modes),
        Err(DistributionError::Length { what: "J_u", .. })
    ));
    // The previous solution is kept after an error.
    assert!((d.wrenches()[1] - 300.0).abs() < 1e-3);
}
