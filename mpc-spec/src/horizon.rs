//! The horizon estimate of Sec. VI.D (eq. 35): how long unloading a fully loaded spring by
//! motor displacement at the velocity limit takes, t_min = tau_max / (K theta_dot_max).

use crate::{Joint, Spec};

/// Result of the horizon check: the longest t_min over the joints and whether the
/// prediction horizon covers it.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonCheck {
    /// Largest t_min of eq. 35 over the joints, s.
    pub t_min: f64,
    /// The joint it belongs to (the first one on ties; empty for a spec without joints).
    pub joint: String,
    /// Length of the prediction horizon, steps * dt, s.
    pub horizon: f64,
    /// horizon >= t_min (up to rounding of steps * dt): the MPC previews the slowest
    /// spring unloading (Sec. VI.D).
    pub sufficient: bool,
}

/// t_min = tau_max / (K theta_dot_max) of one joint (eq. 35), s.
pub fn t_min(joint: &Joint) -> f64 {
    joint.spring_torque_max / (joint.stiffness * joint.motor_velocity_max)
}

/// The horizon check of eq. 35 for every joint of `spec`; the largest t_min is reported.
pub fn horizon_check(spec: &Spec) -> HorizonCheck {
    let mut worst: Option<(f64, &str)> = None;
    for j in &spec.joints {
        let t = t_min(j);
        if worst.is_none_or(|(w, _)| t > w) {
            worst = Some((t, &j.name));
        }
    }
    let (t_min, joint) = worst.unwrap_or((0.0, ""));
    let horizon = spec.horizon.steps as f64 * spec.horizon.dt;
    HorizonCheck {
        t_min,
        joint: joint.to_string(),
        horizon,
        sufficient: horizon >= t_min * (1.0 - 1e-12),
    }
}
