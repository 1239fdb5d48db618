//! The torque reference of the instantaneous distribution for ES-pi / VES-pi. Eq. 11 gives
//! tau_d alone, and a step in it cannot be tracked through the springs (Sec. VI); ES-pi
//! (eq. 17) needs tau_d and its first two derivatives. A critically damped second-order
//! filter turns the distribution's tau_d into such a reference, with exact derivatives.

use crate::joint_control::TorqueReference;

/// x'' = omega^2 (u - x) - 2 omega x' per joint, u held over a tick and integrated in
/// closed form (exact for any tick length).
#[derive(Debug, Clone)]
pub struct ReferenceFilter<const NJ: usize> {
    omega: f64,
    x: [f64; NJ],
    v: [f64; NJ],
    started: bool,
}

impl<const NJ: usize> ReferenceFilter<NJ> {
    /// `omega` (rad/s): the filter's bandwidth; finite and > 0 (checked by the controller).
    pub fn new(omega: f64) -> Self {
        Self {
            omega,
            x: [0.0; NJ],
            v: [0.0; NJ],
            started: false,
        }
    }

    /// Advances by `dt` towards `target`; the first call starts at rest on the target.
    pub fn update(&mut self, dt: f64, target: &[f64; NJ]) -> [TorqueReference; NJ] {
        if !self.started {
            self.x = *target;
            self.v = [0.0; NJ];
            self.started = true;
        }
        let w = self.omega;
        let decay = libm::exp(-w * dt);
        core::array::from_fn(|j| {
            // e = x - u = (A + B t) exp(-w t) with A = e_0, B = v_0 + w e_0.
            let (e0, v0) = (self.x[j] - target[j], self.v[j]);
            let B = v0 + w * e0;
            let e = (e0 + B * dt) * decay;
            let v = (B - w * (e0 + B * dt)) * decay;
            self.x[j] = target[j] + e;
            self.v[j] = v;
            TorqueReference {
                tau_d: self.x[j],
                tau_d_dot: v,
                tau_d_ddot: -w * w * e - 2.0 * w * v,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form against a fine explicit integration of the same ODE, and the
    /// reported derivatives against the ODE itself.
    #[test]
    fn matches_the_ode_and_settles_without_overshoot() {
        let (w, dt) = (60.0, 1e-3);
        let mut f = ReferenceFilter::<1>::new(w);
        f.update(dt, &[0.0]);
        let (mut x, mut v) = (0.0f64, 0.0f64);
        let mut max: f64 = 0.0;
        for _ in 0..200 {
            let r = f.update(dt, &[10.0])[0];
            for _ in 0..1000 {
                let a = w * w * (10.0 - x) - 2.0 * w * v;
                v += a * dt / 1000.0;
                x += v * dt / 1000.0;
            }
            assert!((r.tau_d - x).abs() < 1e-3, "{} vs {x}", r.tau_d);
            assert!((r.tau_d_dot - v).abs() < 1e-1, "{} vs {v}", r.tau_d_dot);
            let a = w * w * (10.0 - r.tau_d) - 2.0 * w * r.tau_d_dot;
            assert!((r.tau_d_ddot - a).abs() < 1e-9 * (1.0 + a.abs()));
            max = max.max(r.tau_d);
        }
        assert!(
            max <= 10.0 + 1e-9,
            "critically damped: no overshoot, got {max}"
        );
        assert!((f.update(dt, &[10.0])[0].tau_d - 10.0).abs() < 1e-3);
    }
}
