//! Parse errors name the JSON path where the input went wrong, and never panic.

use mpc_spec::{Spec, SpecError};
use serde_json::{Value, json};

const SEA: &str = include_str!("../../specs/c_runner_sea.json");

fn edited(edit: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(SEA).unwrap();
    edit(&mut v);
    serde_json::to_string_pretty(&v).unwrap()
}

/// The (path, message) of a parse error; fails the test for any other outcome.
fn parse_error(json: &str) -> (String, String) {
    match Spec::parse(json) {
        Err(SpecError::Parse { path, message, .. }) => (path, message),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn unknown_field_names_its_path() {
    let json = edited(|v| v["joints"][1]["stifness"] = json!(480.0));
    let (path, message) = parse_error(&json);
    assert_eq!(path, "joints[1].stifness");
    assert!(message.starts_with("unknown field `stifness`"), "{message}");
    assert!(message.contains("`stiffness`"), "{message}");
    let (path, _) = parse_error(&edited(|v| v["cost"]["regularization"]["rate"] = json!(1)));
    assert_eq!(path, "cost.regularization.rate");
    let (path, _) = parse_error(&edited(|v| v["contacts"][1]["cop"]["width"] = json!(0.1)));
    assert_eq!(path, "contacts[1].cop.width");
}

#[test]
fn wrong_type_names_its_path() {
    let (path, message) = parse_error(&edited(|v| v["joints"][3]["motor_inertia"] = json!("1.6")));
    assert_eq!(path, "joints[3].motor_inertia");
    assert!(message.contains("expected f64"), "{message}");
    let (path, _) = parse_error(&edited(|v| v["horizon"]["steps"] = json!(-1)));
    assert_eq!(path, "horizon.steps");
    let (path, _) = parse_error(&edited(|v| v["horizon"]["steps"] = json!(2.5)));
    assert_eq!(path, "horizon.steps");
    let (path, message) = parse_error(&edited(|v| v["joints"][0]["actuator"] = json!("rigid")));
    assert_eq!(path, "joints[0].actuator");
    assert!(message.contains("series_elastic"), "{message}");
    let (path, _) = parse_error(&edited(|v| v["constraints"]["contact"] = json!("maybe")));
    assert_eq!(path, "constraints.contact");
    let (path, _) = parse_error(&edited(|v| v["contacts"][0]["joints"][1] = json!(7)));
    assert_eq!(path, "contacts[0].joints[1]");
}

#[test]
fn missing_field_names_the_enclosing_object() {
    let json = edited(|v| {
        v["joints"][1].as_object_mut().unwrap().remove("stiffness");
    });
    let (path, message) = parse_error(&json);
    assert_eq!(path, "joints[1]");
    assert!(message.contains("missing field `stiffness`"), "{message}");
    let (path, message) = parse_error(&edited(|v| {
        v.as_object_mut().unwrap().remove("horizon");
    }));
    assert_eq!(path, ".");
    assert!(message.contains("missing field `horizon`"), "{message}");
}

#[test]
fn bad_json_reports_line_and_column() {
    let cut = &SEA[..SEA.find("\"contacts\"").unwrap()];
    match Spec::parse(cut) {
        Err(SpecError::Parse { line, message, .. }) => {
            assert_eq!(line, cut.lines().count());
            assert!(message.contains("EOF"), "{message}");
            assert!(
                !message.contains(" at line "),
                "location printed twice: {message}"
            );
        }
        other => panic!("{other:?}"),
    }
    match Spec::parse("{\n  \"name\": \"x\",\n  oops\n}") {
        Err(e @ SpecError::Parse { line: 3, .. }) => {
            assert!(e.to_string().contains("(line 3, column"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn odd_inputs_are_errors_not_panics() {
    for input in [
        "",
        "   ",
        "null",
        "true",
        "42",
        "\"spec\"",
        "{}",
        "{\"name\": }",
        "\u{feff}{}",
    ] {
        assert!(
            matches!(Spec::parse(input), Err(SpecError::Parse { .. })),
            "{input:?}"
        );
    }
    let (path, message) = parse_error(&format!("\n  {SEA:?}"));
    assert_eq!(path, ".");
    assert!(message.contains("expected struct Spec"), "{message}");
}

#[test]
fn a_json_array_is_refused_as_a_whole() {
    for input in ["[]", "[1, 2, 3]", "\n\n   [{\"name\": \"x\"}]"] {
        match Spec::parse(input) {
            Err(SpecError::Parse { path, message, .. }) => {
                assert_eq!(path, ".");
                assert_eq!(message, "a spec must be a JSON object, got an array");
            }
            other => panic!("{input:?}: {other:?}"),
        }
    }
    match Spec::parse("\n\n   []") {
        Err(SpecError::Parse { line, column, .. }) => assert_eq!((line, column), (3, 4)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn huge_numbers_are_errors_with_paths() {
    let json = SEA.replacen("\"motor_inertia\": 1.62", "\"motor_inertia\": 1e400", 1);
    let (path, message) = parse_error(&json);
    assert_eq!(path, "joints[0].motor_inertia");
    assert!(message.contains("out of range"), "{message}");
    let json = edited(|v| v["horizon"]["steps"] = json!(0)).replacen(
        "\"steps\": 0",
        "\"steps\": 99999999999999999999999999",
        1,
    );
    let (path, _) = parse_error(&json);
    assert_eq!(path, "horizon.steps");
    // A large but representable step count parses and is then refused by validation.
    let json = edited(|v| v["horizon"]["steps"] = json!(u64::MAX));
    match Spec::from_json(&json) {
        Err(SpecError::Invalid(errors)) => {
            assert_eq!(errors.len(), 1);
            assert_eq!(errors[0].path, "horizon.steps");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn deeply_nested_garbage_is_an_error() {
    let deep = "[".repeat(100_000);
    assert!(Spec::parse(&deep).is_err());
    assert!(Spec::from_json(&deep).is_err());
    let deep_obj = format!("{{\"description\": {}", "{\"a\": ".repeat(100_000));
    let (path, _) = parse_error(&deep_obj);
    assert_eq!(path, "description");
    // Nested garbage under an unknown key: the tolerant pass of from_json must not recurse
    // without bound either.
    let nested = format!("{}1{}", "[".repeat(50_000), "]".repeat(50_000));
    let json = SEA.replacen('{', &format!("{{\"junk\": {nested},"), 1);
    match Spec::from_json(&json) {
        Err(SpecError::Parse { path, .. }) => assert_eq!(path, "junk"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn from_json_reports_every_unknown_field_with_the_validation_errors() {
    let json = edited(|v| {
        v["joints"][1]["stifness"] = json!(480.0);
        v["contacts"][0]["frction"] = json!(0.7);
        v["extra"] = json!({"deep": [1, 2]});
        v["joints"][2]["motor_inertia"] = json!(-1.0);
    });
    let errors = match Spec::from_json(&json) {
        Err(SpecError::Invalid(errors)) => errors,
        other => panic!("{other:?}"),
    };
    let mut paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    paths.sort();
    assert_eq!(
        paths,
        [
            "contacts[0].frction",
            "extra",
            "joints[1].stifness",
            "joints[2].motor_inertia"
        ]
    );
    // With only unknown fields wrong, they are still errors.
    let json = edited(|v| v["horizon"]["dtt"] = json!(0.01));
    match Spec::from_json(&json) {
        Err(SpecError::Invalid(errors)) => {
            assert_eq!(errors.len(), 1);
            assert_eq!(errors[0].path, "horizon.dtt");
        }
        other => panic!("{other:?}"),
    }
    // A misspelt required field: the unknown key and the missing one are both named.
    let json = edited(|v| {
        let joint = v["joints"][4].as_object_mut().unwrap();
        let k = joint.remove("stiffness").unwrap();
        joint.insert("stifness".into(), k);
    });
    match Spec::from_json(&json) {
        Err(SpecError::Invalid(errors)) => {
            assert_eq!(errors.len(), 2, "{errors:?}");
            assert_eq!(errors[0].path, "joints[4].stifness");
            assert_eq!(errors[1].path, "joints[4]");
            assert!(errors[1].message.contains("missing field `stiffness`"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn load_reports_unreadable_files() {
    let missing = std::env::temp_dir().join("elastic-mpc-no-such-spec.json");
    match Spec::load(&missing) {
        Err(e @ SpecError::Io { .. }) => {
            assert!(
                e.to_string().contains("elastic-mpc-no-such-spec.json"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}
