//! `mpc-codegen qp solve FILE.json`: solve a QP exchange file with the kernel (or clarabel)
//! and report status, objective, iterations and the median solve time.
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpc_runtime::qp::{QpSolver, SettingsBuilder, VecStorage};
use mpc_spec::exchange::{DenseQp, QpFile};

/// Which solver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverChoice {
    /// The dense dual active-set kernel of mpc-runtime.
    Kernel,
    /// clarabel (interior point), for comparison.
    Clarabel,
}

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// QP file in the exchange format (DESIGN.md "Dense QP exchange format").
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Solve this many times and report the median time.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// The solver.
    #[arg(long, value_enum, default_value_t = SolverChoice::Kernel)]
    pub solver: SolverChoice,
    /// Kernel only: proximal weight for a numerically singular (positive semidefinite) P,
    /// relative to max(1, max_j |P_jj|); used only when the factorization of P fails
    /// (linear programs, rank-deficient costs), a positive definite P is solved as is. 0
    /// reports a singular P as `numerical_error`.
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    pub prox: f64,
}

/// What one solve reports.
struct Outcome {
    status: &'static str,
    x: Vec<f64>,
    objective: f64,
    iterations: usize,
}

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    let name = args.file.display();
    let text = match std::fs::read_to_string(&args.file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("mpc-codegen qp solve: cannot read {name}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let file = match QpFile::from_json(&text) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("mpc-codegen qp solve: {name}: {e}");
            return ExitCode::FAILURE;
        }
    };
    if args.repeat == 0 {
        eprintln!("mpc-codegen qp solve: --repeat must be at least 1");
        return ExitCode::FAILURE;
    }
    let qp = file.to_dense();
    let mut times = Vec::with_capacity(args.repeat);
    let mut outcome = None;
    match args.solver {
        SolverChoice::Kernel => {
            let scale = (0..qp.n).fold(1.0f64, |a, j| a.max(qp.H[j * qp.n + j].abs()));
            let settings = match SettingsBuilder::default().prox(args.prox * scale).build() {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("mpc-codegen qp solve: --prox {}: {e}", args.prox);
                    return ExitCode::FAILURE;
                }
            };
            let mut solver = match QpSolver::new(VecStorage::new(qp.n, qp.m), settings) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("mpc-codegen qp solve: {e}");
                    return ExitCode::FAILURE;
                }
            };
            if let Err(e) = solver.load(&qp.H, &qp.f, &qp.lb, &qp.ub, &qp.A, &qp.l, &qp.u) {
                eprintln!("mpc-codegen qp solve: {name}: {e}");
                return ExitCode::FAILURE;
            }
            for _ in 0..args.repeat {
                let t = Instant::now();
                let status = solver.solve();
                times.push(t.elapsed().as_secs_f64());
                outcome = Some(Outcome {
                    status: status.as_str(),
                    x: solver.x().to_vec(),
                    objective: solver.objective(),
                    iterations: solver.iterations(),
                });
            }
        }
        SolverChoice::Clarabel => {
            for _ in 0..args.repeat {
                let t = Instant::now();
                let o = solve_clarabel(&qp);
                times.push(t.elapsed().as_secs_f64());
                match o {
                    Ok(o) => outcome = Some(o),
                    Err(e) => {
                        eprintln!("mpc-codegen qp solve: clarabel: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            }
        }
    }
    let Some(o) = outcome else {
        return ExitCode::FAILURE;
    };
    times.sort_by(f64::total_cmp);
    let median_us = times[times.len() / 2] * 1e6;
    if args.json {
        let v = serde_json::json!({
            "status": o.status,
            "x": o.x,
            "objective": o.objective,
            "iterations": o.iterations,
            "solve_time_us": median_us,
        });
        println!("{v}");
    } else {
        println!("status: {}", o.status);
        println!("objective: {:.12e}", o.objective);
        println!("iterations: {}", o.iterations);
        println!(
            "solve time: {median_us:.2} us (median of {} runs)",
            args.repeat
        );
        if let Some(s) = &file.solution {
            println!(
                "reference: status {}, objective {:.12e}",
                s.status, s.objective
            );
            if s.x.len() == o.x.len() && !s.x.is_empty() {
                let dx =
                    o.x.iter()
                        .zip(&s.x)
                        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
                println!("max |x - x_ref|: {dx:.3e}");
            }
        }
    }
    ExitCode::SUCCESS
}

/// clarabel on the kernel's form: sides become Gx <= h rows (equalities a zero cone).
#[allow(non_snake_case)]
fn solve_clarabel(qp: &DenseQp) -> Result<Outcome, String> {
    let n = qp.n;
    let mut eq: Vec<(Vec<f64>, f64)> = vec![];
    let mut ineq: Vec<(Vec<f64>, f64)> = vec![];
    let mut add = |a: &[f64], lo: f64, hi: f64| {
        if lo == hi {
            eq.push((a.to_vec(), lo));
            return;
        }
        if hi.is_finite() {
            ineq.push((a.to_vec(), hi));
        }
        if lo.is_finite() {
            ineq.push((a.iter().map(|v| -v).collect(), -lo));
        }
    };
    for i in 0..qp.m {
        add(&qp.A[i * n..(i + 1) * n], qp.l[i], qp.u[i]);
    }
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        add(&e, qp.lb[j], qp.ub[j]);
    }
    let rows: Vec<&Vec<f64>> = eq.iter().chain(&ineq).map(|(a, _)| a).collect();
    let b: Vec<f64> = eq.iter().chain(&ineq).map(|(_, b)| *b).collect();
    let A = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(rows.iter().map(|r| r.iter()))
    };
    let upper: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { qp.H[i * n + j] } else { 0.0 })
                .collect()
        })
        .collect();
    let P = if n == 0 {
        CscMatrix::zeros((0, 0))
    } else {
        CscMatrix::from(upper.iter().map(|r| r.iter()))
    };
    let mut cones = vec![];
    if !eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| e.to_string())?;
    let mut solver =
        DefaultSolver::new(&P, &qp.f, &A, &b, &cones, settings).map_err(|e| e.to_string())?;
    solver.solve();
    let status = match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => "solved",
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => "infeasible",
        SolverStatus::MaxIterations | SolverStatus::MaxTime => "max_iterations",
        _ => "numerical_error",
    };
    Ok(Outcome {
        status,
        x: solver.solution.x.clone(),
        objective: solver.solution.obj_val,
        iterations: solver.solution.iterations as usize,
    })
}
