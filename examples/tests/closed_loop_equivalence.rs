//! The generated C-Runner solver inside the closed loop of Sec. VII.B gives the plans of the
//! clarabel reference on the very ticks the controller built: double stance, the load shift,
//! the preview of the release and single stance (the random instances of the equivalence
//! tests do not come from a real robot state).
#![allow(non_snake_case)]
use mpc_codegen::equivalence::{hard_violation, plan_cost, read_params};
use mpc_examples::scenario::{Distribution, ScenarioOptions, run_scenario_observed};
use mpc_runtime::mpc::PredictiveSolver;
use mpc_spec::Spec;
use nalgebra::DVector;

/// Ticks checked, s: rest, mid-shift, the release entering the preview, the release, single
/// stance.
const TIMES: [f64; 6] = [0.05, 0.5, 0.88, 0.93, 0.97, 1.15];

#[test]
fn generated_plans_match_the_reference_on_closed_loop_ticks() {
    let spec = Spec::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../specs/c_runner_sea.json"
    ))
    .unwrap();
    let opts = ScenarioOptions {
        duration: 1.2,
        ..ScenarioOptions::default()
    };
    let mut seen = Vec::new();
    let mut observe = |t: f64, solver: &mut dyn PredictiveSolver| {
        if TIMES.iter().any(|&a| (t - a).abs() < 0.5 * opts.dt) {
            let plan = DVector::from_column_slice(solver.plan());
            seen.push((t, read_params(solver), plan));
        }
    };
    let log = run_scenario_observed(Distribution::Predictive, opts.clone(), &mut observe).unwrap();
    assert!(!log.fell);
    assert_eq!(seen.len(), TIMES.len());
    for (t, params, plan) in &seen {
        let r = mpc_spec::reference::solve(&spec, params);
        assert!(r.status.is_solved(), "t = {t}: reference {:?}", r.status);
        let (J_gen, J_ref) = (plan_cost(&spec, params, plan), r.objective);
        // Relative to J, with a floor of 1 (N^2 s) for the near-zero costs of a robot at rest.
        let rel = (J_gen - J_ref) / J_ref.abs().max(1.0);
        let dplan = (plan - &r.plan).abs().max() / (1.0 + r.plan.abs().max());
        let hard = hard_violation(&spec, params, plan);
        eprintln!("t = {t:.2}: J {J_gen:.6} vs {J_ref:.6} ({rel:.1e}), plan {dplan:.1e}");
        assert!(rel.abs() < 1e-7, "t = {t}: objective {J_gen} vs {J_ref}");
        assert!(dplan < 1e-6, "t = {t}: plans differ by {dplan:e}");
        assert!(hard < 1e-8, "t = {t}: hard rows violated by {hard:e}");
    }
    // The preview is there: some checked tick plans with the right foot released ahead.
    assert!(seen.iter().any(|(_, p, _)| {
        p.modes[0][1] == mpc_spec::params::ContactMode::Balancing
            && p.modes.last().unwrap()[1] == mpc_spec::params::ContactMode::Interaction
    }));
}
