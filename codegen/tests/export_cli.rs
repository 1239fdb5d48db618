//! `mpc-codegen export`: the files are valid exchange QPs whose stored reference solution a
//! fresh dense clarabel solve reproduces, the output is byte-identical for the same seed,
//! and bad input ends with exit code 1 and a clear message.
#![allow(non_snake_case)]

use std::path::{Path, PathBuf};
use std::process::Command;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpc_spec::exchange::{INFINITY_THRESHOLD, QpFile};
use mpc_spec::reference::clarabel_qp::SparseQp;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mpc-codegen"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpc_export_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spec_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs/c_runner_vea.json")
}

fn export(out: &Path, count: usize, seed: u64) -> std::process::Output {
    bin()
        .args(["export"])
        .arg(spec_path())
        .args([
            "--count",
            &count.to_string(),
            "--seed",
            &seed.to_string(),
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap()
}

/// minimize 1/2 x'Px + q'x s.t. Gx <= h, lb <= x <= ub, solved directly with clarabel.
fn solve_fresh(f: &QpFile) -> (SolverStatus, Vec<f64>) {
    let n = f.n();
    let (mut I, mut J, mut V) = (vec![], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            if f.P[i][j] != 0.0 {
                I.push(i);
                J.push(j);
                V.push(f.P[i][j]);
            }
        }
    }
    let P = CscMatrix::new_from_triplets(n, n, I, J, V);
    let (mut I, mut J, mut V, mut b) = (vec![], vec![], vec![], vec![]);
    let mut row = |coefs: Vec<(usize, f64)>, rhs: f64, b: &mut Vec<f64>| {
        for (j, v) in coefs {
            I.push(b.len());
            J.push(j);
            V.push(v);
        }
        b.push(rhs);
    };
    for (g, &h) in f.G.iter().zip(&f.h) {
        let coefs = g
            .iter()
            .copied()
            .enumerate()
            .filter(|e| e.1 != 0.0)
            .collect();
        row(coefs, h, &mut b);
    }
    for j in 0..n {
        if f.ub[j] < INFINITY_THRESHOLD {
            row(vec![(j, 1.0)], f.ub[j], &mut b);
        }
        if f.lb[j] > -INFINITY_THRESHOLD {
            row(vec![(j, -1.0)], -f.lb[j], &mut b);
        }
    }
    let m = b.len();
    let A = CscMatrix::new_from_triplets(m, n, I, J, V);
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    // Tight tolerances first; clarabel's defaults if it stalls there.
    let mut last = (SolverStatus::Unsolved, vec![]);
    for tol in [1e-10, 1e-8] {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .build()
            .unwrap();
        let mut s = DefaultSolver::new(&P, &f.q, &A, &b, &cones, settings).unwrap();
        s.solve();
        last = (s.solution.status, s.solution.x.clone());
        if last.0 == SolverStatus::Solved {
            break;
        }
    }
    last
}

/// The same problem through mpc-spec's clarabel wrapper, which polishes on the active set.
fn polished_fresh(f: &QpFile) -> mpc_spec::reference::clarabel_qp::ClarabelResult {
    let n = f.n();
    let mut qp = SparseQp {
        n,
        q: f.q.clone(),
        ..SparseQp::default()
    };
    for j in 0..n {
        for i in 0..=j {
            qp.P.push((i, j, f.P[i][j]));
        }
    }
    for (g, &h) in f.G.iter().zip(&f.h) {
        let r = qp.b_in.len();
        qp.A_in
            .extend(g.iter().enumerate().map(|(j, &v)| (r, j, v)));
        qp.b_in.push(h);
    }
    for j in 0..n {
        for (bound, sign) in [(f.ub[j], 1.0), (-f.lb[j], -1.0)] {
            if bound < INFINITY_THRESHOLD {
                let r = qp.b_in.len();
                qp.A_in.push((r, j, sign));
                qp.b_in.push(bound);
            }
        }
    }
    qp.solve()
}

#[test]
fn exported_instances_reproduce_and_are_stable() {
    let (d1, d2) = (temp_dir("a"), temp_dir("b"));
    let out = export(&d1, 4, 11);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(export(&d2, 4, 11).status.success());
    let mut names: Vec<_> = std::fs::read_dir(&d1)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "c_runner_vea_000.json",
            "c_runner_vea_001.json",
            "c_runner_vea_002.json",
            "c_runner_vea_003.json"
        ]
    );
    let mut worst_x: f64 = 0.0;
    let mut worst_polished: f64 = 0.0;
    for name in &names {
        let a = std::fs::read(d1.join(name)).unwrap();
        let b = std::fs::read(d2.join(name)).unwrap();
        assert!(a == b, "{name} differs between two runs with the same seed");
        let file = QpFile::from_json(std::str::from_utf8(&a).unwrap()).unwrap();
        let sol = file.solution.clone().expect("solution stored");
        assert_eq!(sol.status, "solved", "{name}");
        assert_eq!(sol.x.len(), file.n());
        // The stored objective is the file's own 1/2 x'Px + q'x at the stored x.
        assert!(
            (file.objective(&sol.x) - sol.objective).abs() <= 1e-12 * sol.objective.abs().max(1.0)
        );
        let meta = file.meta.as_ref().unwrap();
        assert!(meta["objective_constant"].is_f64());
        let (status, x) = solve_fresh(&file);
        assert!(
            matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved),
            "{name}: {status:?}"
        );
        let obj = file.objective(&x);
        let rel = (obj - sol.objective).abs() / sol.objective.abs().max(1e-9);
        assert!(
            rel < 1e-6,
            "{name}: fresh objective {obj} vs stored {} (rel {rel:e})",
            sol.objective
        );
        let scale = 1.0 + sol.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dx = x
            .iter()
            .zip(&sol.x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
        worst_x = worst_x.max(dx);
        // The raw interior-point iterate is loose along the plan's flat directions (the
        // small regularization weights); polished on its active set it matches tightly.
        assert!(dx < 1e-2, "{name}: x differs by {dx:e} (scaled)");
        let polished = polished_fresh(&file);
        assert!(polished.polished, "{name}: polish failed");
        let dp = polished
            .x
            .iter()
            .zip(&sol.x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
        worst_polished = worst_polished.max(dp);
        assert!(dp < 1e-5, "{name}: polished x differs by {dp:e} (scaled)");
    }
    eprintln!(
        "export: worst scaled x difference to a fresh clarabel solve {worst_x:e}, polished {worst_polished:e}"
    );
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d2);
}

#[test]
fn tick_sequences_start_at_the_instance_and_advance() {
    let (seq, plain) = (temp_dir("seq"), temp_dir("plain"));
    let out = bin()
        .args(["export"])
        .arg(spec_path())
        .args(["--count", "2", "--seed", "11", "--ticks", "2", "--out"])
        .arg(&seq)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(export(&plain, 2, 11).status.success());
    let read = |path: PathBuf| {
        let text = std::fs::read_to_string(&path).unwrap();
        QpFile::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    };
    for i in 0..2 {
        let start = read(plain.join(format!("c_runner_vea_{i:03}.json")));
        let ticks: Vec<QpFile> = (0..=2)
            .map(|t| read(seq.join(format!("c_runner_vea_{i:03}_t{t:02}.json"))))
            .collect();
        let data = |f: &QpFile| (f.P.clone(), f.q.clone(), f.G.clone(), f.h.clone());
        assert!(
            data(&ticks[0]) == data(&start),
            "tick 00 of sequence {i} is its instance"
        );
        for (t, f) in ticks.iter().enumerate() {
            let meta = f.meta.as_ref().unwrap();
            assert_eq!(meta["tick"], t, "sequence {i} tick {t}");
            assert_eq!(meta["tick_dt"], 1e-3);
            if t > 0 {
                assert!(data(f) != data(&ticks[t - 1]), "tick {t} of {i} advanced");
            }
            let sol = f.solution.clone().expect("solution stored");
            assert_eq!(sol.status, "solved");
            let (status, x) = solve_fresh(f);
            assert!(matches!(
                status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ));
            let obj = f.objective(&x);
            let rel = (obj - sol.objective).abs() / sol.objective.abs().max(1e-9);
            assert!(
                rel < 1e-6,
                "sequence {i} tick {t}: {obj} vs stored {}",
                sol.objective
            );
        }
    }
    assert!(all_names_end_in_a_tick(&seq));
    let _ = std::fs::remove_dir_all(&seq);
    let _ = std::fs::remove_dir_all(&plain);
}

/// With `--ticks`, every file name ends in its tick: nothing is written under the plain name.
fn all_names_end_in_a_tick(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().all(|e| {
        let name = e.unwrap().file_name().into_string().unwrap();
        name.strip_suffix(".json").is_some_and(|stem| {
            stem.rsplit_once("_t")
                .is_some_and(|(_, t)| t.len() == 2 && t.bytes().all(|b| b.is_ascii_digit()))
        })
    })
}

#[test]
fn bad_spec_and_unwritable_dir_exit_1() {
    let d = temp_dir("bad");
    let text = std::fs::read_to_string(spec_path()).unwrap();
    let bad = text.replacen("\"motor_inertia\": 1.62", "\"motor_inertia\": \"heavy\"", 1);
    assert_ne!(bad, text);
    let bad_path = d.join("bad.json");
    std::fs::write(&bad_path, bad).unwrap();
    let out = bin()
        .args(["export"])
        .arg(&bad_path)
        .arg("--out")
        .arg(d.join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("joints[0].motor_inertia"), "{err}");
    assert!(!d.join("o").exists(), "nothing is written for a bad spec");

    let blocker = d.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let out = bin()
        .args(["export"])
        .arg(spec_path())
        .args(["--count", "1", "--out"])
        .arg(blocker.join("sub"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot create output directory"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
