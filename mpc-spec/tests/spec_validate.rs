//! Validation: every rule rejects what it should, with the JSON path and the reason, and
//! all problems are reported at once.

use mpc_spec::{FieldError, Spec, SpecError};
use serde_json::{Value, json};

const SEA: &str = include_str!("../../specs/c_runner_sea.json");
const VEA: &str = include_str!("../../specs/c_runner_vea.json");
const H3D: &str = include_str!("../../specs/humanoid_3d.json");

/// Validation errors of `base` after `edit` (the JSON must still parse).
fn errors_of(base: &str, edit: impl FnOnce(&mut Value)) -> Vec<FieldError> {
    let mut v: Value = serde_json::from_str(base).unwrap();
    edit(&mut v);
    let spec = Spec::parse(&v.to_string()).expect("edited spec must parse");
    match spec.validate() {
        Ok(()) => Vec::new(),
        Err(e) => e,
    }
}

fn paths(errors: &[FieldError]) -> Vec<&str> {
    errors.iter().map(|e| e.path.as_str()).collect()
}

/// Exactly one error, at `path`; returns its message.
fn single(base: &str, edit: impl FnOnce(&mut Value), path: &str) -> String {
    let errors = errors_of(base, edit);
    assert_eq!(paths(&errors), [path], "{errors:#?}");
    errors[0].message.clone()
}

#[test]
fn shipped_examples_are_valid() {
    for text in [SEA, VEA, H3D] {
        assert_eq!(errors_of(text, |_| {}), []);
    }
}

#[test]
fn negative_inertia_names_path_and_value() {
    let m = single(
        SEA,
        |v| v["joints"][2]["motor_inertia"] = json!(-1.0),
        "joints[2].motor_inertia",
    );
    assert_eq!(m, "must be a finite number > 0, got -1");
    let e = FieldError::new("joints[2].motor_inertia", m);
    assert_eq!(
        e.to_string(),
        "joints[2].motor_inertia: must be a finite number > 0, got -1"
    );
}

#[test]
fn every_positive_joint_constant_is_checked() {
    for field in [
        "motor_inertia",
        "stiffness",
        "motor_torque_max",
        "motor_velocity_max",
        "spring_torque_max",
    ] {
        for bad in [0.0, -3.5] {
            let m = single(
                SEA,
                |v| v["joints"][4][field] = json!(bad),
                &format!("joints[4].{field}"),
            );
            assert!(m.contains("> 0"), "{field}: {m}");
        }
    }
}

#[test]
fn non_finite_values_are_rejected() {
    // JSON cannot carry NaN or infinity, but a spec built in code can.
    let mut spec = Spec::from_json(SEA).unwrap();
    spec.joints[0].stiffness = f64::NAN;
    spec.joints[1].motor_torque_max = f64::INFINITY;
    spec.horizon.dt = f64::NAN;
    spec.contacts[1].normal_force_max = f64::INFINITY;
    spec.cost.jacobian_damping = f64::NEG_INFINITY;
    spec.constraints.soft_weight = f64::INFINITY;
    let errors = spec.validate().unwrap_err();
    assert_eq!(
        paths(&errors),
        [
            "horizon.dt",
            "joints[0].stiffness",
            "joints[1].motor_torque_max",
            "contacts[1].normal_force_max",
            "cost.jacobian_damping",
            "constraints.soft_weight",
        ]
    );
    assert_eq!(errors[0].message, "must be a finite number > 0, got NaN");
    assert_eq!(errors[3].message, "must be a finite number, got inf");
}

#[test]
fn tiny_and_huge_numbers_print_compactly() {
    let m = single(SEA, |v| v["horizon"]["dt"] = json!(-1e-300), "horizon.dt");
    assert_eq!(m, "must be a finite number > 0, got -1e-300");
}

#[test]
fn name_must_be_a_snake_case_identifier() {
    for bad in [
        "", "CRunner", "1st", "c-runner", "c runner", "_x", "type", "fn",
    ] {
        let m = single(SEA, |v| v["name"] = json!(bad), "name");
        assert!(m.contains("module"), "{bad:?}: {m}");
    }
    for good in ["a", "c_runner_2", "walker_x"] {
        assert_eq!(errors_of(SEA, |v| v["name"] = json!(good)), []);
    }
}

#[test]
fn horizon_steps_and_dt() {
    let m = single(SEA, |v| v["horizon"]["steps"] = json!(0), "horizon.steps");
    assert!(m.contains(">= 1"), "{m}");
    let m = single(SEA, |v| v["horizon"]["steps"] = json!(201), "horizon.steps");
    assert!(m.contains("<= 200") && m.contains("fixed size"), "{m}");
    assert_eq!(errors_of(SEA, |v| v["horizon"]["steps"] = json!(200)), []);
    single(SEA, |v| v["horizon"]["dt"] = json!(0.0), "horizon.dt");
}

#[test]
fn damping_must_match_the_actuator() {
    let m = single(
        SEA,
        |v| v["joints"][1]["damping"] = json!(5.0),
        "joints[1].damping",
    );
    assert!(m.contains("series_elastic") && m.contains("got 5"), "{m}");
    // In the VEA spec joints[1] (left_knee) is visco-elastic.
    let m = single(
        VEA,
        |v| v["joints"][1]["damping"] = json!(0.0),
        "joints[1].damping",
    );
    assert!(m.contains("visco_elastic") && m.contains("> 0"), "{m}");
    single(
        VEA,
        |v| v["joints"][2]["damping"] = json!(-2.0),
        "joints[2].damping",
    );
    // Switching the actuator type is enough to make a damped joint valid.
    assert_eq!(
        errors_of(SEA, |v| {
            v["joints"][1]["damping"] = json!(5.0);
            v["joints"][1]["actuator"] = json!("visco_elastic");
        }),
        []
    );
}

#[test]
fn joint_and_contact_names_are_unique_and_non_empty() {
    let errors = errors_of(SEA, |v| v["joints"][4]["name"] = json!("left_hip"));
    // right_knee disappears, so right_foot names a missing joint too.
    assert_eq!(
        paths(&errors),
        ["joints[4].name", "contacts[1].joints[1]"],
        "{errors:#?}"
    );
    assert!(errors[0].message.contains("joints[0].name"));
    let m = single(
        SEA,
        |v| v["contacts"][1]["name"] = json!("left_foot"),
        "contacts[1].name",
    );
    assert!(
        m.contains("duplicate") && m.contains("contacts[0].name"),
        "{m}"
    );
    let errors = errors_of(SEA, |v| v["joints"][0]["name"] = json!(""));
    assert_eq!(paths(&errors), ["joints[0].name", "contacts[0].joints[0]"]);
    assert_eq!(errors[0].message, "must not be empty");
    single(
        SEA,
        |v| v["contacts"][0]["name"] = json!("left foot"),
        "contacts[0].name",
    );
}

#[test]
fn contact_joint_lists() {
    // Missing joint.
    let m = single(
        SEA,
        |v| v["contacts"][0]["joints"][2] = json!("left_toe"),
        "contacts[0].joints[2]",
    );
    assert!(m.contains("left_toe"), "{m}");
    // Wrong count (J_C,i,l must be square).
    let m = single(
        SEA,
        |v| {
            v["contacts"][0]["joints"].as_array_mut().unwrap().pop();
        },
        "contacts[0].joints",
    );
    assert_eq!(
        m,
        "must list exactly wrench_dim = 3 joints, so that J_C,i,l is square (eq. 21), got 2"
    );
    // Listed twice.
    let m = single(
        SEA,
        |v| v["contacts"][0]["joints"][2] = json!("left_hip"),
        "contacts[0].joints[2]",
    );
    assert!(
        m.contains("twice") && m.contains("contacts[0].joints[0]"),
        "{m}"
    );
    // Shared between contacts.
    let m = single(
        SEA,
        |v| v["contacts"][1]["joints"][0] = json!("left_hip"),
        "contacts[1].joints[0]",
    );
    assert!(m.contains("contacts[0]") && m.contains("left_foot"), "{m}");
    // A joint outside every contact (eq. 21 needs all joint torques mapped).
    let m = single(
        SEA,
        |v| {
            let extra = v["joints"][0].clone();
            v["joints"].as_array_mut().unwrap().push(extra);
            v["joints"][6]["name"] = json!("waist");
        },
        "joints[6]",
    );
    assert!(m.contains("\"waist\" belongs to no contact"), "{m}");
}

#[test]
fn wrench_dim_and_base_dofs() {
    let errors = errors_of(SEA, |v| v["wrench_dim"] = json!(4));
    assert_eq!(paths(&errors), ["wrench_dim"]);
    assert!(errors[0].message.contains("3") && errors[0].message.contains("6"));
    let m = single(SEA, |v| v["base_dofs"] = json!(6), "base_dofs");
    assert!(m.contains("must be 3 when wrench_dim is 3"), "{m}");
    // A wrong base_dofs does not hide contact errors, nor blame the weight vectors.
    let errors = errors_of(SEA, |v| {
        v["base_dofs"] = json!(6);
        v["contacts"][1]["joints"][0] = json!("nowhere");
    });
    assert_eq!(paths(&errors), ["base_dofs", "contacts[1].joints[0]"]);
    let errors = errors_of(SEA, |v| {
        v["wrench_dim"] = json!(5);
        v["base_dofs"] = json!(5);
        v["cost"]["task"]["com"] = json!([1]);
    });
    assert_eq!(paths(&errors), ["wrench_dim", "base_dofs"]);
    let m = single(H3D, |v| v["base_dofs"] = json!(3), "base_dofs");
    assert!(m.contains("must be 6 when wrench_dim is 6"), "{m}");
    // A spatial wrench on a planar spec: six joints per contact and a sole width needed.
    let errors = errors_of(SEA, |v| {
        v["wrench_dim"] = json!(6);
        v["base_dofs"] = json!(6);
        for k in ["task", "task_rate", "task_accel"] {
            v["cost"][k]["com"] = json!([1, 1, 1, 1, 1, 1]);
        }
    });
    assert_eq!(
        paths(&errors),
        [
            "contacts[0].joints",
            "contacts[0].cop.side",
            "contacts[1].joints",
            "contacts[1].cop.side",
        ]
    );
}

#[test]
fn at_least_one_joint_and_contact() {
    let errors = errors_of(SEA, |v| {
        v["joints"] = json!([]);
        v["contacts"] = json!([]);
    });
    assert_eq!(paths(&errors), ["joints", "contacts"]);
}

#[test]
fn weight_vectors_have_base_dofs_entries() {
    for k in ["task", "task_rate", "task_accel"] {
        let m = single(
            SEA,
            |v| v["cost"][k]["com"] = json!([1.0, 1.0]),
            &format!("cost.{k}.com"),
        );
        assert_eq!(
            m,
            "must have base_dofs = 3 entries (one weight per base coordinate), got 2"
        );
    }
    single(
        H3D,
        |v| v["cost"]["task"]["com"] = json!([1, 1, 1]),
        "cost.task.com",
    );
    // Optional terms may be absent.
    let errors = errors_of(SEA, |v| {
        let cost = v["cost"].as_object_mut().unwrap();
        cost.remove("task_rate");
        cost.remove("task_accel");
    });
    assert_eq!(errors, []);
}

#[test]
fn weights_are_finite_and_non_negative() {
    single(
        SEA,
        |v| v["cost"]["task"]["com"][1] = json!(-1),
        "cost.task.com[1]",
    );
    single(
        SEA,
        |v| v["cost"]["task_rate"]["interaction"] = json!(-0.5),
        "cost.task_rate.interaction",
    );
    single(
        SEA,
        |v| v["cost"]["regularization"]["motor_velocity"] = json!(-1),
        "cost.regularization.motor_velocity",
    );
    single(
        SEA,
        |v| v["cost"]["regularization"]["motor_torque_rate"] = json!(-1),
        "cost.regularization.motor_torque_rate",
    );
    single(
        SEA,
        |v| v["cost"]["jacobian_damping"] = json!(-1e-3),
        "cost.jacobian_damping",
    );
    // Zero weights are allowed where they only switch a term off.
    assert_eq!(
        errors_of(SEA, |v| {
            v["cost"]["task"]["com"][0] = json!(0);
            v["cost"]["regularization"]["motor_velocity"] = json!(0);
            v["cost"]["jacobian_damping"] = json!(0);
        }),
        []
    );
    let m = single(
        SEA,
        |v| v["cost"]["regularization"]["motor_torque"] = json!(0),
        "cost.regularization.motor_torque",
    );
    assert!(m.contains("positive definite"), "{m}");
}

#[test]
fn contact_friction_sole_and_normal_force() {
    single(
        SEA,
        |v| v["contacts"][0]["friction"] = json!(0),
        "contacts[0].friction",
    );
    single(
        SEA,
        |v| v["contacts"][1]["cop"]["heel"] = json!(-0.01),
        "contacts[1].cop.heel",
    );
    let m = single(
        SEA,
        |v| v["contacts"][1]["cop"] = json!({"heel": 0, "toe": 0}),
        "contacts[1].cop",
    );
    assert!(m.contains("heel + toe"), "{m}");
    // A sole on one side of the origin only is fine.
    assert_eq!(
        errors_of(SEA, |v| v["contacts"][1]["cop"]["heel"] = json!(0)),
        []
    );
    let m = single(
        SEA,
        |v| v["contacts"][0]["cop"]["side"] = json!(0.05),
        "contacts[0].cop.side",
    );
    assert!(m.contains("absent when wrench_dim is 3"), "{m}");
    let m = single(
        H3D,
        |v| {
            v["contacts"][1]["cop"]
                .as_object_mut()
                .unwrap()
                .remove("side");
        },
        "contacts[1].cop.side",
    );
    assert!(m.contains("required when wrench_dim is 6"), "{m}");
    single(
        H3D,
        |v| v["contacts"][0]["cop"]["side"] = json!(0),
        "contacts[0].cop.side",
    );
    single(
        SEA,
        |v| v["contacts"][0]["normal_force_min"] = json!(-1),
        "contacts[0].normal_force_min",
    );
    let m = single(
        SEA,
        |v| {
            v["contacts"][0]["normal_force_min"] = json!(100);
            v["contacts"][0]["normal_force_max"] = json!(50);
        },
        "contacts[0].normal_force_max",
    );
    assert_eq!(m, "must be >= normal_force_min (100), got 50");
}

#[test]
fn constraint_hardness_and_soft_weight() {
    let m = single(
        SEA,
        |v| v["constraints"]["motor_torque"] = json!("soft"),
        "constraints.motor_torque",
    );
    assert!(m.contains("hard") && m.contains("physical"), "{m}");
    single(
        SEA,
        |v| v["constraints"]["soft_weight"] = json!(0),
        "constraints.soft_weight",
    );
    // spring_torque defaults to soft when absent.
    let mut v: Value = serde_json::from_str(SEA).unwrap();
    v["constraints"]
        .as_object_mut()
        .unwrap()
        .remove("spring_torque");
    let spec = Spec::from_json(&v.to_string()).unwrap();
    assert_eq!(spec.constraints.spring_torque, mpc_spec::Hardness::Soft);
}

#[test]
fn all_problems_are_reported_at_once() {
    let errors = errors_of(SEA, |v| {
        v["name"] = json!("Bad Name");
        v["horizon"]["dt"] = json!(-0.01);
        v["joints"][0]["motor_inertia"] = json!(-1);
        v["joints"][5]["spring_torque_max"] = json!(0);
        v["contacts"][1]["joints"][2] = json!("nowhere");
        v["contacts"][0]["friction"] = json!(-0.7);
        v["cost"]["task_accel"]["com"] = json!([1]);
        v["cost"]["regularization"]["motor_torque"] = json!(0);
        v["constraints"]["motor_torque"] = json!("soft");
    });
    assert_eq!(
        paths(&errors),
        [
            "name",
            "horizon.dt",
            "joints[0].motor_inertia",
            "joints[5].spring_torque_max",
            "contacts[0].friction",
            "contacts[1].joints[2]",
            "cost.task_accel.com",
            "cost.regularization.motor_torque",
            "constraints.motor_torque",
        ],
        "{errors:#?}"
    );
    let shown = SpecError::Invalid(errors).to_string();
    assert_eq!(shown.lines().count(), 9);
    assert!(shown.starts_with("name: must be a snake_case Rust identifier"));
}

/// Every numeric leaf of each shipped spec set to -1 is rejected, and every reported path
/// is that leaf's path (no rule blames the wrong field, none panics).
#[test]
fn negating_any_number_is_blamed_on_that_number() {
    fn leaves(v: &Value, path: String, out: &mut Vec<String>) {
        match v {
            Value::Number(_) => out.push(path),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    leaves(x, format!("{path}[{i}]"), out);
                }
            }
            Value::Object(o) => {
                for (k, x) in o {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    leaves(x, p, out);
                }
            }
            _ => {}
        }
    }
    fn leaf_mut<'a>(v: &'a mut Value, path: &str) -> &'a mut Value {
        let mut at = v;
        for part in path.split('.') {
            let (key, index) = match part.split_once('[') {
                Some((k, i)) => (k, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
                None => (part, None),
            };
            at = &mut at[key];
            if let Some(i) = index {
                at = &mut at[i];
            }
        }
        at
    }
    let mut checked = 0;
    for text in [SEA, VEA, H3D] {
        let base: Value = serde_json::from_str(text).unwrap();
        let mut all = Vec::new();
        leaves(&base, String::new(), &mut all);
        for path in all {
            let mut v = base.clone();
            *leaf_mut(&mut v, &path) = json!(-1);
            let err = Spec::from_json(&v.to_string()).expect_err(&path);
            let blamed: Vec<String> = err.field_errors().into_iter().map(|e| e.path).collect();
            assert!(
                !blamed.is_empty() && blamed.iter().all(|p| *p == path),
                "{path}: {err}"
            );
            checked += 1;
        }
    }
    assert!(checked > 150, "only {checked} leaves");
}
