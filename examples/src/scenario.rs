//! The load-shift and foot-lift experiment of Sec. VII.B (Fig. 2, Fig. 3) in closed loop:
//! the C-Runner ([`crate::plant`]) under the controller of Fig. 1 at 1 kHz, with the
//! instantaneous (eq. 11) or the predictive (Sec. VI, `mpc_generated::c_runner_sea`)
//! force distribution.
//!
//! Task: start in static staggered double stance (left foot forward), move the CoM goal
//! over the left sole (quintic, [`ScenarioOptions::shift`]), disable the right contact at
//! the release time, then lift the right foot with its interaction-mode impedance
//! ([`ScenarioOptions::lift_height`] over [`ScenarioOptions::lift_duration`]). The
//! instantaneous QP learns of the release when it happens
//! ([`ScenarioOptions::qp_release`]); the MPC sees it in its contact schedule one horizon
//! ahead and the contact is disabled at [`ScenarioOptions::mpc_release`].
//!
//! Gains (chosen here, not from the paper, which gives none; tuned in this closed loop):
//! CoM compliance K = (600 N/m, 2000 N/m, 300 N m/rad), D = (150, 300, 30); foot compliance
//! K = (300 N/m, 1500 N/m, 30 N m/rad), D = (60, 120, 3). Joint controller, contact limits
//! and task weights come from the spec.
//!
//! Joint control: ES-pi (eq. 17) for both distributions with the spec's actuators and
//! `xi` = [`ScenarioOptions::joint_xi`] (0.2). The MPC run uses the motor damping as printed
//! (`-D_eta eta'`); its stage-0 reference is the measured spring torque, so the damping acts
//! as a joint damper `-D_eta q'`, which its closed loop needs (with [`EtaDamping::Relative`]
//! the term vanishes identically, and that run unloaded the right foot before the plan did
//! and fell at 2.0 s). The QP run damps the deflection rate instead
//! ([`EtaDamping::Relative`], see [`distribution_damping`]).

mod log;

pub use log::{Log, Sample};

use crate::plant::{C_RUNNER_SOLES, Plant, PlantError, PlantOptions};
use mpc_runtime::balancer::{BalanceReference, BalancerGains, FootGains, FootGoal};
use mpc_runtime::controller::{
    Command, ConfigError, ContactConfig, Controller, ControllerConfig, DistributionStatus,
    FootReference, JointConfig, Measurement, Reference,
};
use mpc_runtime::distribution::ContactLimits;
use mpc_runtime::joint_control::{EtaDamping, JointParams};
use mpc_runtime::mpc::{ContactMode, PredictiveSolver};
use mpc_runtime::robot::{BaseKind, RobotModel};
use nalgebra::{Matrix6, Vector6};
use std::time::Instant;

/// Joints of the C-Runner, in the spec's (and the model's) order.
pub const NJ: usize = 6;
const JOINTS: [&str; NJ] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];
/// Contacts: left, right.
pub const NC: usize = 2;
/// Bandwidth of the instantaneous path's torque reference filter, rad/s (about 3.5 times
/// the actuators' sqrt(K/B) = 17 rad/s: fast, but with derivatives ES-pi can use).
const REFERENCE_BANDWIDTH: f64 = 60.0;
/// Default damping ratio of ES-pi's `eta` subsystem ([`ScenarioOptions::joint_xi`];
/// `D_eta` = 11.2 N m s/rad for the C-Runner's B, K). For the MPC, whose stage-0 `tau_d`,
/// `tau_d'` are the measured spring torque and its rate, `eta = q` and `eta' = q'`: the motor
/// damping is exactly a joint damper `-D_eta q'`, which slows the CoM. Measured (README,
/// "Joint damping"): the MPC's desired right force at the release is 23 N at 0.7, 11 N at
/// 0.3, 0.3 N at 0.2, 2 N at 0.15; at 0.1 the force overshoots to -57 N (a 114 N step).
pub const JOINT_XI: f64 = 0.2;
const RIGHT: usize = 1;
const LEFT: usize = 0;

/// Which force distribution runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// Eq. 11, the "uninformed" QP of Fig. 2 (red).
    Instantaneous,
    /// The generated MPC of `specs/c_runner_sea.json` (Fig. 2, blue).
    Predictive,
}

/// Which actuators the C-Runner has: the spec (and so the generated MPC and ES-pi or
/// VES-pi) of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Actuation {
    /// `specs/c_runner_sea.json`, ES-pi (eq. 17).
    #[default]
    SeriesElastic,
    /// `specs/c_runner_vea.json`, VES-pi (eq. 12).
    ViscoElastic,
}

impl Actuation {
    fn spec_path(self) -> &'static str {
        match self {
            Self::SeriesElastic => "specs/c_runner_sea.json",
            Self::ViscoElastic => "specs/c_runner_vea.json",
        }
    }
}

/// Timing and geometry of the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioOptions {
    /// Simulated time, s.
    pub duration: f64,
    /// Controller period (zero-order hold on the plant), s.
    pub dt: f64,
    /// Start and end of the CoM shift, s.
    pub shift: (f64, f64),
    /// CoM goal x at the end of the shift, relative to the left sole frame (its support
    /// polygon is -heel..toe = -0.05..0.15 m).
    pub com_over_left: f64,
    /// Time the instantaneous QP switches the right contact to interaction mode.
    pub qp_release: f64,
    /// Time the right contact is disabled in the MPC's schedule.
    pub mpc_release: f64,
    /// Rise of the right foot goal after the release, m, and its duration, s.
    pub lift_height: f64,
    pub lift_duration: f64,
    /// Joint angles (hip h, knee k) of the left leg in the initial stance; the right leg
    /// mirrors it (hip -(h + k), same knee: equal thigh and shank lengths put both soles at
    /// the same height, the right one as far behind the hip as the left is ahead). The
    /// ankles level the soles.
    pub left_leg: [f64; 2],
    /// Damping ratio `xi` of ES-pi's `eta` subsystem (both runs), `>= 0`.
    pub joint_xi: f64,
    pub actuation: Actuation,
    pub plant: PlantOptions,
    /// Stop the run at a fall.
    pub stop_on_fall: bool,
}

impl Default for ScenarioOptions {
    fn default() -> Self {
        Self {
            duration: 3.0,
            dt: 1e-3,
            shift: (0.1, 0.9),
            com_over_left: 0.0,
            qp_release: 0.90,
            mpc_release: 0.97,
            lift_height: 0.03,
            lift_duration: 0.3,
            left_leg: [0.15, -0.6],
            joint_xi: JOINT_XI,
            actuation: Actuation::SeriesElastic,
            plant: PlantOptions::default(),
            stop_on_fall: true,
        }
    }
}

/// Setup failures (the run itself never panics; tick errors are logged).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("reading {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("spec: {0}")]
    Spec(String),
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("robot model: {0}")]
    Robot(String),
    #[error("MPC solver setup: {0}")]
    Solver(String),
    #[error("invalid options: {0}")]
    Options(&'static str),
    #[error("reading the initial stance: {0}")]
    InitialState(String),
    #[error("the scenario thread panicked")]
    Thread,
}

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The controller configuration of a spec: joints, contacts and weights from it, gains as
/// documented in the module.
pub fn controller_config(spec: &mpc_spec::Spec, dt: f64) -> ControllerConfig {
    let joints = spec
        .joints
        .iter()
        .map(|j| JointConfig {
            name: j.name.clone(),
            params: match j.actuator {
                mpc_spec::Actuator::SeriesElastic => {
                    JointParams::series_elastic(j.motor_inertia, j.stiffness)
                }
                mpc_spec::Actuator::ViscoElastic => {
                    JointParams::visco_elastic(j.motor_inertia, j.stiffness, j.damping)
                }
            }
            .with_xi(JOINT_XI)
            .with_torque_limit(j.motor_torque_max),
            spring_torque_max: j.spring_torque_max,
        })
        .collect();
    let contacts = spec
        .contacts
        .iter()
        .zip(C_RUNNER_SOLES)
        .map(|(c, frame)| ContactConfig {
            name: c.name.clone(),
            frame: frame.to_string(),
            joints: c.joints.clone(),
            limits: ContactLimits {
                friction: c.friction,
                normal_force_min: c.normal_force_min,
                normal_force_max: c.normal_force_max,
                heel: c.cop.heel,
                toe: c.cop.toe,
                side: c.cop.side.unwrap_or(0.0),
            },
            foot: FootGains {
                K: [300.0, 1500.0, 30.0],
                D: [60.0, 120.0, 3.0],
            },
        })
        .collect();
    let w = &spec.cost.task;
    ControllerConfig {
        reference_bandwidth: Some(REFERENCE_BANDWIDTH),
        dt,
        joints,
        contacts,
        balancer: BalancerGains {
            K_com: [600.0, 2000.0, 300.0],
            D_com: [150.0, 300.0, 30.0],
        },
        com_weight: [w.com[0], w.com[1], w.com[2]],
        interaction_weight: w.interaction,
        regularization: 1e-8,
        max_iter: 100,
        horizon_dt: spec.horizon.dt,
        jacobian_damping: spec.cost.jacobian_damping,
        timing_window: 256,
    }
}

/// What ES-pi's motor damping acts on for each distribution. Eq. 11 does not know the
/// actuators: with eq. 17's `-D_eta eta'` its links feel `-D_eta q'` as a torque error it
/// does not see (at `xi` 0.7, 39 N m s/rad per joint: its CoM stalled 9 cm short of the left
/// sole during the shift and the run fell 0.9 s after the release; at `xi` 0.2 it fell 1.2 s
/// after). Damping the deflection rate leaves the torque error driven by `q''` alone.
pub fn distribution_damping(dist: Distribution) -> EtaDamping {
    match dist {
        Distribution::Instantaneous => EtaDamping::Relative,
        Distribution::Predictive => EtaDamping::Absolute,
    }
}

/// Quintic 0 -> 1 on [0, 1] with zero velocity and acceleration at both ends: (s, s', s'').
fn quintic(u: f64) -> (f64, f64, f64) {
    if u <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let (u2, u3) = (u * u, u * u * u);
    (
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - u) * (1.0 - u),
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
    )
}

/// Called after every tick of a predictive run with the time and the solver, which still
/// holds that tick's parameters and plan.
pub type Observer<'a> = &'a mut (dyn FnMut(f64, &mut dyn PredictiveSolver) + Send);

/// Runs the experiment with one distribution (on a thread with a large stack: the
/// generated solver holds its QP at fixed size).
pub fn run_scenario(dist: Distribution, opts: ScenarioOptions) -> Result<Log, ScenarioError> {
    run_scenario_observed(dist, opts, &mut |_, _| {})
}

/// [`run_scenario`] with an [`Observer`] of the MPC's ticks (not called for the QP).
pub fn run_scenario_observed(
    dist: Distribution,
    opts: ScenarioOptions,
    observe: Observer<'_>,
) -> Result<Log, ScenarioError> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("scenario".into())
            .stack_size(256 << 20)
            .spawn_scoped(s, || run_on_this_thread(dist, &opts, observe))
            .map_err(|_| ScenarioError::Thread)?
            .join()
            .map_err(|_| ScenarioError::Thread)?
    })
}

fn run_on_this_thread(
    dist: Distribution,
    opts: &ScenarioOptions,
    observe: Observer<'_>,
) -> Result<Log, ScenarioError> {
    let ok = |v: f64| v.is_finite() && v >= 0.0;
    let valid = ok(opts.duration)
        && opts.dt.is_finite()
        && opts.dt > 0.0
        && ok(opts.shift.0)
        && opts.shift.1 > opts.shift.0
        && ok(opts.qp_release)
        && ok(opts.mpc_release)
        && opts.lift_height.is_finite()
        && opts.lift_duration > 0.0;
    if !valid {
        return Err(ScenarioError::Options(
            "times must be finite and >= 0, dt and the shift/lift durations > 0",
        ));
    }
    let path = root("examples/robots/c_runner.urdf");
    let urdf = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Io {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    let spec = mpc_spec::Spec::load(root(opts.actuation.spec_path()))
        .map_err(|e| ScenarioError::Spec(e.to_string()))?;
    let model = RobotModel::from_urdf_str(&urdf, BaseKind::Planar, &JOINTS)
        .map_err(|e| ScenarioError::Robot(e.to_string()))?;
    let mut cfg = controller_config(&spec, opts.dt);
    if !(opts.joint_xi.is_finite() && opts.joint_xi >= 0.0) {
        return Err(ScenarioError::Options("joint_xi must be finite and >= 0"));
    }
    for joint in &mut cfg.joints {
        joint.params = joint
            .params
            .with_xi(opts.joint_xi)
            .with_damping(distribution_damping(dist));
    }
    let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, opts.plant.clone())?;
    let limits = Limits {
        tau_m_max: core::array::from_fn(|j| spec.joints[j].motor_torque_max),
        theta_dot_max: core::array::from_fn(|j| spec.joints[j].motor_velocity_max),
    };
    match dist {
        Distribution::Instantaneous => {
            let mut c = Controller::<NJ>::instantaneous(&model, cfg)?;
            simulate(
                &mut c,
                &mut plant,
                dist,
                opts,
                opts.qp_release,
                &limits,
                observe,
            )
        }
        Distribution::Predictive => {
            let setup = |e: mpc_runtime::qp::SetupError| ScenarioError::Solver(format!("{e:?}"));
            match opts.actuation {
                Actuation::SeriesElastic => {
                    let solver =
                        Box::new(mpc_generated::c_runner_sea::Solver::new().map_err(setup)?);
                    run_predictive(solver, &model, cfg, &mut plant, opts, &limits, observe)
                }
                Actuation::ViscoElastic => {
                    let solver =
                        Box::new(mpc_generated::c_runner_vea::Solver::new().map_err(setup)?);
                    run_predictive(solver, &model, cfg, &mut plant, opts, &limits, observe)
                }
            }
        }
    }
}

/// The MPC run with one generated solver.
fn run_predictive<P: PredictiveSolver>(
    solver: Box<P>,
    model: &RobotModel,
    cfg: ControllerConfig,
    plant: &mut Plant,
    opts: &ScenarioOptions,
    limits: &Limits,
    observe: Observer<'_>,
) -> Result<Log, ScenarioError> {
    let mut c = Controller::<NJ, _>::predictive_boxed(model, cfg, solver)?;
    simulate(
        &mut c,
        plant,
        Distribution::Predictive,
        opts,
        opts.mpc_release,
        limits,
        observe,
    )
}

struct Limits {
    tau_m_max: [f64; NJ],
    theta_dot_max: [f64; NJ],
}

fn to_controller(m: &crate::plant::Measurement) -> Measurement<NJ> {
    let arr3 = |v: &[f64]| -> [f64; 3] { core::array::from_fn(|i| v[i]) };
    let arr = |v: &[f64]| -> [f64; NJ] { core::array::from_fn(|i| v[i]) };
    Measurement {
        base_pose: arr3(&m.base),
        base_velocity: arr3(&m.base_velocity),
        q: arr(&m.q),
        q_dot: arr(&m.q_dot),
        theta: arr(&m.theta),
        theta_dot: arr(&m.theta_dot),
    }
}

/// Desired contact wrenches behind a torque reference: tau_d = -sum_i J_C,i,q^T W_C,i
/// (eq. 10) with both contacts' rows, solved for W_C = (W_C,left, W_C,right), sole axes.
pub fn wrenches_of_torque(J_q: [&[f64]; NC], tau_d: &[f64; NJ]) -> Option<[f64; 3 * NC]> {
    let A = Matrix6::from_fn(|j, c| -J_q[c / 3][(c % 3) * NJ + j]);
    let w = A.lu().solve(&Vector6::from_column_slice(tau_d))?;
    Some(core::array::from_fn(|i| w[i]))
}

fn cmd_fallback(cmd: &Command<NJ>) -> bool {
    !matches!(cmd.status.distribution, DistributionStatus::Solved { .. })
}

fn simulate<P: PredictiveSolver>(
    ctrl: &mut Controller<NJ, P>,
    plant: &mut Plant,
    dist: Distribution,
    opts: &ScenarioOptions,
    release: f64,
    limits: &Limits,
    observe: Observer<'_>,
) -> Result<Log, ScenarioError> {
    let [lh, lk] = opts.left_leg;
    let (rh, rk) = (-(lh + lk), lk);
    let q0 = [lh, lk, -lh - lk, rh, rk, -rh - rk];
    let mut tau_m = plant.set_static_stance(&q0, 0.0)?;
    let mut pm = plant.new_measurement();
    plant.measure_into(&mut pm)?;
    let mg = plant.robot_model().total_mass() * opts.plant.gravity[2].abs();

    // The goals start where the robot stands (read without a tick: a tick would start the
    // reference filter, the joint controllers and the warm start on goals it does not have).
    let m0 = to_controller(&pm);
    ctrl.observe(&m0)
        .map_err(|e| ScenarioError::InitialState(e.to_string()))?;
    let com0 = ctrl.robot_state().com();
    let (com0, pitch0) = ([com0.x, com0.z], m0.base_pose[2]);
    let sole0: [[f64; 3]; NC] = core::array::from_fn(|i| ctrl.contact_kinematics()[i].pose);
    let com1_x = sole0[LEFT][0] + opts.com_over_left;
    let base0_z = m0.base_pose[1];

    let steps = (opts.duration / opts.dt).round() as usize;
    let n_stages = ctrl.solver().map_or(0, |s| s.dims().steps);
    let horizon_dt = ctrl.config().horizon_dt;
    let mut schedule = vec![ContactMode::Balancing; n_stages * NC];
    let mut log = Log::new(dist, mg, release, opts.dt, steps);
    let mut fell = false;
    for k in 0..steps {
        let t = k as f64 * opts.dt;
        let m = to_controller(&pm);
        let (s, ds, dds) = quintic((t - opts.shift.0) / (opts.shift.1 - opts.shift.0));
        let T = opts.shift.1 - opts.shift.0;
        let dx = com1_x - com0[0];
        let balance = BalanceReference {
            com: [com0[0] + dx * s, com0[1]],
            com_vel: [dx * ds / T, 0.0],
            com_acc: [dx * dds / (T * T), 0.0],
            pitch: pitch0,
            pitch_rate: 0.0,
            pitch_acc: 0.0,
        };
        let (l, dl, _) = quintic((t - release) / opts.lift_duration);
        let right = FootReference {
            mode: if t >= release {
                ContactMode::Interaction
            } else {
                ContactMode::Balancing
            },
            goal: FootGoal {
                pose: [
                    sole0[RIGHT][0],
                    sole0[RIGHT][1] + opts.lift_height * l,
                    sole0[RIGHT][2],
                ],
                twist: [0.0, opts.lift_height * dl / opts.lift_duration, 0.0],
            },
        };
        let left = FootReference {
            mode: ContactMode::Balancing,
            goal: FootGoal {
                pose: sole0[LEFT],
                twist: [0.0; 3],
            },
        };
        let feet = [left, right];
        for (st, modes) in schedule.chunks_exact_mut(NC).enumerate() {
            let ts = t + (st + 1) as f64 * horizon_dt;
            modes[LEFT] = ContactMode::Balancing;
            modes[RIGHT] = if ts >= release - 1e-9 {
                ContactMode::Interaction
            } else {
                ContactMode::Balancing
            };
        }
        let r = Reference {
            balance,
            feet: &feet,
            schedule: (n_stages > 0).then_some(schedule.as_slice()),
        };
        let start = Instant::now();
        let result = ctrl.tick(&m, &r);
        let tick_s = start.elapsed().as_secs_f64();
        if let Some(solver) = ctrl.solver_mut() {
            observe(t, solver);
        }
        let (cmd, tick_error) = match result {
            Ok(c) => (c, false),
            Err(e) => (e.command, true),
        };
        tau_m.copy_from_slice(&cmd.tau_m);
        let kin = ctrl.contact_kinematics();
        let J_q = [kin[0].J_q.as_slice(), kin[1].J_q.as_slice()];
        let w_d = match dist {
            Distribution::Instantaneous => core::array::from_fn(|i| ctrl.contact_wrenches()[i]),
            Distribution::Predictive => {
                wrenches_of_torque(J_q, &cmd.tau_d).unwrap_or([f64::NAN; 6])
            }
        };
        let plan_stage = |stage: usize| -> [f64; 6] {
            ctrl.solver()
                .and_then(|p| {
                    let tau = &p.torque_reference().0[stage * NJ..(stage + 1) * NJ];
                    wrenches_of_torque(J_q, &core::array::from_fn(|j| tau[j]))
                })
                .unwrap_or(w_d)
        };
        let (w_plan1, w_plan_end) = (plan_stage(1), plan_stage(n_stages));
        // The desired joint torque: eq. 11's tau_d = -sum_i J_C,i,q^T W_C,i before the
        // reference filter (QP), the stage-0 tau_d (MPC, = the reference ES-pi tracks).
        let tau_d: [f64; NJ] = match dist {
            Distribution::Instantaneous => core::array::from_fn(|j| {
                -(0..NC)
                    .map(|i| {
                        (0..3)
                            .map(|a| J_q[i][a * NJ + j] * w_d[3 * i + a])
                            .sum::<f64>()
                    })
                    .sum::<f64>()
            }),
            Distribution::Predictive => cmd.tau_d,
        };
        // What tau should reach at the next tick: the MPC's stage-0 tau_d, tau_d_dot,
        // tau_d_ddot extrapolated over the tick (its tau_d equals the measured spring torque
        // at stage 0); the QP's desired tau_d.
        let tau_d_next: [f64; NJ] = match ctrl.solver() {
            Some(p) if !cmd_fallback(&cmd) => {
                let (a, b, c) = p.torque_reference();
                core::array::from_fn(|j| a[j] + b[j] * opts.dt + 0.5 * c[j] * opts.dt * opts.dt)
            }
            _ => tau_d,
        };
        // Base wrench sum_i J_C,i,u^T W_C,i (CoM coordinates) of a wrench set.
        let produced = |w: &[f64; 6]| -> [f64; 3] {
            core::array::from_fn(|r| {
                (0..NC)
                    .map(|i| {
                        (0..3)
                            .map(|a| kin[i].J_u[a * 3 + r] * w[3 * i + a])
                            .sum::<f64>()
                    })
                    .sum()
            })
        };
        let base_task: [f64; 3] = core::array::from_fn(|r| ctrl.task_wrench()[r]);
        let (base_d, base_plan1) = (produced(&w_d), produced(&w_plan1));
        // Soft-constraint slacks of the MPC's QP (x = [plan; slacks]).
        let mpc_slack_sum = ctrl.solver().map_or(0.0, |p| {
            let d = p.dims();
            p.solution()[d.joints * d.steps..]
                .iter()
                .map(|v| v.abs())
                .sum()
        });
        let com = ctrl.robot_state().com();
        let sample = Sample {
            mpc_slack_sum,
            base_task,
            base_d,
            base_plan1,
            tau_d_next,
            w_plan1,
            w_plan_end,
            t,
            w_d,
            w_true: core::array::from_fn(|i| pm.contacts[i / 3].planar_wrench()[i % 3]),
            tau_d,
            tau_ref: cmd.tau_d,
            tau: core::array::from_fn(|j| pm.tau[j]),
            tau_m: cmd.tau_m,
            theta_dot: m.theta_dot,
            com: [com.x, com.z],
            com_goal: balance.com,
            base: m.base_pose,
            left_sole: kin[LEFT].pose,
            right_sole: kin[RIGHT].pose,
            right_goal_z: right.goal.pose[1],
            limit_violation: cmd.status.saturated
                || (0..NJ).any(|j| {
                    cmd.tau_m[j].abs() > limits.tau_m_max[j]
                        || m.theta_dot[j].abs() > limits.theta_dot_max[j]
                }),
            fallback: cmd_fallback(&cmd),
            tick_error,
            tick_s,
        };
        // Fall: the trunk drops, tilts, or the stance foot slides or lifts.
        let drop = base0_z - sample.base[1] > 0.1 || (sample.base[2] - pitch0).abs() > 0.5;
        let slip = (sample.left_sole[0] - sole0[LEFT][0]).abs() > 0.02
            || (sample.left_sole[1] - sole0[LEFT][1]).abs() > 0.01;
        log.push(sample);
        if drop || slip {
            fell = true;
            if opts.stop_on_fall {
                break;
            }
        }
        if let Err(e) = plant
            .step(&tau_m, opts.dt)
            .and_then(|_| plant.measure_into(&mut pm))
        {
            log.plant_error = Some(e.to_string());
            fell = true;
            break;
        }
    }
    log.fell = fell;
    Ok(log)
}
