//! `mpc-codegen generate SPEC.json [-o FILE]`: the reviewed Rust source of the solver.
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `generate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot spec (JSON).
    pub spec: PathBuf,
    /// Output file; standard output when absent.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Writes the generated module, or every spec problem with its JSON path (exit 1).
pub fn run(args: &Args) -> ExitCode {
    let origin = args.spec.display().to_string();
    let json = match std::fs::read_to_string(&args.spec) {
        Ok(json) => json,
        Err(e) => {
            eprintln!("error: cannot read {origin}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let text = match crate::generate::generate_file(&json, &origin) {
        Ok(text) => text,
        Err(e) => {
            for f in e.field_errors() {
                eprintln!("error: {f}");
            }
            return ExitCode::FAILURE;
        }
    };
    match &args.output {
        None => print!("{text}"),
        Some(path) => {
            if let Err(e) = std::fs::write(path, text) {
                eprintln!("error: cannot write {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
