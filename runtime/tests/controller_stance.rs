//! The controller tick with the instantaneous distribution: static double stance in closed
//! form, friction / CoP on random configurations, and the distribution against clarabel.
#![allow(non_snake_case)]
use crate::controller_support;

use controller_support::*;
use mpc_runtime::balancer::{BalanceReference, FootGoal};
use mpc_runtime::controller::{
    Controller, DistributionStatus, FootReference, Measurement, Reference,
};
use mpc_runtime::mpc::ContactMode;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn controller(spec: &str) -> Controller<NJ> {
    Controller::instantaneous(&model(), config(spec)).unwrap()
}

/// Runs one tick holding the CoM where it is; returns (controller, m g).
fn stance(spec: &str, base: [f64; 3], q: [f64; NJ]) -> (Controller<NJ>, f64) {
    let mut c = controller(spec);
    let meas = at_rest(base, q);
    // Read the CoM, then tick with the reference at it.
    let feet = standing_feet();
    c.observe(&meas).unwrap();
    let com = c.robot_state().com();
    let r = Reference {
        balance: hold([com.x, com.z], base[2]),
        feet: &feet,
        schedule: None,
    };
    let cmd = c.tick(&meas, &r).unwrap();
    assert!(matches!(
        cmd.status.distribution,
        DistributionStatus::Solved { .. }
    ));
    let mg = c.robot_state().total_mass() * 9.81;
    (c, mg)
}

/// `observe` reads the stance without touching the controller's history: the ticks that
/// follow are bit for bit those of a controller that never observed (with the reference
/// filter on, whose start a probe tick would set), and the CoM it reports is the one the
/// tick sees.
#[test]
fn observe_reads_the_state_and_leaves_the_history_alone() {
    let mut cfg = config("c_runner_sea");
    cfg.reference_bandwidth = Some(60.0);
    let l = leg(0.2, -0.5);
    let first = at_rest([0.01, 0.78, 0.02], [l[0], l[1], l[2], l[0], l[1], l[2]]);
    let mut other = at_rest([0.05, 0.70, -0.1], [0.1, -0.7, 0.6, 0.3, -0.4, 0.1]);
    other.q_dot = [0.3; NJ];
    let feet = standing_feet();
    let mut fresh = Controller::<NJ>::instantaneous(&model(), cfg.clone()).unwrap();
    let mut observed = Controller::<NJ>::instantaneous(&model(), cfg).unwrap();
    observed.observe(&other).unwrap();
    let moved = observed.robot_state().com();
    observed.observe(&first).unwrap();
    let com = observed.robot_state().com();
    assert!((moved - com).norm() > 1e-3, "the observations differ");
    let r = Reference {
        balance: hold([com.x + 0.02, com.z], 0.02),
        feet: &feet,
        schedule: None,
    };
    for _ in 0..5 {
        let a = fresh.tick(&first, &r).unwrap();
        let b = observed.tick(&first, &r).unwrap();
        assert_eq!(a.tau_m, b.tau_m);
        assert_eq!(a.tau_d, b.tau_d);
        assert_eq!(fresh.robot_state().com(), com);
    }
    let mut bad = first;
    bad.q[2] = f64::NAN;
    assert!(observed.observe(&bad).is_err());
}

#[test]
fn static_symmetric_double_stance_carries_half_the_weight_on_each_foot() {
    for spec in ["c_runner_sea", "c_runner_vea"] {
        let l = leg(0.3, -0.6);
        let q = [l[0], l[1], l[2], l[0], l[1], l[2]];
        let (c, mg) = stance(spec, [0.0, 0.78, 0.0], q);
        let W = c.contact_wrenches();
        let sum = W[1] + W[4];
        assert!((sum - mg).abs() <= 1e-6 * mg, "{spec}: {sum} vs m g = {mg}");
        // Identical planar sole positions: by symmetry each carries m g / 2.
        assert!((W[1] - mg / 2.0).abs() <= 1e-6 * mg, "{spec}: {}", W[1]);
        // Nothing pushes sideways; the CoP (-m_y / f_z) is inside the sole.
        let limits = &c.config().contacts[0].limits;
        for i in 0..2 {
            assert!(W[3 * i].abs() <= 1e-6 * mg);
            let cop = -W[3 * i + 2] / W[3 * i + 1];
            assert!(cop >= -limits.heel && cop <= limits.toe, "cop {cop}");
        }
    }
}

#[test]
fn static_staggered_double_stance_sums_to_the_weight_with_the_cop_inside() {
    // Left foot forward, right foot back, both soles flat.
    let (a, b) = (leg(-0.25, -0.3), leg(0.45, -0.5));
    let q = [a[0], a[1], a[2], b[0], b[1], b[2]];
    let (c, mg) = stance("c_runner_sea", [0.0, 0.75, 0.0], q);
    let W = c.contact_wrenches();
    // Flat soles: sole axes are world axes, so the normal forces carry the weight.
    let sum = W[1] + W[4];
    assert!((sum - mg).abs() <= 1e-6 * mg, "{sum} vs {mg}");
    let sum_fx = W[0] + W[3];
    assert!(sum_fx.abs() <= 1e-6 * mg);
    let limits = &c.config().contacts[0].limits;
    for i in 0..2 {
        assert!(W[3 * i + 1] > 0.0);
        let cop = -W[3 * i + 2] / W[3 * i + 1];
        assert!(
            cop >= -limits.heel - 1e-9 && cop <= limits.toe + 1e-9,
            "cop {cop}"
        );
    }
    // The produced base wrench (CoM coordinates) is m g_0 = (0, m g, 0): the moment row
    // about the CoM vanishes.
    let kin = c.contact_kinematics();
    for (r, want) in [0.0, mg, 0.0].into_iter().enumerate() {
        let produced: f64 = (0..2)
            .map(|i| {
                (0..3)
                    .map(|a| kin[i].J_u[a * 3 + r] * W[3 * i + a])
                    .sum::<f64>()
            })
            .sum();
        assert!(
            (produced - want).abs() <= 1e-6 * mg,
            "row {r}: {produced} vs {want}"
        );
    }
}

#[test]
fn random_configurations_keep_friction_and_cop_and_match_clarabel() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut c = controller("c_runner_vea");
    let cfg = c.config().clone();
    let limits: Vec<_> = cfg.contacts.iter().map(|c| c.limits).collect();
    // The same controller with eps = 1e-3: there W_C itself is compared with clarabel.
    let mut cfg3 = cfg.clone();
    cfg3.regularization = 1e-3;
    let mut c3 = Controller::<NJ>::instantaneous(&model(), cfg3).unwrap();
    let mut max_err: f64 = 0.0;
    let mut max_err3: f64 = 0.0;
    let mut active = 0;
    for case in 0..60 {
        let u = |rng: &mut ChaCha8Rng, a: f64| rng.random_range(-a..a);
        let (a, b) = (
            leg(u(&mut rng, 0.6), -rng.random_range(0.1..1.2)),
            leg(u(&mut rng, 0.6), -rng.random_range(0.1..1.2)),
        );
        let mut q = [a[0], a[1], a[2], b[0], b[1], b[2]];
        for v in &mut q {
            *v += u(&mut rng, 0.1);
        }
        let mut meas: Measurement<NJ> = at_rest([u(&mut rng, 0.2), 0.8, u(&mut rng, 0.3)], q);
        for j in 0..NJ {
            meas.q_dot[j] = u(&mut rng, 1.0);
            meas.theta[j] = q[j] + u(&mut rng, 0.2);
            meas.theta_dot[j] = u(&mut rng, 1.0);
        }
        meas.base_velocity = [u(&mut rng, 0.5), u(&mut rng, 0.5), u(&mut rng, 0.5)];
        let mode = |rng: &mut ChaCha8Rng| {
            if rng.random_range(0.0..1.0) < 0.75 {
                ContactMode::Balancing
            } else {
                ContactMode::Interaction
            }
        };
        let feet: Vec<FootReference> = (0..2)
            .map(|_| FootReference {
                mode: mode(&mut rng),
                goal: FootGoal {
                    pose: [u(&mut rng, 0.3), u(&mut rng, 0.2), u(&mut rng, 0.2)],
                    twist: [0.0; 3],
                },
            })
            .collect();
        let balance = BalanceReference {
            com: [u(&mut rng, 0.3), 0.8 + u(&mut rng, 0.1)],
            com_vel: [u(&mut rng, 0.3), u(&mut rng, 0.3)],
            com_acc: [u(&mut rng, 1.0), u(&mut rng, 1.0)],
            pitch: u(&mut rng, 0.3),
            pitch_rate: 0.0,
            pitch_acc: 0.0,
        };
        let r = Reference {
            balance,
            feet: &feet,
            schedule: None,
        };
        let cmd = c.tick(&meas, &r).unwrap();
        assert!(
            matches!(cmd.status.distribution, DistributionStatus::Solved { .. }),
            "case {case}"
        );
        let W = c.contact_wrenches().to_vec();
        let kin = c.contact_kinematics();
        for i in 0..2 {
            if feet[i].mode == ContactMode::Balancing {
                let v = violation(&W[3 * i..3 * i + 3], &limits[i]);
                assert!(v <= 1e-6, "case {case}: contact {i} violates eq. 3 by {v}");
                if v > -1e-6 {
                    active += 1;
                }
            }
        }
        // tau_d = -sum_i J_C,i,q^T W_C,i and tau_m within the limits.
        for j in 0..NJ {
            let tau: f64 = -(0..2)
                .map(|i| {
                    (0..3)
                        .map(|a| kin[i].J_q[a * NJ + j] * W[3 * i + a])
                        .sum::<f64>()
                })
                .sum::<f64>();
            assert!((tau - cmd.tau_d[j]).abs() <= 1e-9 * (1.0 + tau.abs()));
            let max = cfg.joints[j].params.tau_m_max.unwrap();
            assert!(cmd.tau_m[j].is_finite() && cmd.tau_m[j].abs() <= max);
        }
        // The distribution equals clarabel on the same eq. 11 problem (eps = 1e-8 here is
        // too small for clarabel's accuracy; compare the produced task wrench instead of
        // W_C in the weakly determined directions, and W_C itself only where it is unique).
        let J: Vec<[f64; 9]> = kin.iter().map(|k| k.J_u).collect();
        let modes: Vec<ContactMode> = feet.iter().map(|f| f.mode).collect();
        let xr = clarabel_distribution(
            &J,
            c.task_wrench(),
            &modes,
            &limits,
            cfg.com_weight,
            cfg.interaction_weight,
            cfg.regularization,
        );
        let produce = |x: &[f64]| -> [f64; 3] {
            core::array::from_fn(|r| {
                (0..2)
                    .map(|i| (0..3).map(|a| J[i][a * 3 + r] * x[3 * i + a]).sum::<f64>())
                    .sum()
            })
        };
        let (p, pr) = (produce(&W), produce(&xr));
        for r in 0..3 {
            let err = (p[r] - pr[r]).abs() / (1.0 + pr[r].abs());
            max_err = max_err.max(err);
            assert!(
                err <= 1e-6,
                "case {case}: base row {r}: {} vs clarabel {}",
                p[r],
                pr[r]
            );
        }
        c3.tick(&meas, &r).unwrap();
        let xr3 = clarabel_distribution(
            &J,
            c3.task_wrench(),
            &modes,
            &limits,
            cfg.com_weight,
            cfg.interaction_weight,
            1e-3,
        );
        for (a, b) in c3.contact_wrenches().iter().zip(&xr3) {
            let err = (a - b).abs() / (1.0 + b.abs());
            max_err3 = max_err3.max(err);
            assert!(err <= 1e-6, "case {case}: W_C {a} vs clarabel {b}");
        }
    }
    assert!(
        active >= 10,
        "only {active} contacts with an active eq. 3 row"
    );
    eprintln!(
        "max relative deviation from clarabel: base wrench {max_err:e}, W_C (eps 1e-3) {max_err3:e}; {active} active contacts"
    );
}
