//! `mpc-codegen qp solve` on a good and on malformed files.
use std::path::PathBuf;
use std::process::Command;

fn write(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("mpc_qp_cli_{}_{name}.json", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// minimize 1/2 |x|^2 - 2 x0 - 2 x1 s.t. x0 + x1 <= 1, 0 <= x0 <= 0.25: x = (0.25, 0.75),
/// objective -1.6875 (derivation in runtime/tests/qp_input.rs).
const GOOD: &str = r#"{"P": [[1, 0], [0, 1]], "q": [-2, -2], "G": [[1, 1]], "h": [1],
    "lb": [0, -1e20], "ub": [0.25, 1e20]}"#;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mpc-codegen"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn solves_a_good_file_with_both_solvers() {
    let path = write("good", GOOD);
    let p = path.to_str().unwrap();
    for solver in ["kernel", "clarabel"] {
        let out = run(&[
            "qp", "solve", p, "--json", "--repeat", "3", "--solver", solver,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["status"], "solved");
        let x: Vec<f64> = serde_json::from_value(v["x"].clone()).unwrap();
        let tol = if solver == "kernel" { 1e-12 } else { 1e-6 };
        assert!(
            (x[0] - 0.25).abs() < tol && (x[1] - 0.75).abs() < tol,
            "{solver}: {x:?}"
        );
        assert!((v["objective"].as_f64().unwrap() + 1.6875).abs() < tol);
        assert!(v["solve_time_us"].as_f64().unwrap() >= 0.0);
        assert!(v["iterations"].as_u64().is_some());
    }
    let text = run(&["qp", "solve", p]);
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(
        stdout.contains("status: solved") && stdout.contains("median of 1"),
        "{stdout}"
    );
    std::fs::remove_file(path).ok();
}

/// A linear program (P = 0): minimize -x0 - x1 s.t. x0 + 2 x1 <= 4, 3 x0 + x1 <= 6, x >= 0.
/// The two rows meet at the unique optimum (1.6, 1.2), objective -2.8.
const LP: &str = r#"{"P": [[0, 0], [0, 0]], "q": [-1, -1], "G": [[1, 2], [3, 1]], "h": [4, 6],
    "lb": [0, 0], "ub": [1e20, 1e20]}"#;

#[test]
fn a_singular_p_is_solved_by_proximal_iterations_unless_prox_is_0() {
    let path = write("lp", LP);
    let p = path.to_str().unwrap();
    let out = run(&["qp", "solve", p, "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "solved");
    let x: Vec<f64> = serde_json::from_value(v["x"].clone()).unwrap();
    assert!(
        (x[0] - 1.6).abs() < 1e-8 && (x[1] - 1.2).abs() < 1e-8,
        "{x:?}"
    );
    assert!((v["objective"].as_f64().unwrap() + 2.8).abs() < 1e-8);
    let out = run(&["qp", "solve", p, "--json", "--prox", "0"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "numerical_error");
    let out = run(&["qp", "solve", p, "--prox", "-1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--prox -1"));
    std::fs::remove_file(path).ok();
}

#[test]
fn malformed_files_fail_with_a_named_field() {
    for (name, text, expected) in [
        (
            "ragged",
            r#"{"P": [[1, 0], [0, 1]], "q": [0, 0], "G": [[1, 2, 3]], "h": [1]}"#,
            "G[0]: has 3 entries, expected 2",
        ),
        ("json", r#"{"P": [[1, 0], [0, 1]], "q": [0, 0"#, "line 1"),
        ("type", r#"{"P": [[1, 0], [0, 1]], "q": [0, "a"]}"#, "q[1]"),
    ] {
        let path = write(name, text);
        let out = run(&["qp", "solve", path.to_str().unwrap(), "--json"]);
        assert_eq!(out.status.code(), Some(1), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        std::fs::remove_file(path).ok();
    }
    let out = run(&["qp", "solve", "/nonexistent/qp.json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}
