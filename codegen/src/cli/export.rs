//! `mpc-codegen export SPEC.json --count K --seed S [--ticks T] --out DIR`: random plausible
//! instances of the dense condensed QP in the exchange format, each with the sparse
//! reference's solution; with `--ticks`, each instance is followed by the QPs of its next T
//! control ticks (as a warm-started solver on a robot sees them).
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mpc_spec::Spec;
use mpc_spec::condensed::CondensedQp;
use mpc_spec::exchange::{QpFile, QpSolution};
use mpc_spec::params::TickParams;
use mpc_spec::random::{InstanceOptions, seeded_params};

use crate::equivalence::next_tick;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot spec (JSON).
    pub spec: PathBuf,
    /// Number of instances.
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Seed of the random instances (the same seed gives byte-identical files).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Control ticks after each instance, 1 ms apart (`equivalence::next_tick`): the files
    /// `NAME_t00` (the instance) to `NAME_tT` form one sequence, for hot-started solvers.
    #[arg(long, default_value_t = 0)]
    pub ticks: usize,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// The period between two exported ticks of a sequence, s (the equivalence harness's).
const TICK_DT: f64 = 1e-3;

/// Runs the subcommand: 0 when every file was written, 1 with the reason on stderr.
pub fn run(args: &Args) -> ExitCode {
    let spec = match Spec::load(&args.spec) {
        Ok(s) => s,
        Err(e) => {
            for line in crate::cli::check::error_lines(&e) {
                eprintln!("{line}");
            }
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!(
            "error: cannot create output directory {}: {e}",
            args.out.display()
        );
        return ExitCode::FAILURE;
    }
    let width = args.count.saturating_sub(1).to_string().len().max(3);
    let opts = InstanceOptions::default();
    let tick_width = args.ticks.to_string().len().max(2);
    let mut files = 0usize;
    for i in 0..args.count {
        let mut params = seeded_params(&spec, args.seed, i as u64, &opts);
        for t in 0..=args.ticks {
            if t > 0 {
                params = next_tick(&params, TICK_DT);
            }
            let name = match args.ticks {
                0 => format!("{}_{i:0width$}", spec.name),
                _ => format!("{}_{i:0width$}_t{t:0tick_width$}", spec.name),
            };
            let at = Origin {
                seed: args.seed,
                index: i,
                tick: (args.ticks > 0).then_some(t),
            };
            let file = match instance(&spec, &params, &name, at) {
                Ok(f) => f,
                Err(msg) => {
                    eprintln!("error: {name}: {msg}");
                    return ExitCode::FAILURE;
                }
            };
            if let Some(s) = &file.solution
                && s.status != "solved"
            {
                eprintln!("warning: {name}: reference status {}", s.status);
            }
            let path = args.out.join(format!("{name}.json"));
            if let Err(e) = write(&path, &file.to_json_pretty()) {
                eprintln!("error: cannot write {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
            files += 1;
        }
    }
    println!(
        "wrote {files} instances of {} to {}",
        spec.name,
        args.out.display()
    );
    ExitCode::SUCCESS
}

fn write(path: &Path, text: &str) -> std::io::Result<()> {
    std::fs::write(path, format!("{text}\n"))
}

/// Where an exported instance comes from: `seeded_params(spec, seed, index)`, advanced by
/// `tick` control ticks when it is part of a sequence.
#[derive(Clone, Copy, Debug)]
pub struct Origin {
    pub seed: u64,
    pub index: usize,
    pub tick: Option<usize>,
}

/// One exported instance: the condensed QP with the reference solution x = [plan; slacks]
/// and its objective 1/2 x'Px + q'x (without the constant, which `meta` carries); x is empty
/// and the objective null (NaN) when the reference found no optimum.
pub fn instance(
    spec: &Spec,
    params: &TickParams,
    name: &str,
    at: Origin,
) -> Result<QpFile, String> {
    let join = |e: Vec<mpc_spec::FieldError>| {
        e.iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("; ")
    };
    let qp = CondensedQp::build(spec, params).map_err(join)?;
    let reference = mpc_spec::reference::solve(spec, params);
    let mut file = qp.to_exchange();
    file.name = Some(name.to_string());
    let solved = reference.status.is_solved();
    let x: Vec<f64> = if solved {
        reference
            .plan
            .iter()
            .chain(reference.slacks.iter())
            .copied()
            .collect()
    } else {
        Vec::new()
    };
    let objective = if solved { file.objective(&x) } else { f64::NAN };
    file.solution = Some(QpSolution {
        x,
        objective,
        status: reference.status.name().to_string(),
    });
    file.meta = Some(serde_json::json!({
        "generator": "mpc-codegen export",
        "spec": spec.name,
        "seed": at.seed,
        "index": at.index,
        "variables": "x = [tau_0; ...; tau_N-1; slacks of the soft rows]",
        "n_plan": qp.n_plan,
        "n_slacks": qp.n_slacks,
        "objective_constant": qp.c,
        "objective_note": "solution.objective = 1/2 x'Px + q'x without the constant; the full J of docs/formulation.md is solution.objective + objective_constant",
        "solution_source": "sparse reference QP (states as variables) solved with clarabel, polished on its active set",
        "reference_polished": reference.polished,
    }));
    if let (Some(tick), Some(serde_json::Value::Object(meta))) = (at.tick, file.meta.as_mut()) {
        meta.insert("tick".into(), tick.into());
        meta.insert("tick_dt".into(), TICK_DT.into());
    }
    Ok(file)
}
