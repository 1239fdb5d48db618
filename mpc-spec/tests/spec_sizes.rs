//! Problem sizes and the horizon check (eq. 35) of the shipped specs, counted by hand.

use mpc_spec::formulation::contact_wrench_rows;
use mpc_spec::horizon::{horizon_check, t_min};
use mpc_spec::sizes::{ProblemSizes, contact_rows_per_contact};
use mpc_spec::{Actuator, Hardness, Joint, Spec};

fn load(name: &str) -> Spec {
    let path = format!("{}/../specs/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Spec::load(path).unwrap()
}

#[test]
fn planar_sizes() {
    let spec = load("c_runner_sea");
    let s = ProblemSizes::of(&spec);
    // 6 joints, 2 contacts, N = 10; 5 rows per planar contact and stage.
    assert_eq!((s.n, s.n_c, s.N, s.wrench_dim), (6, 2, 10, 3));
    assert_eq!(s.task_dim, 3 + 3 * 2);
    assert_eq!(s.plan, 60);
    assert_eq!(s.motor_torque_bounds, 60);
    assert_eq!(s.motor_velocity_rows, 60);
    assert_eq!(s.spring_torque_rows, 60);
    assert_eq!(s.contact_rows_per_contact, 5);
    assert_eq!(s.contact_rows, 10 * 2 * 5);
    assert_eq!(s.rows, 60 + 60 + 100);
    // Velocity, spring torque and contact rows are soft in the shipped spec.
    assert_eq!(s.slacks, 220);
    assert_eq!(s.variables, 280);
}

#[test]
fn spatial_sizes() {
    let spec = load("humanoid_3d");
    let s = ProblemSizes::of(&spec);
    assert_eq!((s.n, s.n_c, s.N, s.wrench_dim), (12, 2, 15, 6));
    assert_eq!(s.task_dim, 6 + 6 * 2);
    assert_eq!(s.plan, 180);
    assert_eq!(s.motor_torque_bounds, 180);
    assert_eq!(s.contact_rows_per_contact, 9);
    assert_eq!(s.contact_rows, 15 * 2 * 9);
    assert_eq!(s.rows, 180 + 180 + 270);
    assert_eq!(s.slacks, 630);
    assert_eq!(s.variables, 810);
}

#[test]
fn slacks_follow_the_hardness_of_each_kind() {
    let mut spec = load("c_runner_sea");
    let cases = [
        // (velocity, spring, contact) -> slacks
        ((Hardness::Hard, Hardness::Hard, Hardness::Hard), 0),
        ((Hardness::Soft, Hardness::Hard, Hardness::Hard), 60),
        ((Hardness::Hard, Hardness::Soft, Hardness::Hard), 60),
        ((Hardness::Hard, Hardness::Hard, Hardness::Soft), 100),
        ((Hardness::Soft, Hardness::Hard, Hardness::Soft), 160),
    ];
    for ((v, t, c), slacks) in cases {
        spec.constraints.motor_velocity = v;
        spec.constraints.spring_torque = t;
        spec.constraints.contact = c;
        let s = ProblemSizes::of(&spec);
        assert_eq!(s.slacks, slacks, "{v:?} {t:?} {c:?}");
        assert_eq!(s.variables, 60 + slacks);
        assert_eq!(s.rows, 220, "hardness does not change the row count");
    }
}

#[test]
fn rows_per_contact_match_the_formulation() {
    for name in ["c_runner_sea", "humanoid_3d"] {
        let spec = load(name);
        let (g_c, lower, upper) = contact_wrench_rows(&spec, 0);
        assert_eq!(
            g_c.nrows(),
            contact_rows_per_contact(spec.wrench_dim),
            "{name}"
        );
        assert_eq!(g_c.ncols(), spec.wrench_dim);
        // Exactly one two-sided row (the normal force), the rest one-sided.
        let two_sided = (0..g_c.nrows())
            .filter(|&r| lower[r].is_finite() && upper[r].is_finite())
            .count();
        assert_eq!(two_sided, 1, "{name}");
    }
}

#[test]
fn sizes_of_an_unvalidated_spec_do_not_panic() {
    let mut spec = load("c_runner_sea");
    spec.horizon.steps = usize::MAX;
    spec.wrench_dim = 4;
    let s = ProblemSizes::of(&spec);
    assert_eq!(s.plan, usize::MAX);
    assert_eq!(s.contact_rows_per_contact, 0);
    assert_eq!(s.variables, usize::MAX);
}

#[test]
fn paper_horizon_estimate() {
    // Sec. VI.D: tau_max 200 N m, theta_dot_max 5.2 rad/s, K 480 N m/rad.
    let spec = load("c_runner_sea");
    let h = horizon_check(&spec);
    let expected = 200.0 / (480.0 * 5.2);
    assert!((h.t_min - expected).abs() < 1e-15);
    assert!((h.t_min - 0.0801).abs() < 5e-5, "{}", h.t_min);
    assert_eq!(format!("{:.3}", h.t_min), "0.080");
    assert_eq!(h.joint, "left_hip", "ties report the first joint");
    assert!((h.horizon - 0.1).abs() < 1e-15);
    assert!(h.sufficient);
}

#[test]
fn horizon_check_reports_the_slowest_joint() {
    let mut spec = load("c_runner_vea");
    // right_knee: softer spring, so it needs the longest preview.
    spec.joints[4].stiffness = 240.0;
    let h = horizon_check(&spec);
    assert_eq!(h.joint, "right_knee");
    assert!((h.t_min - 200.0 / (240.0 * 5.2)).abs() < 1e-15);
    assert!(h.t_min > h.horizon);
    assert!(!h.sufficient);
    // Per-joint estimate, independent of the damping (eq. 35 is the conservative D = 0 case).
    let j = Joint {
        name: "x".into(),
        actuator: Actuator::ViscoElastic,
        motor_inertia: 1.0,
        stiffness: 1000.0,
        damping: 50.0,
        motor_torque_max: 100.0,
        motor_velocity_max: 2.0,
        spring_torque_max: 50.0,
    };
    assert_eq!(t_min(&j), 0.025);
    // A horizon exactly at t_min counts as sufficient despite rounding of steps * dt.
    let mut spec = load("c_runner_sea");
    for j in &mut spec.joints {
        j.spring_torque_max = 0.07 * j.stiffness * j.motor_velocity_max;
    }
    spec.horizon.steps = 7;
    let h = horizon_check(&spec);
    assert!((h.t_min - 0.07).abs() < 1e-15);
    assert!(h.sufficient, "{} vs {}", h.horizon, h.t_min);
}

#[test]
fn every_shipped_spec_has_a_sufficient_horizon() {
    for name in ["c_runner_sea", "c_runner_vea", "humanoid_3d"] {
        let h = horizon_check(&load(name));
        assert!(h.sufficient, "{name}: {h:?}");
    }
    let h = horizon_check(&load("humanoid_3d"));
    // hip_yaw: 120 / (800 * 6) = 0.025 s, equal to the knee; the first one is reported.
    assert_eq!(h.joint, "left_hip_yaw");
    assert!((h.t_min - 0.025).abs() < 1e-15);
}
