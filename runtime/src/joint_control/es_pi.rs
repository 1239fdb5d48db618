//! ES-pi for series-elastic joints (eq. 17, 37).

use super::{
    ActuatorType, JointControlError, JointMeasurement, JointOutput, JointParams, TorqueReference,
    finish, validate_dt,
};

/// ES-pi: memoryless, `eta = theta - K^-1 tau_d`, `tau_m = B K^-1 tau_d'' + tau_d - D_eta eta'`
/// (`eta' - q'` with [`super::EtaDamping::Relative`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EsPi {
    params: JointParams,
    D_eta: f64,
}

impl EsPi {
    /// Needs [`ActuatorType::SeriesElastic`] parameters with `D = 0`.
    pub fn new(params: &JointParams) -> Result<Self, JointControlError> {
        params.validate(ActuatorType::SeriesElastic)?;
        Ok(Self::from_valid(params))
    }

    pub(super) fn from_valid(params: &JointParams) -> Self {
        Self {
            params: *params,
            D_eta: params.motor_damping(),
        }
    }

    pub fn params(&self) -> &JointParams {
        &self.params
    }

    pub fn D_eta(&self) -> f64 {
        self.D_eta
    }

    /// ES-pi keeps no state; this only checks the inputs.
    pub fn reset(
        &mut self,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<(), JointControlError> {
        meas.validate()?;
        reference.validate(true)
    }

    /// The continuous-time law (eq. 17 with eq. 37) at one instant.
    pub fn evaluate(
        &self,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<JointOutput, JointControlError> {
        meas.validate()?;
        reference.validate(true)?;
        let JointParams { B, K, damping, .. } = self.params;
        let eta = meas.theta - reference.tau_d / K;
        let eta_dot = meas.theta_dot - reference.tau_d_dot / K;
        let damped = eta_dot - damping.reference_velocity(meas.q_dot);
        let tau_m = B / K * reference.tau_d_ddot + reference.tau_d - self.D_eta * damped;
        finish(tau_m, eta, eta_dot, self.params.tau_m_max)
    }

    /// One control period; `dt` is only checked (the law is memoryless).
    pub fn update(
        &mut self,
        dt: f64,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<JointOutput, JointControlError> {
        validate_dt(dt)?;
        self.evaluate(meas, reference)
    }
}
