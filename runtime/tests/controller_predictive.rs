//! The predictive path without a generated solver: the extrapolation of Sec. VI.C against
//! its analytic solution, and the parameter layout, hand-over and fallback of the tick with
//! a recording mock solver.
#![allow(non_snake_case)]
use crate::controller_support;

use controller_support::mock::{Mock, N};
use controller_support::*;
use mpc_runtime::balancer::{
    BalanceReference, Balancer, BalancerGains, FootGoal, compliance_wrench,
};
use mpc_runtime::controller::{
    Controller, DistributionStatus, DynSolver, Extrapolation, Failure, FootReference, Reference,
    TickErrorKind, expm3,
};
use mpc_runtime::mpc::{ContactMode, MpcStatus};

/// Closed-form solution of L e'' + D e' + K e = w (underdamped): (e, e_dot).
fn analytic(L: f64, K: f64, D: f64, w: f64, e0: f64, v0: f64, t: f64) -> (f64, f64) {
    let s = D / (2.0 * L);
    let wd = (K / L - s * s).sqrt();
    let (x0, einf) = (e0 - w / K, w / K);
    let b = (v0 + s * x0) / wd;
    let (c, sn, ex) = ((wd * t).cos(), (wd * t).sin(), (-s * t).exp());
    let x = ex * (x0 * c + b * sn);
    let v = ex * (-s * (x0 * c + b * sn) + wd * (-x0 * sn + b * c));
    (einf + x, v)
}

#[test]
fn extrapolation_matches_the_analytic_error_dynamics_under_a_constant_wrench() {
    let gains = BalancerGains {
        K_com: [1500.0, 2000.0, 300.0],
        D_com: [150.0, 200.0, 30.0],
    };
    let Lambda = [31.0, 31.0, 1.7];
    let (e0, v0, w) = ([0.05, -0.02, 0.1], [-0.1, 0.3, 0.0], [20.0, -35.0, 4.0]);
    let mut ex = Extrapolation::new(40, 0.01);
    ex.run(&e0, &v0, &Lambda, &gains, &w);
    for k in 0..=40 {
        let t = k as f64 * 0.01;
        for a in 0..3 {
            let (L, K, D) = (Lambda[a], gains.K_com[a], gains.D_com[a]);
            let (e, v) = analytic(L, K, D, w[a], e0[a], v0[a], t);
            assert!((ex.e[k][a] - e).abs() < 1e-10, "e axis {a} stage {k}");
            assert!(
                (ex.e_dot[k][a] - v).abs() < 1e-9,
                "e_dot axis {a} stage {k}"
            );
            // Second and third derivatives against central differences of the analytic e_dot.
            let h = 1e-5;
            let acc = (analytic(L, K, D, w[a], e0[a], v0[a], t + h).1
                - analytic(L, K, D, w[a], e0[a], v0[a], t - h).1)
                / (2.0 * h);
            assert!((ex.e_ddot[k][a] - acc).abs() < 1e-5 * (1.0 + acc.abs()));
            let (ap, am) = (
                (w[a]
                    - D * analytic(L, K, D, w[a], e0[a], v0[a], t + h).1
                    - K * analytic(L, K, D, w[a], e0[a], v0[a], t + h).0)
                    / L,
                (w[a]
                    - D * analytic(L, K, D, w[a], e0[a], v0[a], t - h).1
                    - K * analytic(L, K, D, w[a], e0[a], v0[a], t - h).0)
                    / L,
            );
            let jerk = (ap - am) / (2.0 * h);
            assert!((ex.e_dddot[k][a] - jerk).abs() < 1e-4 * (1.0 + jerk.abs()));
        }
    }
    // It converges to the static deflection w / K.
    let mut long = Extrapolation::new(200, 0.05);
    long.run(&e0, &v0, &Lambda, &gains, &w);
    for a in 0..3 {
        assert!((long.e[200][a] - w[a] / gains.K_com[a]).abs() < 1e-9);
    }
    // No inertia: the error is held.
    let mut held = Extrapolation::new(5, 0.01);
    held.run(&e0, &v0, &[31.0, 31.0, 0.0], &gains, &w);
    assert!(held.e.iter().all(|e| e[2] == e0[2]) && held.e_dot.iter().all(|e| e[2] == 0.0));
}

#[test]
fn expm3_matches_closed_forms() {
    // Nilpotent: expm = I + A t + A^2 t^2 / 2.
    let A = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]];
    let E = expm3(&A, 3.0);
    let want = [[1.0, 3.0, 4.5], [0.0, 1.0, 3.0], [0.0, 0.0, 1.0]];
    for i in 0..3 {
        for j in 0..3 {
            assert!((E[i][j] - want[i][j]).abs() < 1e-12);
        }
    }
    // A rotation generator with a large argument (many squarings).
    let R = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -2.0]];
    let E = expm3(&R, 7.3);
    let (c, s) = (7.3f64.cos(), 7.3f64.sin());
    for (got, want) in [
        (E[0][0], c),
        (E[0][1], -s),
        (E[1][0], s),
        (E[1][1], c),
        (E[2][2], (-14.6f64).exp()),
    ] {
        assert!((got - want).abs() < 1e-11, "{got} vs {want}");
    }
}

#[test]
fn parameters_follow_the_layout_and_the_extrapolation() {
    let mut cfg = config("c_runner_sea");
    cfg.jacobian_damping = 1e-7;
    let gains = cfg.balancer;
    let mut c =
        Controller::<NJ, Mock>::predictive(&model(), cfg.clone(), Mock::new(vec![])).unwrap();
    let l = leg(0.3, -0.6);
    let q0 = [l[0], l[1], l[2], l[0], l[1], l[2]];
    let mut meas = at_rest([0.0, 0.78, 0.02], q0);
    meas.q_dot = [0.1, -0.2, 0.1, 0.1, -0.2, 0.1];
    meas.base_velocity = [0.05, -0.02, 0.1];
    meas.theta = core::array::from_fn(|j| q0[j] + 0.05 * j as f64);
    meas.theta_dot = [0.5, -0.4, 0.3, 0.2, -0.1, 0.0];
    let feet = [
        FootReference::default(),
        FootReference {
            mode: ContactMode::Balancing,
            goal: FootGoal {
                pose: [0.05, 0.1, 0.0],
                twist: [0.0; 3],
            },
        },
    ];
    // Lift the right foot from stage 6 on.
    let mut schedule = vec![ContactMode::Balancing; N * 2];
    for s in 5..N {
        schedule[2 * s + 1] = ContactMode::Interaction;
    }
    let balance = BalanceReference {
        com: [0.03, 0.72],
        com_vel: [0.1, 0.0],
        com_acc: [0.2, -0.1],
        pitch: -0.05,
        pitch_rate: 0.05,
        pitch_acc: 0.3,
    };
    let r = Reference {
        balance,
        feet: &feet,
        schedule: Some(&schedule),
    };
    let cmd = c.tick(&meas, &r).unwrap();
    assert_eq!(
        cmd.status.distribution,
        DistributionStatus::Solved { iterations: 7 }
    );

    let m = c.solver().unwrap();
    let [
        theta,
        theta_dot,
        q,
        q_dot,
        q_ddot,
        _q_dddot,
        J_u,
        J_l,
        w,
        wd,
        wdd,
        tau_prev,
        J_xl,
    ] = &m.p;
    assert_eq!(theta.as_slice(), &meas.theta);
    assert_eq!(theta_dot.as_slice(), &meas.theta_dot);
    assert_eq!(&q[..NJ], &meas.q);
    assert_eq!(&q_dot[..NJ], &meas.q_dot);
    assert!(tau_prev.iter().all(|&t| t == 0.0));
    assert_eq!(m.modes, schedule);
    let kin = c.contact_kinematics();
    for i in 0..2 {
        assert_eq!(&J_u[9 * i..9 * i + 9], &kin[i].J_u);
        assert_eq!(&J_l[9 * i..9 * i + 9], &kin[i].J_l_hip);
    }
    // The CoM-coordinate Jacobian is the hip-held one minus the coupling through the base:
    // J_q = J_hip - J_u J_x,l, with J_hip zero outside the contact's own joints.
    for (i, k) in kin.iter().enumerate() {
        let own = [3 * i, 3 * i + 1, 3 * i + 2];
        for a in 0..3 {
            for j in 0..NJ {
                let hip = own
                    .iter()
                    .position(|&o| o == j)
                    .map_or(0.0, |b| k.J_l_hip[a * 3 + b]);
                let coupled: f64 = (0..3).map(|b| k.J_u[a * 3 + b] * J_xl[b * NJ + j]).sum();
                assert!(
                    (k.J_q[a * NJ + j] - (hip - coupled)).abs() < 1e-12,
                    "contact {i} row {a} joint {j}"
                );
            }
        }
    }
    assert!(J_xl[..2 * NJ].iter().any(|v| v.abs() > 1e-3));
    assert!(J_xl[2 * NJ..].iter().all(|&v| v == 0.0));

    // The base rows of W_T follow the analytic error dynamics; the contact rows hold the
    // foot wrench where the schedule says interaction.
    let balancer = Balancer::new(gains, cfg.contacts.iter().map(|c| c.foot).collect()).unwrap();
    let task = balancer.com_task(c.robot_state(), &balance).unwrap();
    let foot = balancer.foot_wrench(1, &kin[1], &feet[1].goal);
    assert!(foot.iter().any(|v| v.abs() > 1.0));
    for k in 1..=N {
        let t = k as f64 * cfg.horizon_dt;
        let mut e = [0.0; 3];
        let mut v = [0.0; 3];
        for a in 0..3 {
            (e[a], v[a]) = analytic(
                task.Lambda[a],
                gains.K_com[a],
                gains.D_com[a],
                0.0,
                task.e[a],
                task.e_dot[a],
                t,
            );
        }
        let base = task.base_wrench(&compliance_wrench(&gains, &e, &v));
        let row = &w[(k - 1) * 9..k * 9];
        for r in 0..3 {
            assert!(
                (row[r] - base[r]).abs() < 1e-7 * (1.0 + base[r].abs()),
                "stage {k} row {r}"
            );
        }
        assert!(row[3..6].iter().all(|&x| x == 0.0));
        let want: [f64; 3] = if k >= 6 { foot } else { [0.0; 3] };
        assert_eq!(&row[6..9], &want);
        // The rate rows are the derivative of the base rows (central difference).
        let h = 1e-6;
        let at = |t: f64| {
            let mut e = [0.0; 3];
            let mut v = [0.0; 3];
            for a in 0..3 {
                (e[a], v[a]) = analytic(
                    task.Lambda[a],
                    gains.K_com[a],
                    gains.D_com[a],
                    0.0,
                    task.e[a],
                    task.e_dot[a],
                    t,
                );
            }
            task.base_wrench(&compliance_wrench(&gains, &e, &v))
        };
        let (p, mn) = (at(t + h), at(t - h));
        for r in 0..3 {
            let rate = (p[r] - mn[r]) / (2.0 * h);
            let got = wd[(k - 1) * 9 + r];
            assert!(
                (got - rate).abs() < 1e-4 * (1.0 + rate.abs()),
                "rate stage {k} row {r}: {got} vs {rate}"
            );
            assert!(wdd[(k - 1) * 9 + r].is_finite());
        }
    }

    // Standing contacts: the predicted joint motion keeps each sole still given the
    // predicted motion of the CoM coordinates (J_u x_dot + J_l q_dot = 0).
    for k in 1..=N {
        let t = k as f64 * cfg.horizon_dt;
        let mut c_dot = [0.0; 3];
        let mut c_ddot = [0.0; 3];
        let vd = [balance.com_vel[0], balance.com_vel[1], balance.pitch_rate];
        let ad = [balance.com_acc[0], balance.com_acc[1], balance.pitch_acc];
        for a in 0..3 {
            let (e, v) = analytic(
                task.Lambda[a],
                gains.K_com[a],
                gains.D_com[a],
                0.0,
                task.e[a],
                task.e_dot[a],
                t,
            );
            c_dot[a] = vd[a] + ad[a] * t + v;
            c_ddot[a] = ad[a] - (gains.D_com[a] * v + gains.K_com[a] * e) / task.Lambda[a];
        }
        let (nu_b, nu_b_dot) = (c_dot, c_ddot);
        for i in 0..2 {
            for a in 0..3 {
                let base: f64 = (0..3).map(|b| kin[i].J_u[a * 3 + b] * nu_b[b]).sum();
                let legs: f64 = (0..NJ)
                    .map(|j| kin[i].J_q[a * NJ + j] * q_dot[k * NJ + j])
                    .sum();
                assert!(
                    (base + legs).abs() < 1e-6 * (1.0 + base.abs()),
                    "stage {k} contact {i} row {a}"
                );
                let base: f64 = (0..3).map(|b| kin[i].J_u[a * 3 + b] * nu_b_dot[b]).sum();
                let legs: f64 = (0..NJ)
                    .map(|j| kin[i].J_q[a * NJ + j] * q_ddot[k * NJ + j])
                    .sum();
                assert!(
                    (base + legs).abs() < 1e-6 * (1.0 + base.abs()),
                    "accel stage {k} contact {i} row {a}"
                );
            }
        }
    }

    // Stage 0 of the plan reaches ES-pi: tau_m = B/K tau_d'' + tau_d - D_eta (theta' - tau_d'/K).
    for j in 0..NJ {
        let p = &cfg.joints[j].params;
        let (td, tdd, tddd) = (Mock::plan_tau_d(1, 0, j), -(j as f64), 50.0 + j as f64);
        assert_eq!(cmd.tau_d[j], td);
        let want = p.B / p.K * tddd + td - p.motor_damping() * (meas.theta_dot[j] - tdd / p.K);
        let want = want.clamp(-p.tau_m_max.unwrap(), p.tau_m_max.unwrap());
        assert!(
            (cmd.tau_m[j] - want).abs() < 1e-9,
            "joint {j}: {} vs {want}",
            cmd.tau_m[j]
        );
    }
}

#[test]
fn solver_failures_fall_back_to_the_shifted_plan() {
    // One tick per horizon stage: the fallback lands exactly on the plan's stages.
    let mut cfg = config("c_runner_vea");
    cfg.dt = cfg.horizon_dt;
    let statuses = vec![
        MpcStatus::Solved,
        MpcStatus::MaxIterations,
        MpcStatus::Infeasible,
        MpcStatus::Solved,
    ];
    let mut c =
        Controller::<NJ, Mock>::predictive(&model(), cfg.clone(), Mock::new(statuses)).unwrap();
    let l = leg(0.3, -0.6);
    let meas = at_rest([0.0, 0.78, 0.0], [l[0], l[1], l[2], l[0], l[1], l[2]]);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.02, 0.74], 0.0),
        feet: &feet,
        schedule: None,
    };
    let first = c.tick(&meas, &r).unwrap();
    for (tick, failure) in [(1, MpcStatus::MaxIterations), (2, MpcStatus::Infeasible)] {
        let cmd = c.tick(&meas, &r).unwrap();
        assert_eq!(
            cmd.status.distribution,
            DistributionStatus::Fallback {
                failure: Failure::Mpc(failure),
                stage: tick
            }
        );
        for j in 0..NJ {
            assert_eq!(cmd.tau_d[j], Mock::plan_tau_d(1, tick, j));
            assert!(cmd.tau_m[j].is_finite());
        }
        assert_eq!(c.solver().unwrap().resets, tick);
    }
    // tau_-1 is the command applied last tick; a later solve takes over again.
    let prev = c.tick(&meas, &r).unwrap();
    assert_eq!(
        prev.status.distribution,
        DistributionStatus::Solved { iterations: 7 }
    );
    assert_eq!(prev.tau_d[0], Mock::plan_tau_d(4, 0, 0));
    let _ = c.tick(&meas, &r).unwrap();
    assert_eq!(c.solver().unwrap().p[11].as_slice(), &prev.tau_m);
    assert_ne!(first.tau_m, prev.tau_m);
    // A schedule of the wrong length is an input error with the safe command.
    let short = [ContactMode::Balancing; 3];
    let e = c
        .tick(
            &meas,
            &Reference {
                schedule: Some(&short),
                ..r
            },
        )
        .unwrap_err();
    assert!(matches!(e.kind, TickErrorKind::InvalidReference(_)));
    assert!(e.command.tau_m.iter().all(|t| t.is_finite()));
}

#[test]
fn fallback_clips_and_exhausts_the_plan() {
    let mut statuses = vec![MpcStatus::Solved];
    statuses.extend([MpcStatus::NumericalError; N + 3]);
    let mut cfg = config("c_runner_sea");
    cfg.dt = cfg.horizon_dt;
    let mut c =
        Controller::<NJ, Mock>::predictive(&model(), cfg.clone(), Mock::new(statuses)).unwrap();
    let l = leg(0.3, -0.6);
    let meas = at_rest([0.0, 0.78, 0.0], [l[0], l[1], l[2], l[0], l[1], l[2]]);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.02, 0.74], 0.0),
        feet: &feet,
        schedule: None,
    };
    c.tick(&meas, &r).unwrap();
    let mut last = None;
    for tick in 1..=N + 3 {
        let cmd = c.tick(&meas, &r).unwrap();
        let stage = tick.min(N);
        assert_eq!(
            cmd.status.distribution,
            DistributionStatus::Fallback {
                failure: Failure::Mpc(MpcStatus::NumericalError),
                stage
            }
        );
        last = Some(cmd);
    }
    let last = last.unwrap();
    for j in 0..NJ {
        assert_eq!(last.tau_d[j], Mock::plan_tau_d(1, N, j));
    }
    // A plan beyond the spring torque bound is clipped to it: 25 solved plans (values
    // 10 s + k > 200 N m), then a failure.
    let mut statuses = vec![MpcStatus::Solved; 25];
    statuses.push(MpcStatus::MaxIterations);
    let mut c =
        Controller::<NJ, Mock>::predictive(&model(), cfg.clone(), Mock::new(statuses)).unwrap();
    for _ in 0..25 {
        c.tick(&meas, &r).unwrap();
    }
    let cmd = c.tick(&meas, &r).unwrap();
    for j in 0..NJ {
        let max = cfg.joints[j].spring_torque_max;
        assert!(Mock::plan_tau_d(25, 1, j) > max);
        assert_eq!(cmd.tau_d[j], max);
    }
}

#[test]
fn a_solver_behind_dyn_drives_the_same_tick() {
    let mut mock = Mock::new(vec![]);
    let l = leg(0.3, -0.6);
    let meas = at_rest([0.0, 0.78, 0.0], [l[0], l[1], l[2], l[0], l[1], l[2]]);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.02, 0.74], 0.0),
        feet: &feet,
        schedule: None,
    };
    let cmd = {
        let mut c = Controller::<NJ, DynSolver>::predictive(
            &model(),
            config("c_runner_vea"),
            DynSolver(&mut mock),
        )
        .unwrap();
        c.tick(&meas, &r).unwrap()
    };
    assert_eq!(mock.solves, 1);
    assert_eq!(mock.p[0].as_slice(), &meas.theta);
    for j in 0..NJ {
        assert_eq!(cmd.tau_d[j], Mock::plan_tau_d(1, 0, j));
    }
}

#[test]
fn fallback_interpolates_between_stages_at_the_tick_rate() {
    // 1 ms ticks, 10 ms stages: after m failed ticks the reference is the plan at m ms.
    let cfg = config("c_runner_sea");
    assert_eq!((cfg.dt, cfg.horizon_dt), (1e-3, 1e-2));
    let mut statuses = vec![MpcStatus::Solved];
    statuses.extend([MpcStatus::MaxIterations; 150]);
    let mut c = Controller::<NJ, Mock>::predictive(&model(), cfg, Mock::new(statuses)).unwrap();
    let l = leg(0.3, -0.6);
    let meas = at_rest([0.0, 0.78, 0.0], [l[0], l[1], l[2], l[0], l[1], l[2]]);
    let feet = standing_feet();
    let r = Reference {
        balance: hold([0.02, 0.74], 0.0),
        feet: &feet,
        schedule: None,
    };
    c.tick(&meas, &r).unwrap();
    for m in 1..=150usize {
        let cmd = c.tick(&meas, &r).unwrap();
        let t = (m as f64 * 0.1).min(N as f64);
        let stage = (t.floor() as usize).min(N);
        assert_eq!(
            cmd.status.distribution,
            DistributionStatus::Fallback {
                failure: Failure::Mpc(MpcStatus::MaxIterations),
                stage
            }
        );
        for j in 0..NJ {
            // The mock's plan is linear in the stage: 10 + k + 0.1 j.
            let want = 10.0 + t + 0.1 * j as f64;
            assert!(
                (cmd.tau_d[j] - want).abs() < 1e-9,
                "tick {m} joint {j}: {}",
                cmd.tau_d[j]
            );
        }
    }
}
