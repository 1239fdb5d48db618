//! The Sec. VII.B release (Fig. 2), shortened to 1.1 s: the instantaneous QP drops the right
//! foot's load in one tick when told, the MPC's desired force changes smoothly.
#![allow(non_snake_case)]
use mpc_examples::figures;
use mpc_examples::scenario::{
    Actuation, Distribution, Log, ScenarioOptions, run_scenario, wrenches_of_torque,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RIGHT: usize = 1;

fn short() -> ScenarioOptions {
    ScenarioOptions {
        duration: 1.1,
        ..ScenarioOptions::default()
    }
}

fn run(d: Distribution) -> Log {
    let log = run_scenario(d, short()).unwrap();
    assert!(!log.fell, "{d:?} fell at {:.3} s", log.duration());
    assert!(log.plant_error.is_none());
    assert!((log.duration() - 1.1).abs() < 1e-9);
    log
}

#[test]
fn qp_drops_the_right_load_in_one_tick_and_the_mpc_does_not() {
    let opts = short();
    let qp = run(Distribution::Instantaneous);
    let mpc = run(Distribution::Predictive);
    let mg = qp.weight;
    assert!((mg - 304.11).abs() < 0.1, "m g = {mg}");

    // QP: the largest step is at the release tick and is the whole right-foot load.
    let (step, at) = qp.normal_force_step(RIGHT);
    let before = qp
        .desired_normal_force(RIGHT, opts.qp_release - opts.dt)
        .unwrap();
    let after = qp.desired_normal_force(RIGHT, opts.qp_release).unwrap();
    eprintln!("qp: step {step:.1} N at {at:.3} s, {before:.1} -> {after:.1} N");
    assert!((at - opts.qp_release).abs() < 0.5 * opts.dt, "step at {at}");
    assert!(before > 0.3 * mg, "right foot carried only {before} N");
    assert!(after.abs() < 0.01 * mg, "right force after release {after}");
    assert!((step - (before - after)).abs() < 1e-9);
    // The load went to the left foot in the same tick.
    let left_after = qp.desired_normal_force(0, opts.qp_release).unwrap();
    assert!(
        (left_after - mg).abs() < 0.1 * mg,
        "left {left_after} vs m g {mg}"
    );

    // MPC: no tick changes the desired right normal force by more than a few % of m g.
    let (mpc_step, mpc_at) = mpc.normal_force_step(RIGHT);
    eprintln!(
        "mpc: step {mpc_step:.2} N at {mpc_at:.3} s; right force at release {:.1} N",
        mpc.desired_normal_force(RIGHT, opts.mpc_release).unwrap()
    );
    assert!(mpc_step < 0.05 * step, "mpc step {mpc_step} vs qp {step}");
    assert!(mpc.fallbacks() <= 1, "{} fallbacks", mpc.fallbacks());

    // The CSV holds every tick of both runs with the logged values.
    let dir = std::env::temp_dir().join(format!("scenario_release_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("fig2.csv");
    figures::csv(&path, &qp, &mpc).unwrap();
    figures::fig2(&dir.join("fig2.svg"), &qp, &mpc).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 2 * figures::csv_columns_per_run());
    let col = header
        .iter()
        .position(|h| *h == "qp.right.fz_desired")
        .unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), qp.samples.len());
    let k = (opts.qp_release / opts.dt).round() as usize;
    assert!((rows[k][0] - opts.qp_release).abs() < 1e-9);
    assert!((rows[k][col] - after).abs() < 1e-5 * (1.0 + after.abs()));
    assert!((rows[k - 1][col] - before).abs() < 1e-5 * before);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The sample at time `t` (1 kHz log).
fn at(log: &Log, t: f64) -> &mpc_examples::scenario::Sample {
    let k = (t / log.dt).round() as usize;
    &log.samples[k]
}

/// After the release: the right sole is off the ground and has risen by `lift` (m) at the end
/// of the run, and the left sole has not moved by more than 5 mm (no slip).
fn check_lift_and_stance(name: &str, log: &Log, off_from: f64, lift: f64) {
    let first = &log.samples[0];
    let last = log.samples.last().unwrap();
    let rise = last.right_sole[1] - first.right_sole[1];
    let slip = (last.left_sole[0] - first.left_sole[0]).abs();
    eprintln!(
        "{name}: right sole rose {:.1} mm, left sole moved {:.2} mm",
        1e3 * rise,
        1e3 * slip
    );
    assert!(rise > lift, "{name}: right sole rose only {rise} m");
    assert!(slip < 5e-3, "{name}: left sole moved {slip} m");
    let mut t = off_from;
    while t <= log.duration() - log.dt {
        let f = log.true_normal_force(RIGHT, t).unwrap();
        assert!(
            f.abs() < 1e-9,
            "{name}: right foot touches ({f} N) at {t:.3} s"
        );
        t += 0.01;
    }
}

/// The paper's claim for the MPC (Fig. 2, blue): it sees the release coming and has the
/// right contact force near zero when the contact is disabled at t = 0.97 s (here below
/// 3 % of m g: about 0.1 % remain), within the actuator limits, and the robot keeps
/// balancing on the left foot and lifts the right one.
#[test]
fn mpc_unloads_the_right_foot_before_the_release() {
    let (opts, mpc, f) = mpc_release("mpc", Actuation::SeriesElastic);
    let mg = mpc.weight;
    assert!(f.abs() < 0.03 * mg, "right force at release {f} N");
    // 0.15 s before the release it still carried weight (the CoM was 1.2 cm short of the
    // goal): the last of the unloading is the preview's.
    let early = mpc
        .desired_normal_force(RIGHT, opts.mpc_release - 0.15)
        .unwrap();
    assert!(
        early > 0.15 * mg,
        "right force 0.15 s before release {early} N"
    );
    // The CoM arrived over the left sole (within 1 cm of the goal) by the release.
    let s = at(&mpc, opts.mpc_release);
    assert!(
        (s.com[0] - s.com_goal[0]).abs() < 0.01,
        "CoM {:?} goal {:?}",
        s.com,
        s.com_goal
    );
    check_lift_and_stance("mpc", &mpc, 1.1, 0.015);
}

/// The same release with `specs/c_runner_vea.json` (knees and ankles visco-elastic, VES-pi):
/// balanced, within the limits, the right foot unloaded to a few % of m g (6 % remain: less
/// clean than the series-elastic run) and lifted. With the motor-torque weight at 1e-4 it
/// fell at 0.60 s (see the spec's description).
#[test]
fn mpc_visco_elastic_balances_through_the_release() {
    let (_, mpc, f) = mpc_release("mpc vea", Actuation::ViscoElastic);
    assert!(f.abs() < 0.1 * mpc.weight, "right force at release {f} N");
    check_lift_and_stance("mpc vea", &mpc, 1.1, 0.015);
}

/// The MPC's 1.6 s run with `actuation`: balanced through it, no limit violation, no
/// fallback; returns the options, the log and the desired right normal force at the release.
fn mpc_release(name: &str, actuation: Actuation) -> (ScenarioOptions, Log, f64) {
    let opts = ScenarioOptions {
        duration: 1.6,
        actuation,
        ..ScenarioOptions::default()
    };
    let mpc = run_scenario(Distribution::Predictive, opts.clone()).unwrap();
    assert!(!mpc.fell, "{name}: fell at {:.3} s", mpc.duration());
    assert!((mpc.duration() - 1.6).abs() < 1e-9);
    assert_eq!(mpc.limit_violations(), 0);
    assert_eq!(mpc.fallbacks(), 0);
    let f = mpc.desired_normal_force(RIGHT, opts.mpc_release).unwrap();
    eprintln!(
        "{name}: right force at release {f:.2} N ({:.1} % of m g)",
        100.0 * f / mpc.weight
    );
    (opts, mpc, f)
}

/// The instantaneous QP's run balances through the release and the lift too (Fig. 2, red:
/// the robot stays balanced in both). With eq. 17's motor damping as printed it fell at
/// 1.77 s; see `scenario::distribution_damping`.
#[test]
fn qp_balances_on_the_left_foot_after_its_release() {
    let opts = ScenarioOptions {
        duration: 2.2,
        ..ScenarioOptions::default()
    };
    let qp = run_scenario(Distribution::Instantaneous, opts.clone()).unwrap();
    assert!(!qp.fell, "fell at {:.3} s", qp.duration());
    assert!((qp.duration() - 2.2).abs() < 1e-9);
    assert_eq!(qp.limit_violations(), 0);
    assert_eq!(qp.fallbacks(), 0);
    let last = qp.samples.last().unwrap();
    assert!(
        (last.com[0] - last.com_goal[0]).abs() < 0.02,
        "CoM {:?} goal {:?}",
        last.com,
        last.com_goal
    );
    check_lift_and_stance("qp", &qp, 1.1, 0.015);
}

#[test]
fn wrenches_of_torque_inverts_eq_10() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let J: [Vec<f64>; 2] =
            core::array::from_fn(|_| (0..18).map(|_| rng.random_range(-1.0..1.0)).collect());
        let W: [f64; 6] = core::array::from_fn(|_| rng.random_range(-300.0..300.0));
        let tau: [f64; 6] = core::array::from_fn(|j| {
            -(0..2)
                .map(|i| (0..3).map(|a| J[i][a * 6 + j] * W[3 * i + a]).sum::<f64>())
                .sum::<f64>()
        });
        let w = wrenches_of_torque([&J[0], &J[1]], &tau).unwrap();
        for (a, b) in w.iter().zip(&W) {
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
}
