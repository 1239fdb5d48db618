//! ES-pi and VES-pi joint torque controllers (Sec. IV, eq. 12-20, appendix eq. 37): they
//! realize the link-side torque `tau_d` of the force distribution through series-elastic
//! (`D = 0`) or visco-elastic (`D > 0`) actuators while preserving the elastic structure.
//!
//! # Model and derivation (per joint; B, K, D are diagonal)
//!
//! Actuator (eq. 4-5): `B theta'' = tau_m - tau`, `tau = K (theta - q) + D (theta' - q')`.
//! Both controllers introduce a new motor coordinate `eta` by requiring that the spring (and
//! damper) evaluated at `eta` plus `tau_d` equals the physical joint torque (eq. 16 / 20):
//! `tau_v(theta', theta, q', q) = tau_v(eta', eta, q', q) + tau_d`, i.e.
//! `K (theta - eta) + D (theta' - eta') = tau_d`. The motor torque is chosen so that
//!
//! `B eta'' + tau_v(eta', eta, q', q) = -D_eta eta'`   (eq. 15 / 18),
//!
//! and the link sees `tau = tau_v(eta', eta, q', q) + tau_d` (eq. 14 / 18): the joint torque is
//! `tau_d` plus the torque of a spring (damper) to a damped motor of the original inertia `B`.
//!
//! * ES-pi ([`EsPi`], `D = 0`): `eta = theta - K^-1 tau_d` (eq. 37), so
//!   `eta' = theta' - K^-1 tau_d'` and `B theta'' = B eta'' + B K^-1 tau_d''`. Inserting into
//!   eq. 4 gives `tau_m = B K^-1 tau_d'' + tau_d - D_eta eta'` (eq. 17 / 37).
//! * VES-pi ([`VesPi`], `D > 0`): with `delta = theta - eta` the definition reads
//!   `D delta' = tau_d - K delta`, a stable first-order filter (time constant `D/K`) that is
//!   the controller state. Differentiating `eta' = theta' - delta'` and inserting eq. 4 gives
//!   `tau_m = tau_d - D_eta eta' - B D^-1 (K (theta' - eta') - tau_d')`. This is eq. 12 for
//!   constant `D` (`D' = 0`) and a linear spring (local stiffness `kappa = K`); only `tau_d`
//!   and `tau_d'` are needed.
//!
//! # Motor damping `D_eta`
//!
//! With the link clamped (`q' = 0`) the `eta` subsystem is `B x'' + (D + D_eta) x' + K x = 0`,
//! `x = eta - q`, with natural frequency `sqrt(K / B)`. The paper defers the design of `D_eta`
//! to its ref. 5 (Keppler et al., ES-pi / VES-pi), which damps the decoupled motor-side
//! `B`, `K` subsystem; with diagonal `B`, `K`, `D` that modal design reduces to one damping
//! ratio per joint (the original text was not available to check the exact recipe):
//! `D_eta = max(0, 2 xi sqrt(K B) - D)`. ES-pi gets the ratio `xi` exactly; VES-pi counts the
//! physical damper `D` towards it (if `D` alone exceeds it, `D_eta = 0` and the ratio is
//! `D / (2 sqrt(K B))`). Default `xi` = [`DEFAULT_XI`].
//!
//! # What `D_eta` damps ([`EtaDamping`])
//!
//! Eq. 15 / 18 damp `eta` against the ground ([`EtaDamping::Absolute`], the default). On a
//! moving link `eta` follows `q`, and in steady motion the link feels `tau - tau_d =
//! K (eta - q) = -D_eta q'`: a joint damper of `D_eta` in series with the torque reference.
//! A controller that re-plans from the measured torque every tick (the MPC, whose stage-0
//! `tau_d` is the measured spring torque) absorbs it; one that does not (eq. 11) sees it as a
//! persistent torque error (C-Runner, `xi` 0.7: `D_eta` 39 N m s/rad, 5 N m per joint during
//! the load shift). [`EtaDamping::Relative`] damps the deflection rate instead,
//! `B eta'' + tau_v(eta', eta, q', q) = -D_eta (eta' - q')`, so the torque error
//! `x = eta - q` obeys `B x'' + (D + D_eta) x' + K x = -B q''`: no velocity term, and with the
//! link clamped the same dynamics as `Absolute`. The law only changes by `+ D_eta q'` in
//! `tau_m`. This is our variant, not the paper's; the storage function below is that of
//! `Absolute`.
//!
//! # Storage function
//!
//! `S = 1/2 B eta'^2 + 1/2 K (eta - q)^2` obeys, by eq. 15,
//! `S' = -q' (tau - tau_d) - D_eta eta'^2 - D (eta' - q')^2` with
//! `tau - tau_d = tau_v(eta', eta, q', q)`: the port power is `-q' tau_v`, the power the
//! spring (damper) to `eta` exchanges with the moving link; the rest is dissipation, so the
//! `eta` subsystem is passive with respect to the port `(q', -tau_v)`.
//!
//! # Saturation
//!
//! With [`JointParams::tau_m_max`] set, `tau_m` is clamped to `[-tau_m_max, tau_m_max]` (eq. 7)
//! and [`JointOutput::saturated`] reports it; otherwise the caller saturates. Neither controller
//! integrates `tau_m`, so clamping causes no windup.
//!
//! # Sampling
//!
//! ES-pi is memoryless. VES-pi propagates its state `delta` exactly over each period (see
//! [`VesPi`]). Holding `tau_m` over a period (zero-order hold) delays the realized torque by
//! about `dt / 2`; the closed-loop tests bound the resulting error at 1 kHz.
//!
//! Everything is allocation- and panic-free; non-finite input gives an error, never a NaN torque.

mod es_pi;
mod ves_pi;

pub use es_pi::EsPi;
pub use ves_pi::VesPi;

/// Default damping ratio of the `eta` subsystem.
pub const DEFAULT_XI: f64 = 0.7;

/// What the motor damping `D_eta` acts on (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EtaDamping {
    /// `-D_eta eta'` (eq. 15 / 18 as printed).
    #[default]
    Absolute,
    /// `-D_eta (eta' - q')`: the spring's deflection rate, no drag on a moving link.
    Relative,
}

impl EtaDamping {
    /// The link velocity the damping is taken relative to.
    fn reference_velocity(self, q_dot: f64) -> f64 {
        match self {
            Self::Absolute => 0.0,
            Self::Relative => q_dot,
        }
    }
}

/// Actuator type of a joint (eq. 5): series-elastic `D = 0`, visco-elastic `D > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActuatorType {
    SeriesElastic,
    ViscoElastic,
}

/// Per-joint actuator parameters (eq. 4-5) and controller settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointParams {
    pub actuator: ActuatorType,
    /// Motor inertia [kg m^2].
    pub B: f64,
    /// Spring stiffness [N m / rad].
    pub K: f64,
    /// Spring damping [N m s / rad]; 0 for series-elastic.
    pub D: f64,
    /// Damping ratio of the `eta` subsystem, `>= 0`.
    pub xi: f64,
    /// What `D_eta` damps.
    pub damping: EtaDamping,
    /// Optional motor torque limit (eq. 7), `> 0`.
    pub tau_m_max: Option<f64>,
}

impl JointParams {
    pub fn series_elastic(B: f64, K: f64) -> Self {
        Self {
            actuator: ActuatorType::SeriesElastic,
            B,
            K,
            D: 0.0,
            xi: DEFAULT_XI,
            damping: EtaDamping::Absolute,
            tau_m_max: None,
        }
    }

    pub fn visco_elastic(B: f64, K: f64, D: f64) -> Self {
        Self {
            actuator: ActuatorType::ViscoElastic,
            B,
            K,
            D,
            xi: DEFAULT_XI,
            damping: EtaDamping::Absolute,
            tau_m_max: None,
        }
    }

    pub fn with_xi(self, xi: f64) -> Self {
        Self { xi, ..self }
    }

    pub fn with_damping(self, damping: EtaDamping) -> Self {
        Self { damping, ..self }
    }

    pub fn with_torque_limit(self, tau_m_max: f64) -> Self {
        Self {
            tau_m_max: Some(tau_m_max),
            ..self
        }
    }

    /// `D_eta = max(0, 2 xi sqrt(K B) - D)` (see module docs).
    pub fn motor_damping(&self) -> f64 {
        (2.0 * self.xi * libm::sqrt(self.K * self.B) - self.D).max(0.0)
    }

    fn validate(&self, expected: ActuatorType) -> Result<(), JointControlError> {
        if self.actuator != expected {
            return Err(JointControlError::WrongActuator {
                expected,
                got: self.actuator,
            });
        }
        positive("B", self.B)?;
        positive("K", self.K)?;
        if !self.D.is_finite() {
            return Err(JointControlError::InvalidParameter {
                name: "D",
                value: self.D,
            });
        }
        match self.actuator {
            ActuatorType::SeriesElastic if self.D != 0.0 => {
                return Err(JointControlError::InvalidParameter {
                    name: "D (series-elastic needs D = 0)",
                    value: self.D,
                });
            }
            ActuatorType::ViscoElastic if self.D <= 0.0 => {
                return Err(JointControlError::InvalidParameter {
                    name: "D (visco-elastic needs D > 0)",
                    value: self.D,
                });
            }
            _ => {}
        }
        if !(self.xi.is_finite() && self.xi >= 0.0) {
            return Err(JointControlError::InvalidParameter {
                name: "xi",
                value: self.xi,
            });
        }
        if let Some(limit) = self.tau_m_max {
            positive("tau_m_max", limit)?;
        }
        let D_eta = self.motor_damping();
        if !D_eta.is_finite() {
            return Err(JointControlError::InvalidParameter {
                name: "D_eta",
                value: D_eta,
            });
        }
        Ok(())
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), JointControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(JointControlError::InvalidParameter { name, value })
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), JointControlError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(JointControlError::NonFiniteInput { name })
    }
}

/// Measured motor and link state of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointMeasurement {
    pub theta: f64,
    pub theta_dot: f64,
    pub q: f64,
    pub q_dot: f64,
}

impl JointMeasurement {
    fn validate(&self) -> Result<(), JointControlError> {
        finite("theta", self.theta)?;
        finite("theta_dot", self.theta_dot)?;
        finite("q", self.q)?;
        finite("q_dot", self.q_dot)
    }
}

/// Desired joint torque of the force distribution and its time derivatives.
/// VES-pi ignores `tau_d_ddot`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TorqueReference {
    pub tau_d: f64,
    pub tau_d_dot: f64,
    pub tau_d_ddot: f64,
}

impl TorqueReference {
    fn validate(&self, needs_ddot: bool) -> Result<(), JointControlError> {
        finite("tau_d", self.tau_d)?;
        finite("tau_d_dot", self.tau_d_dot)?;
        if needs_ddot {
            finite("tau_d_ddot", self.tau_d_ddot)?;
        }
        Ok(())
    }
}

/// Motor torque command and the controller's motor coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointOutput {
    /// Motor torque, clamped if a limit is set.
    pub tau_m: f64,
    pub eta: f64,
    pub eta_dot: f64,
    /// Whether the clamp to `tau_m_max` was active.
    pub saturated: bool,
}

fn finish(
    tau_m: f64,
    eta: f64,
    eta_dot: f64,
    limit: Option<f64>,
) -> Result<JointOutput, JointControlError> {
    if !(tau_m.is_finite() && eta.is_finite() && eta_dot.is_finite()) {
        return Err(JointControlError::NonFiniteOutput);
    }
    let (tau_m, saturated) = match limit {
        Some(max) if tau_m.abs() > max => (tau_m.clamp(-max, max), true),
        _ => (tau_m, false),
    };
    Ok(JointOutput {
        tau_m,
        eta,
        eta_dot,
        saturated,
    })
}

fn validate_dt(dt: f64) -> Result<(), JointControlError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(JointControlError::InvalidTimeStep { dt })
    }
}

/// Errors of the joint controllers.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum JointControlError {
    #[error("invalid joint controller parameter {name} = {value}")]
    InvalidParameter { name: &'static str, value: f64 },
    #[error("parameters are for a {got:?} actuator, this controller needs {expected:?}")]
    WrongActuator {
        expected: ActuatorType,
        got: ActuatorType,
    },
    #[error("non-finite input {name}")]
    NonFiniteInput { name: &'static str },
    #[error("time step must be finite and positive, got {dt}")]
    InvalidTimeStep { dt: f64 },
    #[error("the control law produced a non-finite value (inputs too large)")]
    NonFiniteOutput,
}

/// A [`JointControlError`] of joint `joint` of a [`JointControllers`] array.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("joint {joint}: {error}")]
pub struct JointError {
    pub joint: usize,
    pub error: JointControlError,
}

/// ES-pi or VES-pi, selected by [`JointParams::actuator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointController {
    Es(EsPi),
    Ves(VesPi),
}

impl JointController {
    pub fn new(params: &JointParams) -> Result<Self, JointControlError> {
        match params.actuator {
            ActuatorType::SeriesElastic => EsPi::new(params).map(Self::Es),
            ActuatorType::ViscoElastic => VesPi::new(params).map(Self::Ves),
        }
    }

    pub fn params(&self) -> &JointParams {
        match self {
            Self::Es(c) => c.params(),
            Self::Ves(c) => c.params(),
        }
    }

    pub fn D_eta(&self) -> f64 {
        match self {
            Self::Es(c) => c.D_eta(),
            Self::Ves(c) => c.D_eta(),
        }
    }

    /// Re-initializes the controller state consistently with the current reference.
    pub fn reset(
        &mut self,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<(), JointControlError> {
        match self {
            Self::Es(c) => c.reset(meas, reference),
            Self::Ves(c) => c.reset(meas, reference),
        }
    }

    /// One control period: `dt` is the time since the previous update. On error the state is
    /// unchanged.
    pub fn update(
        &mut self,
        dt: f64,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<JointOutput, JointControlError> {
        match self {
            Self::Es(c) => c.update(dt, meas, reference),
            Self::Ves(c) => c.update(dt, meas, reference),
        }
    }
}

/// `N` joint controllers updated together by the controller tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointControllers<const N: usize> {
    joints: [JointController; N],
}

impl<const N: usize> JointControllers<N> {
    pub fn new(params: &[JointParams; N]) -> Result<Self, JointError> {
        for (joint, p) in params.iter().enumerate() {
            JointController::new(p).map_err(|error| JointError { joint, error })?;
        }
        Ok(Self {
            joints: core::array::from_fn(|i| match params[i].actuator {
                ActuatorType::SeriesElastic => JointController::Es(EsPi::from_valid(&params[i])),
                ActuatorType::ViscoElastic => JointController::Ves(VesPi::from_valid(&params[i])),
            }),
        })
    }

    pub fn joints(&self) -> &[JointController; N] {
        &self.joints
    }

    /// Resets all joints; on error no joint is changed.
    pub fn reset(
        &mut self,
        meas: &[JointMeasurement; N],
        reference: &[TorqueReference; N],
    ) -> Result<(), JointError> {
        let mut next = self.joints;
        for (joint, c) in next.iter_mut().enumerate() {
            c.reset(&meas[joint], &reference[joint])
                .map_err(|error| JointError { joint, error })?;
        }
        self.joints = next;
        Ok(())
    }

    /// Updates all joints; on error no joint's state is changed.
    pub fn update(
        &mut self,
        dt: f64,
        meas: &[JointMeasurement; N],
        reference: &[TorqueReference; N],
    ) -> Result<[JointOutput; N], JointError> {
        let mut next = self.joints;
        let mut out = [JointOutput::default(); N];
        for (joint, c) in next.iter_mut().enumerate() {
            out[joint] = c
                .update(dt, &meas[joint], &reference[joint])
                .map_err(|error| JointError { joint, error })?;
        }
        self.joints = next;
        Ok(out)
    }
}
