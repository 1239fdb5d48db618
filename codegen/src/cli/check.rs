//! `mpc-codegen check SPEC.json`: validate a spec, print the sizes of its QP and the
//! horizon check of eq. 35.
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use mpc_spec::horizon::{HorizonCheck, horizon_check};
use mpc_spec::sizes::ProblemSizes;
use mpc_spec::{Actuator, Hardness, Spec, SpecError};

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot spec (JSON).
    pub spec: PathBuf,
}

/// Runs the subcommand: 0 for a valid spec (a too short horizon is only a warning), 1 with
/// every problem on stderr otherwise.
pub fn run(args: &Args) -> ExitCode {
    match Spec::load(&args.spec) {
        Ok(spec) => {
            print!("{}", report(&spec));
            let h = horizon_check(&spec);
            if !h.sufficient {
                eprintln!("{}", warning(&spec, &h));
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            for line in error_lines(&e) {
                eprintln!("{line}");
            }
            ExitCode::FAILURE
        }
    }
}

/// One `error: ` line per problem, each with its JSON path.
pub fn error_lines(e: &SpecError) -> Vec<String> {
    match e {
        SpecError::Io { .. } => vec![format!("error: {e}")],
        _ => e
            .field_errors()
            .iter()
            .map(|fe| format!("error: {fe}"))
            .collect(),
    }
}

/// Seconds with three decimals, or more when three would misstate the value.
fn seconds(x: f64) -> String {
    let short = format!("{x:.3}");
    match short.parse::<f64>() {
        Ok(y) if (y - x).abs() <= 1e-12 * x.abs().max(1.0) => short,
        _ => format!("{x}"),
    }
}

fn hardness(h: Hardness) -> &'static str {
    match h {
        Hardness::Hard => "hard",
        Hardness::Soft => "soft",
    }
}

/// The horizon line of eq. 35.
pub fn horizon_line(spec: &Spec, h: &HorizonCheck) -> String {
    format!(
        "t_min = {:.3} s (eq. 35, joint {}; horizon {} x {} s = {} s)",
        h.t_min,
        h.joint,
        spec.horizon.steps,
        seconds(spec.horizon.dt),
        seconds(h.horizon)
    )
}

fn warning(spec: &Spec, h: &HorizonCheck) -> String {
    format!(
        "warning: the horizon {} x {} s = {} s is shorter than t_min = {:.3} s of joint {} \
         (eq. 35): the MPC cannot preview a full unloading of that spring",
        spec.horizon.steps,
        seconds(spec.horizon.dt),
        seconds(h.horizon),
        h.t_min,
        h.joint
    )
}

/// The sizes report printed for a valid spec.
pub fn report(spec: &Spec) -> String {
    let s = ProblemSizes::of(spec);
    let c = &spec.constraints;
    let visco = spec
        .joints
        .iter()
        .filter(|j| j.actuator == Actuator::ViscoElastic)
        .count();
    let kind = if spec.wrench_dim == 6 {
        "spatial"
    } else {
        "planar"
    };
    let (friction, cop) = if spec.wrench_dim == 6 { (4, 4) } else { (2, 2) };
    let contact_names: Vec<&str> = spec.contacts.iter().map(|c| c.name.as_str()).collect();
    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(
        w,
        "spec {}: {kind} (base_dofs {}, wrench_dim {})",
        spec.name, spec.base_dofs, spec.wrench_dim
    );
    let _ = writeln!(
        w,
        "joints: {} ({} series-elastic, {visco} visco-elastic)",
        s.n,
        s.n - visco
    );
    let _ = writeln!(w, "contacts: {} ({})", s.n_c, contact_names.join(", "));
    let _ = writeln!(
        w,
        "horizon: {} x {} s = {} s",
        s.N,
        seconds(spec.horizon.dt),
        seconds(spec.horizon.steps as f64 * spec.horizon.dt)
    );
    let _ = writeln!(
        w,
        "task wrench W_T (eq. 8): {} = {} base + {} contacts x {}",
        s.task_dim, spec.base_dofs, s.n_c, s.wrench_dim
    );
    let _ = writeln!(
        w,
        "decision variables: {} = plan {} ({} joints x {} steps) + slacks {}",
        s.variables, s.plan, s.n, s.N, s.slacks
    );
    let _ = writeln!(w, "constraint rows:");
    let _ = writeln!(
        w,
        "  motor torque (eq. 7):   {:>6} simple bounds   {}",
        s.motor_torque_bounds,
        hardness(c.motor_torque)
    );
    let _ = writeln!(
        w,
        "  motor velocity (eq. 6): {:>6} two-sided rows  {}",
        s.motor_velocity_rows,
        hardness(c.motor_velocity)
    );
    let _ = writeln!(
        w,
        "  spring torque (eq. 5):  {:>6} two-sided rows  {}",
        s.spring_torque_rows,
        hardness(c.spring_torque)
    );
    let _ = writeln!(
        w,
        "  contact (eq. 3):        {:>6} rows            {}",
        s.contact_rows,
        hardness(c.contact)
    );
    let _ = writeln!(
        w,
        "  rows per contact per stage: {} (1 two-sided normal force, {friction} friction, \
         {cop} centre of pressure)",
        s.contact_rows_per_contact
    );
    let _ = writeln!(
        w,
        "  general rows: {} (velocity + spring torque + contact), plus {} simple bounds",
        s.rows, s.motor_torque_bounds
    );
    let _ = writeln!(w, "{}", horizon_line(spec, &horizon_check(spec)));
    out
}
