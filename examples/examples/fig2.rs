//! Sec. VII.B of the paper: load shift onto the left foot and lift of the right foot under
//! the instantaneous QP and the MPC force distribution. Writes fig2.svg, fig3.svg and
//! fig2.csv into `--out` and prints the figures of merit as `name value` lines.

use clap::Parser;
use mpc_examples::figures;
use mpc_examples::plant::PlantOptions;
use mpc_examples::scenario::{Actuation, Distribution, Log, ScenarioOptions, run_scenario};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
struct Args {
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Simulated time per run, s.
    #[arg(long, default_value_t = 3.0)]
    duration: f64,
    /// Left hip and knee angle of the initial stance (the right leg mirrors it), rad.
    #[arg(long, num_args = 2, default_values_t = [0.15, -0.6], allow_negative_numbers = true)]
    left_leg: Vec<f64>,
    /// CoM goal x at the end of the shift, relative to the left sole frame, m.
    #[arg(long, default_value_t = ScenarioOptions::default().com_over_left, allow_negative_numbers = true)]
    com_over_left: f64,
    /// End of the CoM shift (it starts at 0.1 s), s.
    #[arg(long, default_value_t = ScenarioOptions::default().shift.1)]
    shift_end: f64,
    /// Rise of the right foot goal after the release, m.
    #[arg(long, default_value_t = ScenarioOptions::default().lift_height)]
    lift_height: f64,
    /// Damping ratio of ES-pi's motor-side (eta) subsystem, both runs.
    #[arg(long, default_value_t = ScenarioOptions::default().joint_xi)]
    joint_xi: f64,
    /// Visco-elastic joints (specs/c_runner_vea.json, VES-pi) instead of series-elastic ones.
    #[arg(long)]
    visco_elastic: bool,
    /// Plant link masses and inertias over the controller model's (model mismatch).
    #[arg(long, default_value_t = 1.0)]
    mass_scale: f64,
}

fn print_run(name: &str, log: &Log) {
    let release = log.release;
    // The release event of Fig. 2: up to 0.2 s after the contact is disabled (a later fall
    // would dominate the whole-run value, printed as well).
    let (step, at) = log.normal_force_step_in(1, 0.0, release + 0.2);
    println!("{name}.right_normal_force_step_N {step:.3}");
    println!("{name}.right_normal_force_step_at_s {at:.3}");
    let (step, at) = log.normal_force_step(1);
    println!("{name}.right_normal_force_step_whole_run_N {step:.3}");
    println!("{name}.right_normal_force_step_whole_run_at_s {at:.3}");
    println!(
        "{name}.right_normal_force_at_release_N {:.3}",
        log.desired_normal_force(1, release).unwrap_or(f64::NAN)
    );
    println!("{name}.limit_violations {}", log.limit_violations());
    println!("{name}.fallbacks {}", log.fallbacks());
    println!(
        "{name}.torque_tracking_rms_Nm {:.4}",
        log.torque_tracking_rms()
    );
    println!("{name}.tick_us_median {:.1}", log.tick_quantile(0.5) * 1e6);
    println!("{name}.tick_us_p99 {:.1}", log.tick_quantile(0.99) * 1e6);
    println!("{name}.simulated_s {:.3}", log.duration());
}

fn run(args: &Args) -> Result<bool, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(&args.out)?;
    let opts = ScenarioOptions {
        duration: args.duration,
        left_leg: [args.left_leg[0], args.left_leg[1]],
        com_over_left: args.com_over_left,
        shift: (0.1, args.shift_end),
        lift_height: args.lift_height,
        joint_xi: args.joint_xi,
        actuation: if args.visco_elastic {
            Actuation::ViscoElastic
        } else {
            Actuation::SeriesElastic
        },
        plant: PlantOptions {
            mass_scale: args.mass_scale,
            ..PlantOptions::default()
        },
        ..ScenarioOptions::default()
    };
    let qp = run_scenario(Distribution::Instantaneous, opts.clone())?;
    let mpc = run_scenario(Distribution::Predictive, opts)?;
    figures::fig2(&args.out.join("fig2.svg"), &qp, &mpc)?;
    figures::fig3(&args.out.join("fig3.svg"), &qp, &mpc)?;
    figures::csv(&args.out.join("fig2.csv"), &qp, &mpc)?;
    println!("robot.weight_N {:.3}", qp.weight);
    print_run("qp", &qp);
    print_run("mpc", &mpc);
    for (n, l) in [("qp", &qp), ("mpc", &mpc)] {
        if let Some(e) = &l.plant_error {
            eprintln!("{n}: plant error: {e}");
        }
    }
    let fell = qp.fell || mpc.fell;
    for (n, l) in [("qp", &qp), ("mpc", &mpc)] {
        println!(
            "{n}.fell_at_s {:.3}",
            if l.fell { l.duration() } else { f64::NAN }
        );
    }
    println!("fell {fell}");
    Ok(!fell)
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(2),
        Err(e) => {
            eprintln!("fig2: {e}");
            ExitCode::FAILURE
        }
    }
}
