//! The balancer's coordinates and signs against the rigid-body dynamics of the model: m g_0
//! in CoM coordinates, static equilibrium of the commanded wrenches and torques, Newton's
//! law for the CoM compliance, and the direction of the foot compliance.
#![allow(non_snake_case)]
use crate::controller_support;

use controller_support::*;
use mpc_runtime::balancer::{BalanceReference, Balancer, FootGoal, base_from_com};
use mpc_runtime::controller::{Controller, FootReference, Reference};
use mpc_runtime::mpc::ContactMode;
use mpc_runtime::robot::{JacobianFrame, RobotState, planar};
use nalgebra::DMatrix;

fn q_of(a: [f64; 3], b: [f64; 3]) -> [f64; NJ] {
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

/// Generalized force in the model's coordinates of contact wrenches `W` (sole axes) applied
/// at the soles flagged in `applied`, plus the joint torques `tau`.
fn generalized_force(state: &RobotState, W: &[f64], applied: &[bool], tau: &[f64; NJ]) -> Vec<f64> {
    let model = state.model();
    let n = model.n_dof();
    let mut force = vec![0.0; n];
    force[3..].copy_from_slice(tau);
    let mut j6 = DMatrix::zeros(6, n);
    let mut j3 = DMatrix::zeros(3, n);
    for (i, name) in ["left_sole", "right_sole"].iter().enumerate() {
        if !applied[i] {
            continue;
        }
        state
            .frame_jacobian(model.frame(name).unwrap(), JacobianFrame::Local, &mut j6)
            .unwrap();
        planar::planar_rows(&j6, &mut j3).unwrap();
        for c in 0..n {
            force[c] += (0..3).map(|a| j3[(a, c)] * W[3 * i + a]).sum::<f64>();
        }
    }
    force
}

#[test]
fn gravity_in_com_coordinates_is_m_g0_with_no_joint_part() {
    let model = model();
    let mut state = RobotState::new(&model);
    let balancer = Balancer::new(config("c_runner_sea").balancer, vec![]).unwrap();
    let n = model.n_dof();
    let mut Jc = DMatrix::zeros(3, n);
    for (k, pitch) in [0.0, 0.3, -0.5].into_iter().enumerate() {
        let mut y = vec![0.1, 0.8, pitch];
        y.extend(q_of(leg(0.2 * k as f64, -0.4), leg(-0.3, -0.9)));
        state.update(&y, &vec![0.0; n]).unwrap();
        let task = balancer
            .com_task(&state, &BalanceReference::default())
            .unwrap();
        let mg = state.total_mass() * 9.81;
        for (got, want) in task.g_x.iter().zip([0.0, mg, 0.0]) {
            assert!((got - want).abs() < 1e-9 * mg, "{got} vs {want}");
        }
        // g_q = L_q^T m g_0: nothing is left for the joints.
        state.com_jacobian(&mut Jc).unwrap();
        let g = state.gravity_forces();
        for j in 0..NJ {
            let Lq = Jc[(0, 3 + j)] * task.g_x[0] + Jc[(2, 3 + j)] * task.g_x[1];
            assert!((g[3 + j] - Lq).abs() < 1e-9 * mg, "joint {j}");
        }
        // L_b^-1 inverts the base block of L.
        let T = base_from_com(task.r);
        let Lb = [
            [Jc[(0, 0)], Jc[(0, 1)], Jc[(0, 2)]],
            [Jc[(2, 0)], Jc[(2, 1)], Jc[(2, 2)]],
            [0.0, 0.0, 1.0],
        ];
        for r in 0..3 {
            for c in 0..3 {
                let v: f64 = (0..3).map(|k| Lb[r][k] * T[k * 3 + c]).sum();
                assert!((v - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}

/// One tick; returns the controller and the model's acceleration under the commanded
/// torques and the wrenches of the `applied` contacts.
/// Weight of the foot rows of eq. 11 here: high, so that the foot wrench is realized to a
/// few % (the spec's weight 10 trades it against the base rows).
const INTERACTION_WEIGHT: f64 = 100.0;

fn accelerate(
    base: [f64; 3],
    q: [f64; NJ],
    balance: impl Fn([f64; 2]) -> BalanceReference,
    feet: &[FootReference; 2],
    applied: [bool; 2],
) -> (Controller<NJ>, Vec<f64>) {
    let mut cfg = config("c_runner_sea");
    cfg.interaction_weight = INTERACTION_WEIGHT;
    let mut c = Controller::<NJ>::instantaneous(&model(), cfg).unwrap();
    let meas = at_rest(base, q);
    let r0 = Reference {
        balance: hold([0.0, 0.0], base[2]),
        feet,
        schedule: None,
    };
    let _ = c.tick(&meas, &r0);
    let com = c.robot_state().com();
    let r = Reference {
        balance: balance([com.x, com.z]),
        ..r0
    };
    let cmd = c.tick(&meas, &r).unwrap();
    let mut state = c.robot_state().clone();
    let force = generalized_force(&state, c.contact_wrenches(), &applied, &cmd.tau_d);
    let mut nu_dot = vec![0.0; state.model().n_dof()];
    state.forward_dynamics(&force, &mut nu_dot).unwrap();
    (c, nu_dot)
}

#[test]
fn static_stance_commands_are_an_equilibrium() {
    for q in [
        q_of(leg(0.3, -0.6), leg(0.3, -0.6)),
        q_of(leg(-0.25, -0.3), leg(0.45, -0.5)),
    ] {
        let feet = standing_feet();
        let (_, nu_dot) = accelerate(
            [0.0, 0.76, 0.0],
            q,
            |com| hold(com, 0.0),
            &feet,
            [true, true],
        );
        let max = nu_dot.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // 1e-6 of g: the residual of eps = 1e-8 in the distribution.
        assert!(max < 1e-5, "static stance accelerates: {nu_dot:?}");
    }
}

#[test]
fn the_com_obeys_the_compliance_and_the_feed_forward() {
    let cfg = config("c_runner_sea");
    let (K, D) = (cfg.balancer.K_com, cfg.balancer.D_com);
    let feet = standing_feet();
    let offset = [0.01, -0.008];
    let a_d = [0.3, -0.2];
    let (c, nu_dot) = accelerate(
        [0.0, 0.76, 0.0],
        q_of(leg(-0.25, -0.3), leg(0.45, -0.5)),
        |com| BalanceReference {
            com: [com[0] + offset[0], com[1] + offset[1]],
            com_vel: [0.05, 0.0],
            com_acc: a_d,
            ..BalanceReference::default()
        },
        &feet,
        [true, true],
    );
    let state = c.robot_state();
    let m = state.total_mass();
    let mut Jc = DMatrix::zeros(3, state.model().n_dof());
    state.com_jacobian(&mut Jc).unwrap();
    // At rest J_com_dot nu = 0, so the CoM acceleration is J_com nu_dot.
    let acc = [
        (0..nu_dot.len())
            .map(|k| Jc[(0, k)] * nu_dot[k])
            .sum::<f64>(),
        (0..nu_dot.len())
            .map(|k| Jc[(2, k)] * nu_dot[k])
            .sum::<f64>(),
    ];
    // e = -offset, e_dot = -com_vel: m a = m a_d - K e - D e_dot.
    let e_dot = [-0.05, 0.0];
    for a in 0..2 {
        let want = a_d[a] - (K[a] * -offset[a] + D[a] * e_dot[a]) / m;
        assert!(
            (acc[a] - want).abs() < 1e-6 * (1.0 + want.abs()),
            "axis {a}: {} vs {want}",
            acc[a]
        );
    }
}

#[test]
fn an_interaction_foot_is_pulled_toward_its_goal() {
    let q = q_of(leg(0.2, -0.6), leg(0.2, -0.6));
    for dx in [0.04, -0.04] {
        let mut c = Controller::<NJ>::instantaneous(&model(), config("c_runner_sea")).unwrap();
        let _ = c.tick(
            &at_rest([0.0, 0.78, 0.0], q),
            &Reference {
                balance: hold([0.0, 0.0], 0.0),
                feet: &standing_feet(),
                schedule: None,
            },
        );
        let pose = c.contact_kinematics()[1].pose;
        let feet = [
            FootReference::default(),
            FootReference {
                mode: ContactMode::Interaction,
                goal: FootGoal {
                    pose: [pose[0] + dx, pose[1] + 0.03, pose[2]],
                    twist: [0.0; 3],
                },
            },
        ];
        let (c, nu_dot) = accelerate(
            [0.0, 0.78, 0.0],
            q,
            |com| hold(com, 0.0),
            &feet,
            [true, false],
        );
        // Right sole acceleration (world x, z) at rest: J nu_dot.
        let state = c.robot_state();
        let n = state.model().n_dof();
        let mut j6 = DMatrix::zeros(6, n);
        state
            .frame_jacobian(
                state.model().frame("right_sole").unwrap(),
                JacobianFrame::World,
                &mut j6,
            )
            .unwrap();
        let ax: f64 = (0..n).map(|k| j6[(0, k)] * nu_dot[k]).sum();
        let az: f64 = (0..n).map(|k| j6[(2, k)] * nu_dot[k]).sum();
        assert!(ax * dx > 0.0, "dx {dx}: a_x {ax}");
        assert!(az > 0.0, "lift: a_z {az}");
        // The foot wrench is in the contact rows of W_T, and the right wrench tracks it.
        let W_T = c.task_wrench();
        let W_C = c.contact_wrenches();
        assert!(W_T[6] * dx < 0.0);
        for a in 0..3 {
            assert!((W_C[3 + a] - W_T[6 + a]).abs() < 0.05 * (1.0 + W_T[6 + a].abs()));
        }
    }
}
