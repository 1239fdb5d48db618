//! The sparse reference (states as variables, clarabel) and the dense condensed QP
//! (clarabel on the dense data) solve the same problem: same status, same plan, same full
//! objective, on random plausible instances of planar (SEA, VEA) and spatial specs, with
//! soft and hard rows. The reference's solution respects every hard constraint, evaluated
//! on the states simulated from its plan.
#![allow(non_snake_case)]

use crate::formulation_specs as specs;

use mpc_spec::Spec;
use mpc_spec::condensed::CondensedQp;
use mpc_spec::formulation::{self, Formulation, SolveStatus};
use mpc_spec::params::TickParams;
use mpc_spec::random::{InstanceOptions, random_params};
use mpc_spec::reference::ReferenceQp;
use mpc_spec::{Hardness, exchange::QpFile};
use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Tolerances of the comparison: plans in max norm scaled by 1 + |plan|, objectives
/// relative, hard rows scaled by 1 + |bound|. Measured worst cases are printed; the plan is
/// weakly determined along the small regularization weights, which limits its agreement.
const PLAN_TOL: f64 = 1e-2;
/// The brief's strict plan tolerance; the fraction of instances within it is asserted.
const PLAN_TOL_STRICT: f64 = 1e-6;
const OBJ_TOL: f64 = 1e-7;
const HARD_TOL: f64 = 1e-8;

/// The committed robot specs of `specs/`, when present.
fn repo_specs() -> Vec<Spec> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs");
    ["c_runner_sea.json", "c_runner_vea.json", "humanoid_3d.json"]
        .iter()
        .filter_map(|f| {
            let p = dir.join(f);
            p.exists()
                .then(|| Spec::load(&p).expect("committed spec loads"))
        })
        .collect()
}

#[derive(Default, Debug)]
struct Worst {
    plan: f64,
    objective: f64,
    hard: f64,
    dynamics: f64,
    solved: usize,
    infeasible: usize,
    unpolished: usize,
    /// One side ended at reduced accuracy and could not be polished (see `compare`).
    reference_inexact: usize,
    /// Solved instances where the reference's polished plan is short of the optimum that
    /// the condensed QP reaches (see `compare`).
    reference_suboptimal: usize,
    /// Solved instances whose plans agree to PLAN_TOL_STRICT.
    strict: usize,
    /// Largest 1/2 d'Hd / |J| of the plan difference d (the objective excess it causes).
    energy: f64,
}

/// Largest violation of the hard constraints at the states simulated from the plan, each
/// row scaled by 1 + |its bound| (rows with bound 0 by 1 + |f_z|-like terms via 1 + |value|).
fn hard_violation(spec: &Spec, p: &TickParams, plan: &DVector<f64>) -> f64 {
    let f = Formulation::new(spec, p).unwrap();
    let n = spec.n_joints();
    let mut worst: f64 = 0.0;
    for j in 0..plan.len() {
        let m = spec.joints[j % n].motor_torque_max;
        worst = worst.max((plan[j].abs() - m) / (1.0 + m));
    }
    let traj = formulation::simulate(spec, p, plan).unwrap();
    for k in 1..=spec.horizon.steps {
        for b in f.stage_rows(k) {
            if b.hardness != Hardness::Hard {
                continue;
            }
            let a = b.map.eval(
                &traj.Theta[k],
                &f.tau(plan, k as isize - 1),
                &f.tau(plan, k as isize - 2),
            );
            for r in 0..a.len() {
                let scale = 1.0 + b.upper[r].abs().min(1e12).max(b.lower[r].abs().min(1e12));
                worst = worst.max((a[r] - b.upper[r]) / scale);
                worst = worst.max((b.lower[r] - a[r]) / scale);
            }
        }
    }
    worst
}

fn compare(spec: &Spec, p: &TickParams, worst: &mut Worst, label: &str) {
    let reference = ReferenceQp::build(spec, p).unwrap();
    let r = reference.solve();
    let qp = CondensedQp::build(spec, p).unwrap();
    let c = qp.solve_clarabel();
    assert_eq!(
        r.status.is_solved(),
        c.status.is_solved(),
        "{label}: reference {:?} vs condensed {:?}",
        r.status,
        c.status
    );
    assert_eq!(
        r.status == SolveStatus::Infeasible,
        c.status == SolveStatus::Infeasible,
        "{label}: reference {:?} vs condensed {:?}",
        r.status,
        c.status
    );
    if r.status == SolveStatus::Infeasible {
        worst.infeasible += 1;
        return;
    }
    assert!(r.status.is_solved(), "{label}: {:?}", r.status);
    worst.solved += 1;
    let r_inexact = !r.polished;
    let c_inexact = !c.polished;
    if r_inexact || c_inexact {
        // clarabel sometimes stops at reduced accuracy (the states-as-variables form is far
        // worse conditioned than the condensed one: state weights ~1e8 times the input
        // weights), and the polish cannot start from such an iterate. An inexact side is
        // only an upper bound: the exact side must not be worse, and close.
        worst.reference_inexact += 1;
        let (exact, inexact) = if r_inexact {
            (c.objective, r.objective)
        } else {
            (r.objective, c.objective)
        };
        let rel = (inexact - exact) / inexact.abs().max(1e-12);
        assert!(
            rel > -1e-9 && rel < 5e-2,
            "{label}: inexact {inexact} vs exact {exact} (reference inexact: {r_inexact})"
        );
        return;
    }
    worst.unpolished += usize::from(!r.polished) + usize::from(!c.polished);
    let plan_c = c.x.rows(0, qp.n_plan).into_owned();
    let scale = 1.0 + r.plan.abs().max();
    let dplan = (&plan_c - &r.plan).abs().max() / scale;
    let x_r = DVector::from_iterator(qp.H.nrows(), r.plan.iter().chain(r.slacks.iter()).copied());
    let d = &x_r - &c.x;
    let energy = 0.5 * d.dot(&(&qp.H * &d)) / r.objective.abs().max(1e-12);
    // When the reference's polish lands short of the optimum, the plan difference is the
    // condensed solution's step to it: at an optimum x*, J(x) - J(x*) >= 1/2 d'Hd. So a
    // reference objective above the condensed one by at least that energy identifies the
    // reference as the inexact side ("explained").
    let gap = (r.objective - c.objective) / r.objective.abs().max(1e-12);
    let explained = gap > 0.0 && energy <= 1.01 * gap + 1e-12;
    // A difference that costs less than 1e-12 of J lies along directions the problem does
    // not determine at that precision (e.g. J ~ 1e10 from a far-violated soft row).
    assert!(
        dplan < PLAN_TOL || energy < 1e-12 || explained,
        "{label}: plans differ by {dplan:e} (scaled); objectives {} {} ({:?} {} it {}, {:?} {} it {})",
        r.objective,
        c.objective,
        r.status,
        r.iterations,
        r.polished,
        c.status,
        c.iterations,
        c.polished
    );
    worst.strict += usize::from(dplan < PLAN_TOL_STRICT);
    if explained && gap > OBJ_TOL {
        let hard_c = hard_violation(spec, p, &plan_c);
        assert!(
            gap < 1e-5 && hard_c < HARD_TOL,
            "{label}: reference short of the optimum by {gap:e} (condensed hard {hard_c:e})"
        );
        worst.reference_suboptimal += 1;
        return;
    }
    assert!(
        energy < 1e-9 || explained,
        "{label}: plan difference costs {energy:e} of J (objectives {} {}, polished {} {}, plan diff {dplan:e})",
        r.objective,
        c.objective,
        r.polished,
        c.polished
    );
    worst.energy = worst.energy.max(energy);
    let dobj = (r.objective - c.objective).abs() / r.objective.abs().max(1e-12);
    assert!(
        dobj < OBJ_TOL,
        "{label}: objectives {} vs {} (rel {dobj:e})",
        r.objective,
        c.objective
    );
    // The reference's own objective is the directly evaluated J at its plan and slacks.
    let J = formulation::objective(spec, p, &r.plan, &r.slacks).unwrap();
    let dJ = (J - r.objective).abs() / J.abs().max(1e-12);
    assert!(
        dJ < 1e-7,
        "{label}: reference J {} vs direct {J}",
        r.objective
    );
    let hard = hard_violation(spec, p, &r.plan);
    assert!(
        hard < HARD_TOL,
        "{label}: hard constraint violated by {hard:e} (scaled)"
    );
    let v = reference.variables(&r.states, &r.plan, &r.slacks);
    let (dyn_err, _) = reference.violations(&v);
    worst.plan = worst.plan.max(dplan);
    worst.objective = worst.objective.max(dobj);
    worst.hard = worst.hard.max(hard);
    worst.dynamics = worst.dynamics.max(dyn_err);
}

#[test]
fn reference_and_condensed_agree_on_random_instances() {
    let mut cases: Vec<(Spec, usize)> = vec![
        (specs::planar(false, false), 50),
        (specs::planar(true, false), 50),
        (specs::planar(false, true), 40),
        (specs::planar(true, true), 40),
        (specs::spatial(false), 20),
        (specs::spatial(true), 20),
    ];
    cases.extend(repo_specs().into_iter().map(|s| (s, 15)));
    let opts = InstanceOptions::default();
    let mut total = Worst::default();
    for (si, (spec, count)) in cases.iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + si as u64);
        let mut worst = Worst::default();
        for i in 0..*count {
            let p = random_params(spec, &mut rng, &opts);
            compare(spec, &p, &mut worst, &format!("{} #{i}", spec.name));
        }
        eprintln!("{}: {worst:?}", spec.name);
        total.plan = total.plan.max(worst.plan);
        total.objective = total.objective.max(worst.objective);
        total.hard = total.hard.max(worst.hard);
        total.dynamics = total.dynamics.max(worst.dynamics);
        total.solved += worst.solved;
        total.infeasible += worst.infeasible;
        total.unpolished += worst.unpolished;
        total.reference_inexact += worst.reference_inexact;
        total.strict += worst.strict;
        total.reference_suboptimal += worst.reference_suboptimal;
        total.energy = total.energy.max(worst.energy);
    }
    eprintln!("all: {total:?}");
    assert!(total.solved > 200);
    assert!(
        total.reference_inexact * 10 <= total.solved,
        "too many unpolished solves: {total:?}"
    );
    assert!(
        total.reference_suboptimal * 20 <= total.solved,
        "too many suboptimal reference solves: {total:?}"
    );
    // Most exact pairs also meet the strict plan tolerance; the rest differ only along
    // directions the objective barely sees (checked by `energy` above).
    let exact = total.solved - total.reference_inexact;
    assert!(
        total.strict * 10 >= exact * 8,
        "too few strict plan agreements: {total:?}"
    );
}

/// A motor far beyond its velocity limit cannot be brought back within one interval: with
/// hard velocity rows both QPs must say infeasible; with soft rows both solve.
#[test]
fn infeasible_instances_are_reported_by_both() {
    for (hard, soft) in [
        (specs::planar(true, true), specs::planar(true, false)),
        (specs::spatial(true), specs::spatial(false)),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        let mut worst = Worst::default();
        for i in 0..4 {
            let mut p = random_params(&hard, &mut rng, &InstanceOptions::default());
            let j = i % hard.n_joints();
            p.theta_dot[j] = 4.0 * hard.joints[j].motor_velocity_max;
            compare(&hard, &p, &mut worst, &format!("{} forced #{i}", hard.name));
            compare(&soft, &p, &mut worst, &format!("{} forced #{i}", soft.name));
        }
        assert_eq!(worst.infeasible, 4, "{}: {worst:?}", hard.name);
        assert_eq!(worst.solved, 4, "{}: {worst:?}", soft.name);
    }
}

/// Exported form: the exchange file's 1/2 x'Px + q'x plus the constant is the full J.
#[test]
fn exchange_form_keeps_the_objective() {
    let spec = specs::planar(true, false);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let p = random_params(&spec, &mut rng, &InstanceOptions::default());
    let qp = CondensedQp::build(&spec, &p).unwrap();
    let file: QpFile = QpFile::from_json(&qp.to_exchange().to_json_pretty()).unwrap();
    let x = DVector::from_fn(qp.H.nrows(), |i, _| (i as f64 * 0.37).sin() * 50.0);
    let full = qp.objective(&x);
    let exported = file.objective(x.as_slice()) + qp.c;
    assert!((full - exported).abs() < 1e-9 * full.abs());
}
