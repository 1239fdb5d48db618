//! The shipped specs in `specs/` are valid and say what the paper says; the bad fixtures in
//! `tests/data/` are rejected with the path of each of their errors.

use std::path::{Path, PathBuf};

use mpc_spec::horizon::horizon_check;
use mpc_spec::{Actuator, Hardness, Spec, SpecError};

fn specs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs")
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn every_spec_in_specs_validates() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(specs_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let spec = Spec::load(&path).unwrap_or_else(|e| panic!("{}:\n{e}", path.display()));
            // The file name is the module name.
            assert_eq!(
                path.file_stem().unwrap().to_str().unwrap(),
                spec.name,
                "{}",
                path.display()
            );
            assert!(horizon_check(&spec).sufficient, "{}", spec.name);
            names.push(spec.name);
        }
    }
    names.sort();
    for expected in ["c_runner_sea", "c_runner_vea", "humanoid_3d"] {
        assert!(names.iter().any(|n| n == expected), "{names:?}");
    }
}

#[test]
fn c_runner_specs_carry_the_paper_numbers() {
    let order = [
        "left_hip",
        "left_knee",
        "left_ankle",
        "right_hip",
        "right_knee",
        "right_ankle",
    ];
    for file in ["c_runner_sea.json", "c_runner_vea.json"] {
        let s = Spec::load(specs_dir().join(file)).unwrap();
        let names: Vec<&str> = s.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, order);
        assert_eq!((s.base_dofs, s.wrench_dim), (3, 3));
        assert_eq!((s.horizon.steps, s.horizon.dt), (10, 0.01));
        for j in &s.joints {
            assert_eq!(j.motor_inertia, 1.62);
            assert_eq!(j.motor_torque_max, 400.0);
            assert_eq!(j.motor_velocity_max, 5.2);
            assert_eq!(j.spring_torque_max, 200.0);
            assert_eq!(j.stiffness, 480.0);
            let visco = file == "c_runner_vea.json" && !j.name.ends_with("hip");
            let (actuator, damping) = if visco {
                (Actuator::ViscoElastic, 5.0)
            } else {
                (Actuator::SeriesElastic, 0.0)
            };
            assert_eq!((j.actuator, j.damping), (actuator, damping), "{}", j.name);
        }
        assert_eq!(s.contacts[0].name, "left_foot");
        assert_eq!(s.contacts[0].joints, order[..3]);
        assert_eq!(s.contacts[1].name, "right_foot");
        assert_eq!(s.contacts[1].joints, order[3..]);
        for c in &s.contacts {
            assert_eq!((c.cop.heel, c.cop.toe, c.cop.side), (0.05, 0.15, None));
            assert_eq!(c.friction, 0.7);
            assert_eq!((c.normal_force_min, c.normal_force_max), (0.0, 2000.0));
        }
        assert_eq!(s.cost.task.com, [1.0; 3]);
        assert_eq!(s.cost.task.interaction, 10.0);
        assert_eq!(s.cost.task_accel.as_ref().unwrap().com, [1e-7; 3]);
        // Heavier for the visco-elastic spec: its closed loop needs internal torque to cost.
        let motor_torque = if file == "c_runner_vea.json" {
            1e-2
        } else {
            1e-4
        };
        assert_eq!(s.cost.regularization.motor_torque, motor_torque);
        assert_eq!(s.cost.task_rate.as_ref().unwrap().interaction, 1e-4);
        let c = s.constraints;
        assert_eq!(c.motor_torque, Hardness::Hard);
        assert_eq!(
            (c.motor_velocity, c.spring_torque, c.contact),
            (Hardness::Soft, Hardness::Soft, Hardness::Soft)
        );
        assert_eq!(c.soft_weight, 1e4);
        assert!(s.description.contains("ssumption"));
    }
}

#[test]
fn humanoid_3d_is_a_spatial_biped() {
    let s = Spec::load(specs_dir().join("humanoid_3d.json")).unwrap();
    assert_eq!((s.base_dofs, s.wrench_dim), (6, 6));
    assert_eq!((s.horizon.steps, s.horizon.dt), (15, 0.01));
    let per_leg = [
        "hip_yaw",
        "hip_roll",
        "hip_pitch",
        "knee",
        "ankle_pitch",
        "ankle_roll",
    ];
    let expected: Vec<String> = ["left", "right"]
        .iter()
        .flat_map(|side| per_leg.iter().map(move |j| format!("{side}_{j}")))
        .collect();
    let names: Vec<&str> = s.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, expected);
    for j in &s.joints {
        let ankle = j.name.contains("ankle");
        assert_eq!(j.actuator == Actuator::ViscoElastic, ankle, "{}", j.name);
    }
    for (c, side) in s.contacts.iter().zip(["left", "right"]) {
        assert_eq!(c.name, format!("{side}_foot"));
        assert_eq!(
            (c.cop.heel, c.cop.toe, c.cop.side),
            (0.05, 0.15, Some(0.05))
        );
    }
    assert_eq!(s.cost.task.com.len(), 6);
    assert!(s.description.contains("ssumption"));
}

fn invalid_paths(file: &str) -> Vec<String> {
    match Spec::load(data(file)) {
        Err(e @ SpecError::Invalid(_)) => {
            let mut p: Vec<String> = e.field_errors().into_iter().map(|e| e.path).collect();
            p.sort();
            p
        }
        other => panic!("{file}: {other:?}"),
    }
}

#[test]
fn bad_fixtures_are_rejected_with_their_paths() {
    assert_eq!(
        invalid_paths("bad_negative_inertia.json"),
        ["joints[2].motor_inertia"]
    );
    assert_eq!(
        invalid_paths("bad_unknown_field.json"),
        ["joints[1].stifness"]
    );
    assert_eq!(
        invalid_paths("bad_missing_joint.json"),
        ["contacts[1].joints[2]"]
    );
    assert_eq!(
        invalid_paths("bad_weight_length.json"),
        ["cost.task_rate.com"]
    );
    assert_eq!(
        invalid_paths("bad_combined.json"),
        [
            "contacts[1].joints[2]",
            "cost.task_rate.com",
            "joints[1].stifness",
            "joints[2].motor_inertia"
        ]
    );
    match Spec::load(data("bad_syntax.json")) {
        Err(SpecError::Parse { path, line, .. }) => {
            assert_eq!(path, ".", "the root, not serde_path_to_error's `?`");
            assert!(line > 1);
        }
        other => panic!("{other:?}"),
    }
}
