//! VES-pi for visco-elastic joints (eq. 12-16).

use super::{
    ActuatorType, JointControlError, JointMeasurement, JointOutput, JointParams, TorqueReference,
    finish, validate_dt,
};

/// VES-pi. Its state is `delta = theta - eta`, which obeys `D delta' = tau_d - K delta`
/// (eq. 16 for a linear spring and damper), so `eta = theta - delta`.
///
/// Between updates `delta` is propagated exactly for a `tau_d` that is linear between the
/// previous and the current sample (first-order hold): exact for piecewise-linear `tau_d`,
/// second-order accurate otherwise, and stable for any `dt` (it is the exact exponential).
/// Reset (or the first update after construction) starts `delta` on the filter's steady state
/// for the current ramp of `tau_d`: `delta = K^-1 (tau_d - D K^-1 tau_d')`, so
/// `delta' = K^-1 tau_d'` and `eta' = theta' - K^-1 tau_d'` as in ES-pi. Starting at
/// `delta = K^-1 tau_d` instead (`delta' = 0`) would demand a fast feedforward transient
/// `B D^-1 tau_d'` with time constant `D/K` that a sampled controller resolves poorly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesPi {
    params: JointParams,
    D_eta: f64,
    delta: f64,
    tau_d_prev: f64,
    initialized: bool,
}

impl VesPi {
    /// Needs [`ActuatorType::ViscoElastic`] parameters with `D > 0`.
    pub fn new(params: &JointParams) -> Result<Self, JointControlError> {
        params.validate(ActuatorType::ViscoElastic)?;
        Ok(Self::from_valid(params))
    }

    pub(super) fn from_valid(params: &JointParams) -> Self {
        Self {
            params: *params,
            D_eta: params.motor_damping(),
            delta: 0.0,
            tau_d_prev: 0.0,
            initialized: false,
        }
    }

    pub fn params(&self) -> &JointParams {
        &self.params
    }

    pub fn D_eta(&self) -> f64 {
        self.D_eta
    }

    /// `delta = theta - eta`, `None` before the first update or reset.
    pub fn delta(&self) -> Option<f64> {
        self.initialized.then_some(self.delta)
    }

    /// Re-initializes `delta` at the current instant (see the type docs); the next update is
    /// expected `dt` later.
    pub fn reset(
        &mut self,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<(), JointControlError> {
        meas.validate()?;
        reference.validate(false)?;
        let delta = self.initial_delta(reference);
        if !delta.is_finite() {
            return Err(JointControlError::NonFiniteOutput);
        }
        self.delta = delta;
        self.tau_d_prev = reference.tau_d;
        self.initialized = true;
        Ok(())
    }

    fn initial_delta(&self, reference: &TorqueReference) -> f64 {
        let JointParams { K, D, .. } = self.params;
        (reference.tau_d - D / K * reference.tau_d_dot) / K
    }

    /// The continuous-time law at one instant for a given `eta`: returns `tau_m` (eq. 12 with
    /// `D' = 0`, `kappa = K`) and `eta'` from eq. 16, the derivative of the controller state.
    pub fn evaluate(
        &self,
        eta: f64,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<JointOutput, JointControlError> {
        meas.validate()?;
        reference.validate(false)?;
        if !eta.is_finite() {
            return Err(JointControlError::NonFiniteInput { name: "eta" });
        }
        let JointParams {
            B, K, D, damping, ..
        } = self.params;
        // eq. 16: K (theta - eta) + D (theta' - eta') = tau_d
        let eta_dot = meas.theta_dot + (K * (meas.theta - eta) - reference.tau_d) / D;
        let tau_m = reference.tau_d
            - self.D_eta * (eta_dot - damping.reference_velocity(meas.q_dot))
            - B / D * (K * (meas.theta_dot - eta_dot) - reference.tau_d_dot);
        finish(tau_m, eta, eta_dot, self.params.tau_m_max)
    }

    /// One control period of length `dt` (time since the previous update). On error the state
    /// is unchanged.
    pub fn update(
        &mut self,
        dt: f64,
        meas: &JointMeasurement,
        reference: &TorqueReference,
    ) -> Result<JointOutput, JointControlError> {
        validate_dt(dt)?;
        meas.validate()?;
        reference.validate(false)?;
        let JointParams { K, D, .. } = self.params;
        let delta = if self.initialized {
            propagate(self.delta, self.tau_d_prev, reference.tau_d, dt, K, D)
        } else {
            self.initial_delta(reference)
        };
        let out = self.evaluate(meas.theta - delta, meas, reference)?;
        self.delta = delta;
        self.tau_d_prev = reference.tau_d;
        self.initialized = true;
        Ok(out)
    }
}

/// Exact solution of `D delta' = tau_d(t) - K delta` over `dt` for `tau_d` linear from `u0` to
/// `u1`: `delta(dt) = e^z delta0 + dt/D (u0 phi1(z) + (u1 - u0) phi2(z))`, `z = -K dt / D`.
fn propagate(delta0: f64, u0: f64, u1: f64, dt: f64, K: f64, D: f64) -> f64 {
    let z = -K * dt / D;
    libm::exp(z) * delta0 + dt / D * (u0 * phi1(z) + (u1 - u0) * phi2(z))
}

/// `phi1(z) = (e^z - 1) / z`.
fn phi1(z: f64) -> f64 {
    if z == 0.0 { 1.0 } else { libm::expm1(z) / z }
}

/// `phi2(z) = (e^z - 1 - z) / z^2`, by its series near 0 to avoid cancellation.
fn phi2(z: f64) -> f64 {
    if z.abs() < 0.5 {
        let mut term = 0.5;
        let mut sum = 0.5;
        for n in 1..16 {
            term *= z / (n + 2) as f64;
            sum += term;
        }
        sum
    } else {
        (phi1(z) - 1.0) / z
    }
}

#[cfg(test)]
mod tests {
    use super::{phi1, phi2};

    #[test]
    fn phi_functions_match_their_definition_away_from_zero_and_the_limit_at_zero() {
        for &z in &[-40.0, -3.0, -0.6, -0.49, -0.1, -1e-3] {
            let direct1 = (libm::exp(z) - 1.0) / z;
            let direct2 = (libm::exp(z) - 1.0 - z) / (z * z);
            assert!((phi1(z) - direct1).abs() < 1e-12 * direct1.abs().max(1.0));
            let tol = if z.abs() < 0.2 { 1e-9 } else { 1e-13 };
            assert!((phi2(z) - direct2).abs() < tol, "z = {z}");
        }
        assert_eq!(phi1(0.0), 1.0);
        assert_eq!(phi2(0.0), 0.5);
        assert!((phi2(-1e-8) - (0.5 - 1e-8 / 6.0)).abs() < 1e-16);
    }
}
