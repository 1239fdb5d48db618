//! Plant parameters: the elastic actuator of every joint (eq. 4-5, 7), friction, ground
//! contact and integrator settings, with the documented default values (assumptions: the
//! paper states only that viscous and Coulomb friction act on both sides, Sec. VII.B).

use super::error::PlantError;

/// The elastic actuator of one joint, eq. (4)-(5) and (7):
/// B theta_ddot = tau_m - tau, tau = K (theta - q) + D (theta_dot - q_dot), |tau_m| <= tau_m,max.
#[derive(Debug, Clone, PartialEq)]
pub struct JointActuator {
    /// URDF joint name (fixes the order of q, theta and tau_m).
    pub name: String,
    /// Motor inertia B (kg m^2, reflected to the joint).
    pub B: f64,
    /// Spring stiffness K (N m/rad).
    pub K: f64,
    /// Spring damping D (N m s/rad); 0 for a series-elastic joint.
    pub D: f64,
    /// Motor torque limit tau_m,max (N m); the held command is clamped to it.
    pub tau_m_max: f64,
}

/// Viscous plus regularized Coulomb friction torque on one side of a joint:
/// -viscous v - coulomb tanh(v / v_eps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Viscous coefficient (N m s/rad).
    pub viscous: f64,
    /// Coulomb level (N m).
    pub coulomb: f64,
}

impl Friction {
    /// No friction.
    pub const NONE: Friction = Friction {
        viscous: 0.0,
        coulomb: 0.0,
    };

    /// Friction torque at velocity v, Coulomb part regularized over `v_eps`.
    pub fn torque(&self, v: f64, v_eps: f64) -> f64 {
        -self.viscous * v - self.coulomb * (v / v_eps).tanh()
    }
}

/// Compliant ground: the plane z = `height` (world), pressed by the contact points.
///
/// Normal force per point f_n = max(0, k p + d min(1, p / p_d) p_dot) for penetration p > 0:
/// the damping fades in over the depth p_d, so the force is continuous at touch-down, and the
/// clamp keeps it from ever pulling. Tangential force -mu f_n tanh(|v_t| / v_slip) v_t / |v_t|
/// (regularized Coulomb; below the threshold a point creeps at about
/// v_slip atanh(f_t / (mu f_n)) instead of sticking exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Height of the ground plane (m).
    pub height: f64,
    /// Normal stiffness k per point (N/m).
    pub stiffness: f64,
    /// Normal damping d per point (N s/m).
    pub damping: f64,
    /// Depth p_d over which the damping fades in (m).
    pub damping_depth: f64,
    /// Slip velocity v_slip of the regularized Coulomb law (m/s).
    pub slip_velocity: f64,
}

impl Default for Ground {
    /// k = 1e5 N/m per point (the 31 kg C-Runner sinks 0.76 mm on four points),
    /// d = 1500 N s/m per point (0.85 of critical damping for the robot bouncing on four
    /// points: 2 sqrt(4 k m) = 7040 N s/m in total), p_d = 0.2 mm, v_slip = 1 mm/s.
    fn default() -> Self {
        Self {
            height: 0.0,
            stiffness: 1e5,
            damping: 1500.0,
            damping_depth: 2e-4,
            slip_velocity: 1e-3,
        }
    }
}

/// Simulation options; `Default` gives the documented assumptions.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantOptions {
    /// Factor on every link mass and inertia of the URDF: the plant/controller model
    /// mismatch (1 = the controller's model).
    pub mass_scale: f64,
    /// Gravity g_0 in world coordinates (m/s^2).
    pub gravity: [f64; 3],
    /// Link-side joint friction (default 0.1 N m s/rad viscous, 0.3 N m Coulomb).
    pub joint_friction: Friction,
    /// Motor-side friction (default 0.5 N m s/rad viscous, 1 N m Coulomb: 0.25 % of
    /// tau_m,max = 400 N m).
    pub motor_friction: Friction,
    /// Regularization velocity of both Coulomb friction torques (rad/s), default 0.01.
    pub friction_velocity: f64,
    /// The ground, or `None` for a robot in free space.
    pub ground: Option<Ground>,
    /// Relative tolerance of the Dop853 step-size control (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of the Dop853 step-size control (default 1e-8).
    pub atol: f64,
    /// Most integrator steps within one `step` call (default 100 000).
    pub max_steps: u32,
}

impl Default for PlantOptions {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            gravity: [0.0, 0.0, -9.81],
            joint_friction: Friction {
                viscous: 0.1,
                coulomb: 0.3,
            },
            motor_friction: Friction {
                viscous: 0.5,
                coulomb: 1.0,
            },
            friction_velocity: 0.01,
            ground: Some(Ground::default()),
            rtol: 1e-6,
            atol: 1e-8,
            max_steps: 100_000,
        }
    }
}

impl PlantOptions {
    /// The conservative idealization: no friction, no ground, tight tolerances (energy tests).
    pub fn lossless() -> Self {
        Self {
            joint_friction: Friction::NONE,
            motor_friction: Friction::NONE,
            ground: None,
            rtol: 1e-11,
            atol: 1e-12,
            ..Self::default()
        }
    }

    pub(crate) fn validate(&self) -> Result<(), PlantError> {
        let bad = |what: &str, reason: &str| {
            Err(PlantError::InvalidParameter {
                what: what.to_string(),
                reason: reason.to_string(),
            })
        };
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.mass_scale) {
            return bad("mass_scale", "must be finite and > 0");
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return bad("gravity", "must be finite");
        }
        for (name, f) in [
            ("joint_friction", self.joint_friction),
            ("motor_friction", self.motor_friction),
        ] {
            if !nonneg(f.viscous) || !nonneg(f.coulomb) {
                return bad(name, "coefficients must be finite and >= 0");
            }
        }
        if !pos(self.friction_velocity) {
            return bad("friction_velocity", "must be finite and > 0");
        }
        if let Some(g) = &self.ground {
            if !g.height.is_finite() {
                return bad("ground.height", "must be finite");
            }
            if !pos(g.stiffness) || !nonneg(g.damping) {
                return bad("ground", "stiffness must be > 0 and damping >= 0");
            }
            if !pos(g.damping_depth) || !pos(g.slip_velocity) {
                return bad("ground", "damping_depth and slip_velocity must be > 0");
            }
        }
        if !pos(self.rtol) || !pos(self.atol) {
            return bad("rtol/atol", "must be finite and > 0");
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be > 0");
        }
        Ok(())
    }
}

impl JointActuator {
    pub(crate) fn validate(&self) -> Result<(), PlantError> {
        let ok = self.B.is_finite()
            && self.B > 0.0
            && self.K.is_finite()
            && self.K >= 0.0
            && self.D.is_finite()
            && self.D >= 0.0
            && self.tau_m_max.is_finite()
            && self.tau_m_max >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(PlantError::InvalidParameter {
                what: format!("actuator `{}`", self.name),
                reason: "needs B > 0, K >= 0, D >= 0, tau_m_max >= 0, all finite".to_string(),
            })
        }
    }
}
