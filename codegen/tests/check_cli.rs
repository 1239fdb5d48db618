//! `mpc-codegen check`: sizes and the eq. 35 line for a good spec; every error with its
//! path and exit 1 for bad ones; never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn check(spec: &Path) -> (i32, String, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = Command::new(env!("CARGO_BIN_EXE_mpc-codegen"))
        .arg("check")
        .arg(spec)
        .output()
        .unwrap();
    let stderr = String::from_utf8(stderr).unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (
        status.code().expect("exited normally"),
        String::from_utf8(stdout).unwrap(),
        stderr,
    )
}

fn fixture(name: &str) -> PathBuf {
    root().join("mpc-spec/tests/data").join(name)
}

/// A variant of c_runner_sea.json with `from` replaced by `to`, in a temp file.
fn variant(tag: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("specs/c_runner_sea.json")).unwrap();
    assert!(text.contains(from), "{from}");
    let path = std::env::temp_dir().join(format!(
        "elastic-mpc-check-{tag}-{}.json",
        std::process::id()
    ));
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

/// The `error: ` lines of stderr.
fn errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix("error: "))
        .collect()
}

#[test]
fn good_spec_prints_sizes_and_horizon() {
    let (code, out, err) = check(&root().join("specs/c_runner_sea.json"));
    assert_eq!(code, 0, "{err}");
    assert!(
        out.lines().any(
            |l| l == "t_min = 0.080 s (eq. 35, joint left_hip; horizon 10 x 0.010 s = 0.100 s)"
        ),
        "{out}"
    );
    assert!(err.is_empty(), "no warning expected: {err}");
    // 6 joints x 10 steps = 60 torques; soft velocity (60), spring (60), contact rows
    // (10 stages x 2 contacts x 5) = 220 slacks.
    assert!(out.contains("joints: 6 "), "{out}");
    assert!(out.contains("contacts: 2 "), "{out}");
    assert!(
        out.contains("decision variables: 280 = plan 60 (6 joints x 10 steps) + slacks 220"),
        "{out}"
    );
    let row = |kind: &str| {
        out.lines()
            .find(|l| l.trim_start().starts_with(kind))
            .unwrap_or_else(|| panic!("no {kind} line in\n{out}"))
            .split_whitespace()
            .collect::<Vec<_>>()
    };
    let torque = row("motor torque");
    assert!(
        torque.contains(&"60") && torque.last() == Some(&"hard"),
        "{torque:?}"
    );
    let velocity = row("motor velocity");
    assert!(velocity.contains(&"60") && velocity.last() == Some(&"soft"));
    let contact = row("contact (eq. 3)");
    assert!(contact.contains(&"100") && contact.last() == Some(&"soft"));
    assert!(out.contains("rows per contact per stage: 5"), "{out}");
}

#[test]
fn spatial_spec_sizes() {
    let (code, out, err) = check(&root().join("specs/humanoid_3d.json"));
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rows per contact per stage: 9"), "{out}");
    assert!(out.contains("decision variables: 810 = plan 180"), "{out}");
    assert!(
        out.contains(
            "t_min = 0.025 s (eq. 35, joint left_hip_yaw; horizon 15 x 0.010 s = 0.150 s)"
        )
    );
}

#[test]
fn short_horizon_warns_but_succeeds() {
    let path = variant("short", "\"steps\": 10", "\"steps\": 5");
    let (code, out, err) = check(&path);
    std::fs::remove_file(&path).ok();
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("t_min = 0.080 s (eq. 35, joint left_hip; horizon 5 x 0.010 s = 0.050 s)")
    );
    let warning = err
        .lines()
        .find(|l| l.starts_with("warning: "))
        .unwrap_or_else(|| panic!("no warning in {err:?}"));
    assert!(
        warning.contains("0.050 s") && warning.contains("0.080 s"),
        "{warning}"
    );
}

#[test]
fn each_bad_fixture_is_rejected_with_its_path() {
    for (file, path) in [
        ("bad_negative_inertia.json", "joints[2].motor_inertia: "),
        ("bad_unknown_field.json", "joints[1].stifness: "),
        ("bad_missing_joint.json", "contacts[1].joints[2]: "),
        ("bad_weight_length.json", "cost.task_rate.com: "),
    ] {
        let (code, out, err) = check(&fixture(file));
        assert_eq!(code, 1, "{file}");
        assert!(out.is_empty(), "{file}: {out}");
        let lines = errors(&err);
        assert_eq!(lines.len(), 1, "{file}: {err}");
        assert!(lines[0].starts_with(path), "{file}: {err}");
    }
}

#[test]
fn combined_errors_are_all_reported() {
    let (code, _, err) = check(&fixture("bad_combined.json"));
    assert_eq!(code, 1);
    let mut paths: Vec<&str> = errors(&err)
        .iter()
        .map(|l| l.split(": ").next().unwrap())
        .collect();
    paths.sort();
    assert_eq!(
        paths,
        [
            "contacts[1].joints[2]",
            "cost.task_rate.com",
            "joints[1].stifness",
            "joints[2].motor_inertia"
        ],
        "{err}"
    );
    assert!(err.contains("joints[2].motor_inertia: must be a finite number > 0, got -1"));
}

#[test]
fn syntax_error_missing_file_and_non_json_fail_cleanly() {
    let (code, _, err) = check(&fixture("bad_syntax.json"));
    assert_eq!(code, 1);
    let lines = errors(&err);
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("(line "), "{err}");

    let missing = std::env::temp_dir().join("elastic-mpc-check-no-such-file.json");
    let (code, out, err) = check(&missing);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    let lines = errors(&err);
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].starts_with("cannot read ") && lines[0].contains("no-such-file"),
        "{err}"
    );

    // A directory and a binary file are errors too.
    let (code, _, err) = check(&root().join("specs"));
    assert_eq!(code, 1, "{err}");
    assert_eq!(errors(&err).len(), 1, "{err}");
    let binary = std::env::temp_dir().join(format!("elastic-mpc-check-bin-{}", std::process::id()));
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x7b]).unwrap();
    let (code, _, err) = check(&binary);
    std::fs::remove_file(&binary).ok();
    assert_eq!(code, 1, "{err}");
    assert_eq!(errors(&err).len(), 1, "{err}");
}
