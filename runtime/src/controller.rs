//! The controller tick (Fig. 1): balancer (Sec. III) -> force distribution, instantaneous
//! (eq. 11) or predictive (Sec. VI) -> ES-pi / VES-pi per joint (Sec. IV) -> motor torques.
//!
//! [`Controller::tick`] allocates nothing and never panics: every buffer is sized in the
//! constructor, loops are bounded by the sizes and the QP iteration caps.
//!
//! # Scope
//!
//! Planar robots ([`BaseKind::Planar`], wrench_dim 3), the C-Runner case of the paper.
//!
//! # Torque reference of the instantaneous distribution
//!
//! tau_d = -sum_i J_C,i,q^T W_C,i (lower line of eq. 10, the contract's sign), with
//! tau_d_dot = tau_d_ddot = 0: the instantaneous distribution has no model of how W_C
//! evolves, which is exactly its weakness on elastic robots (Sec. VI).
//!
//! # Failures and the safe command
//!
//! * Invalid input (non-finite or wrongly sized measurement / reference, a state the robot
//!   model rejects) or a non-finite result: [`TickError`] with the **safe command**: each
//!   motor holds the last nominal motor torque minus motor damping, tau_m = tau_m,last -
//!   D_eta theta_dot (the damping term dropped if theta_dot is not finite), clipped to
//!   tau_m,max. Controller state (joint controllers, plans) is not advanced.
//! * Instantaneous QP not solved (infeasible, iteration cap, numerics): tau_d of the last
//!   successful tick is held with zero derivatives ([`DistributionStatus::Fallback`]). QP
//!   data that overflowed (finite but absurd measurements) count as invalid input.
//! * Predictive solver not [`MpcStatus::Solved`]: the torque reference of the last
//!   successful plan at the time elapsed since it (ticks x dt, linear between its stages,
//!   held at stage N when the plan is exhausted; the status reports the stage s below that
//!   time), tau_d clipped to +-spring_torque_max; the solver's warm start is reset.
//! * Singular configuration: the instantaneous distribution never inverts J_C,i,l and the
//!   predictive extrapolation uses the damped inverse, so the torques stay finite;
//!   [`CommandStatus::singular`] flags |det J_C,i,l| < [`SINGULAR_DET`] for a balancing
//!   contact.

mod extrapolation;
mod reference_filter;
mod standing;
mod timing;

pub use extrapolation::{Extrapolation, expm3};
pub use reference_filter::ReferenceFilter;
pub use standing::StandingMotion;
pub use timing::{TickTimer, TimingStats};

use crate::balancer::{
    BalanceReference, Balancer, BalancerError, BalancerGains, ComTask, ContactKinematics,
    FootGains, FootGoal, JacobianBuffers, compliance_wrench,
};
use crate::distribution::{
    ContactLimits, DistributionConfig, DistributionError, ForceDistribution,
};
use crate::joint_control::{
    JointControlError, JointControllers, JointError, JointMeasurement, JointParams, TorqueReference,
};
use crate::mpc::{ContactMode, MpcDims, MpcReport, MpcStatus, ParamsMut, PredictiveSolver};
use crate::qp::Status;
use crate::robot::{BaseKind, FrameId, RobotError, RobotModel, RobotState};
use std::time::Instant;

/// |det J_C,i,l| below which a balancing contact counts as singular (reported only).
pub const SINGULAR_DET: f64 = 1e-4;

/// One elastic joint: its ES-pi / VES-pi parameters (with the motor torque limit) and the
/// spring torque bound used to clip fallback references.
#[derive(Debug, Clone, PartialEq)]
pub struct JointConfig {
    pub name: String,
    /// Must carry `tau_m_max` (eq. 7).
    pub params: JointParams,
    /// tau_max, N m.
    pub spring_torque_max: f64,
}

/// One contact: its sole frame, its joints (spec order), constraints and foot compliance.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactConfig {
    pub name: String,
    /// URDF frame of the sole (contact wrenches are expressed in its axes).
    pub frame: String,
    /// The 3 joints realizing its wrench, in the order of J_C,i,l's columns.
    pub joints: Vec<String>,
    pub limits: ContactLimits,
    pub foot: FootGains,
}

/// Everything the controller needs besides the robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// Tick period, s.
    pub dt: f64,
    /// In the model's (and the solver's) joint order.
    pub joints: Vec<JointConfig>,
    pub contacts: Vec<ContactConfig>,
    pub balancer: BalancerGains,
    /// Task weights of eq. 11 (base rows; interaction-mode contact rows).
    pub com_weight: [f64; 3],
    pub interaction_weight: f64,
    /// eps of the instantaneous distribution (see [`crate::distribution`]).
    pub regularization: f64,
    /// Iteration cap of the instantaneous QP.
    pub max_iter: usize,
    /// Instantaneous path: bandwidth (rad/s) of the critically damped filter that gives
    /// ES-pi / VES-pi a tau_d with derivatives ([`ReferenceFilter`]); None hands the QP's
    /// tau_d over as it is, with zero derivatives.
    pub reference_bandwidth: Option<f64>,
    /// Predictive path: the spec's horizon dt and its `jacobian_damping` (> 0), used by
    /// the extrapolation's damped inverse of J_C,i,l.
    pub horizon_dt: f64,
    pub jacobian_damping: f64,
    /// Ticks in the timing window.
    pub timing_window: usize,
}

/// Errors of construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("invalid controller configuration: {0}")]
    Invalid(String),
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Balancer(#[from] BalancerError),
    #[error(transparent)]
    Distribution(#[from] DistributionError),
    #[error(transparent)]
    Joint(#[from] JointError),
}

/// Measured state of one tick. Base: pelvis (x, z, pitch) and (v_x, v_z, omega_y) as the
/// robot model's planar base; joints in configuration order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const NJ: usize> {
    pub base_pose: [f64; 3],
    pub base_velocity: [f64; 3],
    pub q: [f64; NJ],
    pub q_dot: [f64; NJ],
    pub theta: [f64; NJ],
    pub theta_dot: [f64; NJ],
}

/// Mode and goal of one contact. The goal drives the foot compliance W_C,i,d while the
/// contact is in interaction mode, now or (predictive path) at a stage of the schedule.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootReference {
    pub mode: ContactMode,
    pub goal: FootGoal,
}

/// Goals of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<'a> {
    pub balance: BalanceReference,
    /// One per contact, in configuration order.
    pub feet: &'a [FootReference],
    /// Predictive path only: contact modes at stages 1..N (N x n_c, row-major); `None`
    /// holds the current modes over the horizon.
    pub schedule: Option<&'a [ContactMode]>,
}

/// Why a distribution fell back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    Qp(Status),
    Mpc(MpcStatus),
}

/// Outcome of the force distribution in one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistributionStatus {
    Solved {
        iterations: usize,
    },
    /// `stage` of the last good plan was used (0: the held tau_d of the instantaneous path,
    /// or no plan yet).
    Fallback {
        failure: Failure,
        stage: usize,
    },
    /// The tick failed before the distribution ran (the safe command of a [`TickError`]).
    NotRun,
}

/// Status of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandStatus {
    pub distribution: DistributionStatus,
    /// Some motor torque was clipped to tau_m,max.
    pub saturated: bool,
    /// A balancing contact is near a singular configuration.
    pub singular: bool,
}

/// Motor torques and the torque reference they realize.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<const NJ: usize> {
    pub tau_m: [f64; NJ],
    pub tau_d: [f64; NJ],
    pub status: CommandStatus,
}

/// What went wrong in a tick.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TickErrorKind {
    #[error("measurement {field}[{index}] is not finite")]
    NonFiniteMeasurement { field: &'static str, index: usize },
    #[error("invalid reference: {0}")]
    InvalidReference(&'static str),
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Balancer(#[from] BalancerError),
    #[error(transparent)]
    Distribution(#[from] DistributionError),
    #[error(transparent)]
    Joint(#[from] JointError),
    #[error("the tick produced a non-finite value")]
    NonFiniteOutput,
}

/// A failed tick with the safe command to apply (see the module docs).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{kind}")]
pub struct TickError<const NJ: usize> {
    pub kind: TickErrorKind,
    pub command: Command<NJ>,
}

/// Marker for a controller without a predictive solver; it has no values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoPredictive {}

impl PredictiveSolver for NoPredictive {
    fn dims(&self) -> MpcDims {
        match *self {}
    }
    fn params_mut(&mut self) -> ParamsMut<'_> {
        match *self {}
    }
    fn solve(&mut self) -> MpcReport {
        match *self {}
    }
    fn reset_warm_start(&mut self) {
        match *self {}
    }
    fn solution(&self) -> &[f64] {
        match *self {}
    }
    fn states(&self) -> &[f64] {
        match *self {}
    }
    fn torque_reference(&self) -> (&[f64], &[f64], &[f64]) {
        match *self {}
    }
    fn objective(&self) -> f64 {
        match *self {}
    }
}

/// A borrowed solver behind `&mut dyn PredictiveSolver`, for callers that pick the
/// generated solver at run time: `Controller::<NJ, DynSolver>::predictive(.., DynSolver(s))`.
pub struct DynSolver<'a>(pub &'a mut dyn PredictiveSolver);

impl core::fmt::Debug for DynSolver<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "DynSolver({:?})", self.0.dims())
    }
}

impl PredictiveSolver for DynSolver<'_> {
    fn dims(&self) -> MpcDims {
        self.0.dims()
    }
    fn params_mut(&mut self) -> ParamsMut<'_> {
        self.0.params_mut()
    }
    fn solve(&mut self) -> MpcReport {
        self.0.solve()
    }
    fn reset_warm_start(&mut self) {
        self.0.reset_warm_start()
    }
    fn solution(&self) -> &[f64] {
        self.0.solution()
    }
    fn states(&self) -> &[f64] {
        self.0.states()
    }
    fn torque_reference(&self) -> (&[f64], &[f64], &[f64]) {
        self.0.torque_reference()
    }
    fn objective(&self) -> f64 {
        self.0.objective()
    }
}

/// The predictive distribution and its fallback memory.
#[derive(Debug)]
struct Predictive<P> {
    solver: Box<P>,
    dims: MpcDims,
    extrapolation: Extrapolation,
    /// Torque reference of the last solved plan, (N+1) x n each.
    plan_tau_d: Vec<f64>,
    plan_tau_d_dot: Vec<f64>,
    plan_tau_d_ddot: Vec<f64>,
    has_plan: bool,
    /// Ticks since the last solved plan.
    shift: usize,
}

#[derive(Debug)]
enum Engine<P> {
    Instantaneous(Box<ForceDistribution>),
    Predictive(Box<Predictive<P>>),
}

/// The balance controller of Fig. 1 for `NJ` joints.
#[derive(Debug)]
pub struct Controller<const NJ: usize, P: PredictiveSolver = NoPredictive> {
    cfg: ControllerConfig,
    balancer: Balancer,
    state: RobotState,
    frames: Vec<FrameId>,
    contact_joints: Vec<[usize; 3]>,
    joints: JointControllers<NJ>,
    engine: Engine<P>,
    y: Vec<f64>,
    nu: Vec<f64>,
    jac: JacobianBuffers,
    kin: Vec<ContactKinematics>,
    foot_wrenches: Vec<[f64; 3]>,
    modes: Vec<ContactMode>,
    J_u: Vec<f64>,
    /// J_x,l of [`Balancer::base_joint_jacobian`] (3 x NJ).
    J_xl: Vec<f64>,
    W_T: Vec<f64>,
    W_C: Vec<f64>,
    /// tau_d of the last tick (after the reference filter, if any).
    tau_d: [f64; NJ],
    /// Instantaneous path: tau_d of the last solved eq. 11 (held on a QP failure).
    qp_tau_d: [f64; NJ],
    reference_filter: Option<ReferenceFilter<NJ>>,
    /// Motor torque of the last nominal command (held by the safe command).
    tau_m_nominal: [f64; NJ],
    /// Motor torque of the last command handed out (nominal or safe): tau_-1 of the MPC.
    tau_m_applied: [f64; NJ],
    D_eta: [f64; NJ],
    tau_m_max: [f64; NJ],
    timer: TickTimer,
}

impl<const NJ: usize> Controller<NJ, NoPredictive> {
    /// A controller with the instantaneous force distribution (eq. 11).
    pub fn instantaneous(model: &RobotModel, cfg: ControllerConfig) -> Result<Self, ConfigError> {
        let dist = ForceDistribution::new(DistributionConfig {
            base_dofs: 3,
            wrench_dim: 3,
            contacts: cfg.contacts.iter().map(|c| c.limits).collect(),
            com_weight: cfg.com_weight.to_vec(),
            interaction_weight: cfg.interaction_weight,
            regularization: cfg.regularization,
            max_iter: cfg.max_iter,
        })?;
        Self::build(model, cfg, Engine::Instantaneous(Box::new(dist)))
    }
}

impl<const NJ: usize, P: PredictiveSolver> Controller<NJ, P> {
    /// A controller with a generated MPC force distribution (Sec. VI). The solver's joints
    /// and contacts must be those of `cfg`, in the same order (it is checked by size).
    pub fn predictive(
        model: &RobotModel,
        cfg: ControllerConfig,
        solver: P,
    ) -> Result<Self, ConfigError> {
        Self::predictive_boxed(model, cfg, Box::new(solver))
    }

    /// [`Self::predictive`] for a solver already on the heap: generated solvers hold their
    /// QP at fixed size (megabytes for the C-Runner specs), too large to pass by value on
    /// a small thread stack.
    pub fn predictive_boxed(
        model: &RobotModel,
        cfg: ControllerConfig,
        solver: Box<P>,
    ) -> Result<Self, ConfigError> {
        let dims = solver.dims();
        if dims.joints != NJ
            || dims.contacts != cfg.contacts.len()
            || dims.wrench_dim != 3
            || dims.base_dofs != 3
            || dims.steps == 0
        {
            return Err(ConfigError::Invalid(format!(
                "solver sizes {dims:?} do not match {NJ} joints, {} planar contacts",
                cfg.contacts.len()
            )));
        }
        if !(cfg.horizon_dt.is_finite() && cfg.horizon_dt > 0.0) {
            return Err(ConfigError::Invalid("horizon_dt must be > 0".into()));
        }
        if !(cfg.jacobian_damping.is_finite() && cfg.jacobian_damping > 0.0) {
            return Err(ConfigError::Invalid("jacobian_damping must be > 0".into()));
        }
        let len = (dims.steps + 1) * NJ;
        let engine = Engine::Predictive(Box::new(Predictive {
            solver,
            dims,
            extrapolation: Extrapolation::new(dims.steps, cfg.horizon_dt),
            plan_tau_d: vec![0.0; len],
            plan_tau_d_dot: vec![0.0; len],
            plan_tau_d_ddot: vec![0.0; len],
            has_plan: false,
            shift: 0,
        }));
        Self::build(model, cfg, engine)
    }

    fn build(
        model: &RobotModel,
        cfg: ControllerConfig,
        engine: Engine<P>,
    ) -> Result<Self, ConfigError> {
        let bad = |s: &str| Err(ConfigError::Invalid(s.to_string()));
        if model.base_kind() != BaseKind::Planar {
            return bad("the controller needs a planar base");
        }
        if model.n_joints() != NJ || cfg.joints.len() != NJ {
            return bad("the model, the config and NJ must have the same number of joints");
        }
        for (i, j) in cfg.joints.iter().enumerate() {
            if model.joint_names()[i] != j.name {
                return Err(ConfigError::Invalid(format!(
                    "joint {i} is `{}` in the config but `{}` in the model",
                    j.name,
                    model.joint_names()[i]
                )));
            }
            if j.params.tau_m_max.is_none() {
                return Err(ConfigError::Invalid(format!(
                    "joint `{}` needs tau_m_max",
                    j.name
                )));
            }
            if !(j.spring_torque_max.is_finite() && j.spring_torque_max > 0.0) {
                return Err(ConfigError::Invalid(format!(
                    "joint `{}`: spring_torque_max must be > 0",
                    j.name
                )));
            }
        }
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return bad("dt must be > 0");
        }
        if cfg
            .reference_bandwidth
            .is_some_and(|w| !(w.is_finite() && w > 0.0))
        {
            return bad("reference_bandwidth must be finite and > 0");
        }
        if cfg.contacts.is_empty() {
            return bad("at least one contact is needed");
        }
        let mut frames = Vec::new();
        let mut contact_joints = Vec::new();
        for c in &cfg.contacts {
            frames.push(model.frame(&c.frame)?);
            if c.joints.len() != 3 {
                return Err(ConfigError::Invalid(format!(
                    "contact `{}` needs 3 joints (planar)",
                    c.name
                )));
            }
            let mut idx = [0; 3];
            for (k, name) in c.joints.iter().enumerate() {
                idx[k] = model.joint_index(name).ok_or_else(|| {
                    ConfigError::Invalid(format!("contact `{}`: unknown joint `{name}`", c.name))
                })?;
            }
            contact_joints.push(idx);
        }
        let params: [JointParams; NJ] = core::array::from_fn(|i| cfg.joints[i].params);
        let joints = JointControllers::new(&params)?;
        let D_eta = core::array::from_fn(|i| joints.joints()[i].D_eta());
        let tau_m_max = core::array::from_fn(|i| params[i].tau_m_max.unwrap_or(0.0));
        let balancer = Balancer::new(cfg.balancer, cfg.contacts.iter().map(|c| c.foot).collect())?;
        let nc = cfg.contacts.len();
        let n_dof = model.n_dof();
        Ok(Self {
            balancer,
            state: RobotState::new(model),
            frames,
            contact_joints,
            joints,
            engine,
            y: vec![0.0; model.n_config()],
            nu: vec![0.0; n_dof],
            jac: JacobianBuffers::new(n_dof),
            kin: (0..nc).map(|_| ContactKinematics::new(NJ)).collect(),
            foot_wrenches: vec![[0.0; 3]; nc],
            modes: vec![ContactMode::Balancing; nc],
            J_u: vec![0.0; 9 * nc],
            J_xl: vec![0.0; 3 * NJ],
            W_T: vec![0.0; 3 + 3 * nc],
            W_C: vec![0.0; 3 * nc],
            tau_d: [0.0; NJ],
            qp_tau_d: [0.0; NJ],
            reference_filter: cfg.reference_bandwidth.map(ReferenceFilter::new),
            tau_m_nominal: [0.0; NJ],
            tau_m_applied: [0.0; NJ],
            D_eta,
            tau_m_max,
            timer: TickTimer::new(cfg.timing_window),
            cfg,
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The robot state of the last tick.
    pub fn robot_state(&self) -> &RobotState {
        &self.state
    }

    /// Contact kinematics (J_C,i split, sole pose and twist) of the last tick.
    pub fn contact_kinematics(&self) -> &[ContactKinematics] {
        &self.kin
    }

    /// W_T of the last tick (eq. 8; instantaneous path: the one distributed).
    pub fn task_wrench(&self) -> &[f64] {
        &self.W_T
    }

    /// W_C of the last instantaneous distribution, sole axes.
    pub fn contact_wrenches(&self) -> &[f64] {
        &self.W_C
    }

    /// The predictive solver, if any.
    pub fn solver(&self) -> Option<&P> {
        match &self.engine {
            Engine::Predictive(p) => Some(&p.solver),
            Engine::Instantaneous(_) => None,
        }
    }

    /// The predictive solver, mutably: its parameters of the last tick can be read (and
    /// checked against the reference formulation) through [`PredictiveSolver::params_mut`].
    pub fn solver_mut(&mut self) -> Option<&mut P> {
        match &mut self.engine {
            Engine::Predictive(p) => Some(&mut p.solver),
            Engine::Instantaneous(_) => None,
        }
    }

    /// Median, maximum and last tick duration over the timing window.
    pub fn timing(&mut self) -> TimingStats {
        self.timer.stats()
    }

    /// One control period: measurement and goals in, motor torques out.
    pub fn tick(
        &mut self,
        meas: &Measurement<NJ>,
        reference: &Reference<'_>,
    ) -> Result<Command<NJ>, TickError<NJ>> {
        let start = Instant::now();
        let result = match self.tick_inner(meas, reference) {
            Ok(cmd) => {
                self.tau_m_nominal = cmd.tau_m;
                Ok(cmd)
            }
            Err(kind) => Err(TickError {
                kind,
                command: self.safe_command(meas),
            }),
        };
        self.tau_m_applied = match &result {
            Ok(c) => c.tau_m,
            Err(e) => e.command.tau_m,
        };
        self.timer.record(start.elapsed().as_secs_f64());
        result
    }

    /// Last nominal tau_m minus motor damping, clipped.
    fn safe_command(&self, meas: &Measurement<NJ>) -> Command<NJ> {
        let mut saturated = false;
        let tau_m = core::array::from_fn(|j| {
            let damping = if meas.theta_dot[j].is_finite() {
                self.D_eta[j] * meas.theta_dot[j]
            } else {
                0.0
            };
            let mut t = self.tau_m_nominal[j] - damping;
            if !t.is_finite() {
                t = self.tau_m_nominal[j];
            }
            let max = self.tau_m_max[j];
            if t.abs() > max {
                saturated = true;
            }
            t.clamp(-max, max)
        });
        Command {
            tau_m,
            tau_d: self.tau_d,
            status: CommandStatus {
                distribution: DistributionStatus::NotRun,
                saturated,
                singular: false,
            },
        }
    }

    /// Reads a measurement into the robot state and the contact kinematics without running
    /// the distribution or the joint controllers: no command, and the controller's history
    /// (filter, warm start, last plan, last torques) is untouched. For reading the CoM and
    /// the sole poses before the first tick, e.g. to start the goals where the robot stands.
    pub fn observe(&mut self, meas: &Measurement<NJ>) -> Result<(), TickErrorKind> {
        self.read_measurement(meas)
    }

    fn read_measurement(&mut self, meas: &Measurement<NJ>) -> Result<(), TickErrorKind> {
        check_measurement(meas)?;
        self.y[..3].copy_from_slice(&meas.base_pose);
        self.y[3..].copy_from_slice(&meas.q);
        self.nu[..3].copy_from_slice(&meas.base_velocity);
        self.nu[3..].copy_from_slice(&meas.q_dot);
        self.state.update(&self.y, &self.nu)?;
        Balancer::base_joint_jacobian(&self.state, &mut self.jac, &mut self.J_xl)?;
        for i in 0..self.frames.len() {
            Balancer::contact_kinematics(
                &self.state,
                self.frames[i],
                &self.contact_joints[i],
                &self.J_xl,
                &mut self.jac,
                &mut self.kin[i],
            )?;
        }
        Ok(())
    }

    fn tick_inner(
        &mut self,
        meas: &Measurement<NJ>,
        reference: &Reference<'_>,
    ) -> Result<Command<NJ>, TickErrorKind> {
        check_reference(reference, self.cfg.contacts.len())?;
        self.read_measurement(meas)?;
        let mut singular = false;
        for i in 0..self.frames.len() {
            let foot = &reference.feet[i];
            self.modes[i] = foot.mode;
            self.foot_wrenches[i] = self.balancer.foot_wrench(i, &self.kin[i], &foot.goal);
            self.J_u[9 * i..9 * i + 9].copy_from_slice(&self.kin[i].J_u);
            if foot.mode == ContactMode::Balancing
                && det3(&self.kin[i].J_l_hip).abs() < SINGULAR_DET
            {
                singular = true;
            }
        }
        let task = self.balancer.com_task(&self.state, &reference.balance)?;
        self.balancer
            .task_wrench(&task, &self.foot_wrenches, &self.modes, &mut self.W_T)?;

        let mut torque = [TorqueReference::default(); NJ];
        let distribution = match &mut self.engine {
            Engine::Instantaneous(dist) => match dist.solve(&self.J_u, &self.W_T, &self.modes) {
                Ok(w) => {
                    self.W_C.copy_from_slice(w);
                    let mut tau_d = [0.0; NJ];
                    for (kin, W) in self.kin.iter().zip(self.W_C.chunks_exact(3)) {
                        for j in 0..NJ {
                            tau_d[j] -= (0..3).map(|a| kin.J_q[a * NJ + j] * W[a]).sum::<f64>();
                        }
                    }
                    if tau_d.iter().any(|t| !t.is_finite()) {
                        return Err(TickErrorKind::NonFiniteOutput);
                    }
                    self.qp_tau_d = tau_d;
                    DistributionStatus::Solved {
                        iterations: dist.iterations(),
                    }
                }
                Err(DistributionError::NotSolved(status))
                    if !matches!(status, Status::InvalidInput(_)) =>
                {
                    DistributionStatus::Fallback {
                        failure: Failure::Qp(status),
                        stage: 0,
                    }
                }
                Err(e) => return Err(e.into()),
            },
            Engine::Predictive(p) => {
                let inputs = PredictiveInputs {
                    meas,
                    task: &task,
                    reference,
                    gains: &self.cfg.balancer,
                    kin: &self.kin,
                    J_xl: &self.J_xl,
                    contact_joints: &self.contact_joints,
                    foot_wrenches: &self.foot_wrenches,
                    modes: &self.modes,
                    tau_prev: &self.tau_m_applied,
                    tau_d_last: &self.tau_d,
                    damping: self.cfg.jacobian_damping,
                };
                p.run(&inputs, &self.cfg.joints, self.cfg.dt, &mut torque)?
            }
        };
        if matches!(self.engine, Engine::Instantaneous(_)) {
            self.instantaneous_reference(&mut torque);
        }

        let joint_meas: [JointMeasurement; NJ] = core::array::from_fn(|j| JointMeasurement {
            theta: meas.theta[j],
            theta_dot: meas.theta_dot[j],
            q: meas.q[j],
            q_dot: meas.q_dot[j],
        });
        let out = self.joints.update(self.cfg.dt, &joint_meas, &torque)?;
        let tau_m: [f64; NJ] = core::array::from_fn(|j| out[j].tau_m);
        if tau_m.iter().any(|t| !t.is_finite()) {
            return Err(TickErrorKind::Joint(JointError {
                joint: 0,
                error: JointControlError::NonFiniteOutput,
            }));
        }
        self.tau_d = core::array::from_fn(|j| torque[j].tau_d);
        Ok(Command {
            tau_m,
            tau_d: self.tau_d,
            status: CommandStatus {
                distribution,
                saturated: out.iter().any(|o| o.saturated),
                singular,
            },
        })
    }

    /// The QP's last tau_d as the joint controllers' reference, through the filter if
    /// one is configured.
    fn instantaneous_reference(&mut self, torque: &mut [TorqueReference; NJ]) {
        match &mut self.reference_filter {
            Some(f) => *torque = f.update(self.cfg.dt, &self.qp_tau_d),
            None => {
                for j in 0..NJ {
                    torque[j] = TorqueReference {
                        tau_d: self.qp_tau_d[j],
                        ..TorqueReference::default()
                    };
                }
            }
        }
    }
}

fn check_measurement<const NJ: usize>(m: &Measurement<NJ>) -> Result<(), TickErrorKind> {
    let fields: [(&'static str, &[f64]); 6] = [
        ("base_pose", &m.base_pose),
        ("base_velocity", &m.base_velocity),
        ("q", &m.q),
        ("q_dot", &m.q_dot),
        ("theta", &m.theta),
        ("theta_dot", &m.theta_dot),
    ];
    for (field, v) in fields {
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(TickErrorKind::NonFiniteMeasurement { field, index });
        }
    }
    Ok(())
}

fn check_reference(r: &Reference<'_>, nc: usize) -> Result<(), TickErrorKind> {
    if r.feet.len() != nc {
        return Err(TickErrorKind::InvalidReference(
            "one foot reference per contact",
        ));
    }
    let b = &r.balance;
    let finite = b
        .com
        .iter()
        .chain(&b.com_vel)
        .chain(&b.com_acc)
        .chain([&b.pitch, &b.pitch_rate, &b.pitch_acc])
        .chain(
            r.feet
                .iter()
                .flat_map(|f| f.goal.pose.iter().chain(&f.goal.twist)),
        )
        .all(|v| v.is_finite());
    if !finite {
        return Err(TickErrorKind::InvalidReference("non-finite goal"));
    }
    Ok(())
}

fn det3(m: &[f64; 9]) -> f64 {
    m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6])
        + m[2] * (m[3] * m[7] - m[4] * m[6])
}

/// What the predictive path reads from the tick.
struct PredictiveInputs<'a, const NJ: usize> {
    meas: &'a Measurement<NJ>,
    task: &'a ComTask,
    reference: &'a Reference<'a>,
    gains: &'a BalancerGains,
    kin: &'a [ContactKinematics],
    J_xl: &'a [f64],
    contact_joints: &'a [[usize; 3]],
    foot_wrenches: &'a [[f64; 3]],
    modes: &'a [ContactMode],
    tau_prev: &'a [f64; NJ],
    /// tau_d of the last successful tick (held while no plan exists).
    tau_d_last: &'a [f64; NJ],
    damping: f64,
}

impl<P: PredictiveSolver> Predictive<P> {
    /// Extrapolates, fills the parameters, solves and writes the stage-0 torque reference
    /// (or the fallback) into `torque`.
    fn run<const NJ: usize>(
        &mut self,
        inp: &PredictiveInputs<'_, NJ>,
        joints: &[JointConfig],
        tick_dt: f64,
        torque: &mut [TorqueReference; NJ],
    ) -> Result<DistributionStatus, TickErrorKind> {
        let d = self.dims;
        let (N, nc) = (d.steps, d.contacts);
        if let Some(s) = inp.reference.schedule
            && s.len() != N * nc
        {
            return Err(TickErrorKind::InvalidReference(
                "schedule needs steps x contacts modes",
            ));
        }
        let task = inp.task;
        self.extrapolation
            .run(&task.e, &task.e_dot, &task.Lambda, inp.gains, &[0.0; 3]);
        let standing =
            StandingMotion::<NJ>::new(inp.kin, inp.modes, inp.contact_joints, inp.damping)
                .ok_or(TickErrorKind::NonFiniteOutput)?;
        fill_params(
            &mut self.solver.params_mut(),
            inp,
            &self.extrapolation,
            &standing,
            d,
        )?;
        let report = self.solver.solve();
        let n = NJ;
        let good = report.status == MpcStatus::Solved && {
            let (a, b, c) = self.solver.torque_reference();
            a.len() == (N + 1) * n
                && b.len() == (N + 1) * n
                && c.len() == (N + 1) * n
                && a.iter().chain(b).chain(c).all(|v| v.is_finite())
        };
        if good {
            let (a, b, c) = self.solver.torque_reference();
            self.plan_tau_d.copy_from_slice(a);
            self.plan_tau_d_dot.copy_from_slice(b);
            self.plan_tau_d_ddot.copy_from_slice(c);
            self.has_plan = true;
            self.shift = 0;
            for j in 0..n {
                torque[j] = TorqueReference {
                    tau_d: a[j],
                    tau_d_dot: b[j],
                    tau_d_ddot: c[j],
                };
            }
            return Ok(DistributionStatus::Solved {
                iterations: report.iterations,
            });
        }
        self.solver.reset_warm_start();
        let failure = Failure::Mpc(if report.status == MpcStatus::Solved {
            MpcStatus::NumericalError
        } else {
            report.status
        });
        if !self.has_plan {
            for j in 0..n {
                let max = joints[j].spring_torque_max;
                torque[j].tau_d = inp.tau_d_last[j].clamp(-max, max);
            }
            return Ok(DistributionStatus::Fallback { failure, stage: 0 });
        }
        // Time since the plan, in stages (bounded: the count stops at the plan's end).
        let h = self.extrapolation.dt();
        let horizon_ticks = libm::ceil(N as f64 * h / tick_dt) as usize;
        self.shift = (self.shift + 1).min(horizon_ticks.max(1));
        let tau = (self.shift as f64 * tick_dt / h).min(N as f64);
        let s = (libm::floor(tau) as usize).min(N);
        let (s1, frac) = if s < N {
            (s + 1, tau - s as f64)
        } else {
            (N, 0.0)
        };
        let lerp = |v: &[f64], j: usize| v[s * n + j] + frac * (v[s1 * n + j] - v[s * n + j]);
        for j in 0..n {
            let max = joints[j].spring_torque_max;
            torque[j] = TorqueReference {
                tau_d: lerp(&self.plan_tau_d, j).clamp(-max, max),
                tau_d_dot: lerp(&self.plan_tau_d_dot, j),
                tau_d_ddot: lerp(&self.plan_tau_d_ddot, j),
            };
        }
        Ok(DistributionStatus::Fallback { failure, stage: s })
    }
}

/// The parameter layout of `docs/formulation.md` from the extrapolation (Sec. VI.C):
///
/// * CoM coordinates x = (x_c, z_c, pitch): desired motion with constant acceleration plus
///   the predicted error, delta_k = v_d t + a_d t^2 / 2 + e_k - e_0, velocity
///   v_d + a_d t + e_dot_k, and so on.
/// * Joints of contacts balancing now keep their soles still ([`StandingMotion`], J held
///   constant, P constant as in Sec. VII.A); other joints move on with their measured
///   velocity. Stage 0 is the measurement (q, q_dot).
/// * J_C,i,l is the hip-held per-leg Jacobian and J_x,l the coupling: the formulation
///   rebuilds the CoM-coordinate J_q = J_hip - J_u J_x,l of the statics tau = -J_q' W_C.
/// * W_T: base rows from the predicted W_x,d (m g_0 and W_ff held), derivatives from the
///   error ODE; contact rows W_C,i,d held (foot impedances neglected, Sec. VII.A) for
///   contacts in interaction mode at that stage, else 0; their derivatives 0.
fn fill_params<const NJ: usize>(
    p: &mut ParamsMut<'_>,
    inp: &PredictiveInputs<'_, NJ>,
    ex: &Extrapolation,
    standing: &StandingMotion<NJ>,
    d: MpcDims,
) -> Result<(), TickErrorKind> {
    let (N, n, nc) = (d.steps, NJ, d.contacts);
    let td = d.task_dim();
    let lens = [
        (p.theta.len(), n),
        (p.theta_dot.len(), n),
        (p.q.len(), (N + 1) * n),
        (p.q_dot.len(), (N + 1) * n),
        (p.q_ddot.len(), (N + 1) * n),
        (p.q_dddot.len(), (N + 1) * n),
        (p.J_u.len(), nc * 9),
        (p.J_l.len(), nc * 9),
        (p.J_xl.len(), 3 * n),
        (inp.J_xl.len(), 3 * n),
        (p.w_task.len(), N * td),
        (p.w_task_dot.len(), N * td),
        (p.w_task_ddot.len(), N * td),
        (p.modes.len(), N * nc),
        (p.tau_prev.len(), n),
    ];
    if lens.iter().any(|(a, b)| a != b) {
        return Err(TickErrorKind::InvalidReference(
            "the solver's parameter buffers do not match its dims",
        ));
    }
    let m = inp.meas;
    let task = inp.task;
    let b = &inp.reference.balance;
    p.theta.copy_from_slice(&m.theta);
    p.theta_dot.copy_from_slice(&m.theta_dot);
    p.tau_prev.copy_from_slice(inp.tau_prev);
    for i in 0..nc {
        p.J_u[9 * i..9 * i + 9].copy_from_slice(&inp.kin[i].J_u);
        p.J_l[9 * i..9 * i + 9].copy_from_slice(&inp.kin[i].J_l_hip);
    }
    p.J_xl.copy_from_slice(inp.J_xl);
    let a_d = [b.com_acc[0], b.com_acc[1], b.pitch_acc];
    let v_d = [b.com_vel[0], b.com_vel[1], b.pitch_rate];
    for k in 0..=N {
        let t = k as f64 * ex.dt();
        let (e, e0) = (ex.e[k], ex.e[0]);
        let delta: [f64; 3] =
            core::array::from_fn(|a| v_d[a] * t + 0.5 * a_d[a] * t * t + e[a] - e0[a]);
        let vel: [f64; 3] = core::array::from_fn(|a| v_d[a] + a_d[a] * t + ex.e_dot[k][a]);
        let acc: [f64; 3] = core::array::from_fn(|a| a_d[a] + ex.e_ddot[k][a]);
        let jerk = ex.e_dddot[k];
        let row = k * n;
        let drift: [f64; NJ] = core::array::from_fn(|j| m.q_dot[j] * t);
        let (kin, modes) = (inp.kin, inp.modes);
        let dq = standing.joint_motion(kin, modes, &delta, &drift);
        let q_dot = standing.joint_motion(kin, modes, &vel, &m.q_dot);
        let q_ddot = standing.joint_motion(kin, modes, &acc, &[0.0; NJ]);
        let q_dddot = standing.joint_motion(kin, modes, &jerk, &[0.0; NJ]);
        for j in 0..n {
            (p.q[row + j], p.q_dot[row + j]) = if k == 0 {
                (m.q[j], m.q_dot[j])
            } else {
                (m.q[j] + dq[j], q_dot[j])
            };
            p.q_ddot[row + j] = q_ddot[j];
            p.q_dddot[row + j] = q_dddot[j];
        }
        if k == 0 {
            continue;
        }
        let s = k - 1;
        let modes = match inp.reference.schedule {
            Some(sched) => &sched[s * nc..(s + 1) * nc],
            None => inp.modes,
        };
        p.modes[s * nc..(s + 1) * nc].copy_from_slice(modes);
        let g = inp.gains;
        let W_xd = compliance_wrench(g, &ex.e[k], &ex.e_dot[k]);
        let W_xd_dot = compliance_wrench(g, &ex.e_dot[k], &ex.e_ddot[k]);
        let W_xd_ddot = compliance_wrench(g, &ex.e_ddot[k], &ex.e_dddot[k]);
        let (w, wd, wdd) = (
            &mut p.w_task[s * td..(s + 1) * td],
            &mut p.w_task_dot[s * td..(s + 1) * td],
            &mut p.w_task_ddot[s * td..(s + 1) * td],
        );
        w[..3].copy_from_slice(&task.base_wrench(&W_xd));
        wd[..3].copy_from_slice(&task.base_wrench_rate(&W_xd_dot));
        wdd[..3].copy_from_slice(&task.base_wrench_rate(&W_xd_ddot));
        for i in 0..nc {
            let rows = 3 + 3 * i..6 + 3 * i;
            match modes[i] {
                ContactMode::Interaction => w[rows.clone()].copy_from_slice(&inp.foot_wrenches[i]),
                ContactMode::Balancing => w[rows.clone()].fill(0.0),
            }
            wd[rows.clone()].fill(0.0);
            wdd[rows].fill(0.0);
        }
    }
    Ok(())
}
