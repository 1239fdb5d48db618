//! Test specs written inline (shared by the model, formulation and equivalence tests through
//! `#[path]`): a C-Runner-like planar biped (series- and visco-elastic variants), a spatial
//! biped with six joints per leg, each optionally with hard velocity/torque/contact rows.
#![allow(dead_code, non_snake_case)]

use mpc_spec::Spec;
use serde_json::{Value, json};

fn joint(name: &str, b: f64, k: f64, d: f64, tau_m: f64, vel: f64, tau: f64) -> Value {
    json!({
        "name": name,
        "actuator": if d > 0.0 { "visco_elastic" } else { "series_elastic" },
        "motor_inertia": b, "stiffness": k, "damping": d,
        "motor_torque_max": tau_m, "motor_velocity_max": vel, "spring_torque_max": tau,
    })
}

fn constraints(hard: bool) -> Value {
    let h = if hard { "hard" } else { "soft" };
    json!({
        "motor_torque": "hard", "motor_velocity": h, "spring_torque": h, "contact": h,
        "soft_weight": 1e4,
    })
}

/// Planar C-Runner-like biped: 6 joints, 2 feet, base (x, z, pitch), wrench (fx, fz, my).
pub fn planar(visco: bool, hard: bool) -> Spec {
    let d = |v: f64| if visco { v } else { 0.0 };
    let mut joints = Vec::new();
    for side in ["left", "right"] {
        joints.push(joint(
            &format!("{side}_hip"),
            1.62,
            480.0,
            d(30.0),
            400.0,
            5.2,
            200.0,
        ));
        joints.push(joint(
            &format!("{side}_knee"),
            1.62,
            480.0,
            d(30.0),
            400.0,
            5.2,
            200.0,
        ));
        joints.push(joint(
            &format!("{side}_ankle"),
            0.5,
            300.0,
            d(8.0),
            150.0,
            8.0,
            100.0,
        ));
    }
    let contact = |side: &str| {
        json!({
            "name": format!("{side}_foot"),
            "joints": [format!("{side}_hip"), format!("{side}_knee"), format!("{side}_ankle")],
            "friction": 0.7, "cop": { "heel": 0.05, "toe": 0.15 },
            "normal_force_min": 0.0, "normal_force_max": 2000.0,
        })
    };
    let spec = json!({
        "name": format!("planar_{}{}", if visco { "vea" } else { "sea" }, if hard { "_hard" } else { "" }),
        "horizon": { "steps": 10, "dt": 0.01 },
        "base_dofs": 3, "wrench_dim": 3,
        "joints": joints,
        "contacts": [contact("left"), contact("right")],
        "cost": {
            "task": { "com": [1.0, 1.0, 10.0], "interaction": 10.0 },
            "task_rate": { "com": [1e-3, 1e-3, 1e-2], "interaction": 1e-2 },
            "task_accel": { "com": [1e-7, 1e-7, 1e-6], "interaction": 1e-6 },
            "regularization": { "motor_torque": 1e-4, "motor_torque_rate": 1e-7, "motor_velocity": 1e-2 },
            "jacobian_damping": 1e-3,
        },
        "constraints": constraints(hard),
    });
    Spec::parse(&spec.to_string()).expect("inline planar spec parses")
}

/// Spatial biped: 12 joints (hip yaw, roll, pitch, knee, ankle pitch, roll per leg).
pub fn spatial(hard: bool) -> Spec {
    let names = [
        "hip_yaw",
        "hip_roll",
        "hip_pitch",
        "knee",
        "ankle_pitch",
        "ankle_roll",
    ];
    let mut joints = Vec::new();
    for side in ["left", "right"] {
        for (i, n) in names.iter().enumerate() {
            let (b, k, d) = if i < 4 {
                (1.2, 600.0, 10.0)
            } else {
                (0.4, 300.0, 0.0)
            };
            joints.push(joint(&format!("{side}_{n}"), b, k, d, 300.0, 6.0, 150.0));
        }
    }
    let contact = |side: &str| {
        json!({
            "name": format!("{side}_foot"),
            "joints": names.iter().map(|n| format!("{side}_{n}")).collect::<Vec<_>>(),
            "friction": 0.8, "cop": { "heel": 0.06, "toe": 0.14, "side": 0.05 },
            "normal_force_min": 0.0, "normal_force_max": 3000.0,
        })
    };
    let spec = json!({
        "name": format!("spatial{}", if hard { "_hard" } else { "" }),
        "horizon": { "steps": 8, "dt": 0.01 },
        "base_dofs": 6, "wrench_dim": 6,
        "joints": joints,
        "contacts": [contact("left"), contact("right")],
        "cost": {
            "task": { "com": [1.0, 1.0, 1.0, 10.0, 10.0, 10.0], "interaction": 10.0 },
            "task_rate": { "com": [1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2], "interaction": 1e-2 },
            "regularization": { "motor_torque": 1e-4, "motor_torque_rate": 1e-7, "motor_velocity": 1e-2 },
            "jacobian_damping": 1e-3,
        },
        "constraints": constraints(hard),
    });
    Spec::parse(&spec.to_string()).expect("inline spatial spec parses")
}
