//! The robot spec: the JSON contract of DESIGN.md, as serde types.
//!
//! Every struct denies unknown fields, so a typo never silently changes a controller.
//! Parsing only checks shapes and types; [`Spec::validate`](crate::Spec::validate) checks
//! the values and reports every problem with its JSON path.

use serde::{Deserialize, Serialize};

/// A robot spec: actuators, horizon, contacts, cost terms and constraints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Identifier of the controller; the generated module is named after it.
    pub name: String,
    /// Free text; specs mark here which values are assumptions.
    #[serde(default)]
    pub description: String,
    /// The prediction horizon of the MPC (Sec. VI.D).
    pub horizon: Horizon,
    /// Number of unactuated base coordinates x (eq. 1): 3 planar (x, z, pitch), 6 spatial.
    pub base_dofs: usize,
    /// Dimension of each contact wrench: 3 planar (fx, fz, my) or 6 spatial.
    pub wrench_dim: usize,
    /// The elastic joints, in the order of the joint vector q.
    pub joints: Vec<Joint>,
    /// The contacts (feet), each with exactly `wrench_dim` joints.
    pub contacts: Vec<Contact>,
    /// Weights of Gamma_T, Gamma_T1, Gamma_T2 and Gamma_R (eq. 26-33).
    pub cost: Cost,
    /// Which constraint kinds are hard and the penalty of the soft ones.
    pub constraints: Constraints,
}

/// Prediction horizon: `steps` intervals of length `dt` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Horizon {
    /// N, the number of prediction intervals (1 ..= 200, see `validate::MAX_STEPS`).
    pub steps: usize,
    /// Length of one interval, s.
    pub dt: f64,
}

/// The actuator type of a joint (eq. 4-5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuator {
    /// Series-elastic: spring only, D = 0; controlled by ES-pi (eq. 17).
    SeriesElastic,
    /// Visco-elastic: spring and damper in parallel, D > 0; controlled by VES-pi (eq. 12).
    ViscoElastic,
}

/// One elastic joint: motor inertia B, stiffness K, damping D and the actuator limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    pub name: String,
    pub actuator: Actuator,
    /// B, kg m^2 (eq. 4).
    pub motor_inertia: f64,
    /// K, N m / rad (eq. 5).
    pub stiffness: f64,
    /// D, N m s / rad (eq. 5); 0 for series-elastic joints.
    pub damping: f64,
    /// tau_m,max, N m (eq. 7).
    pub motor_torque_max: f64,
    /// theta_dot_max, rad / s (eq. 6).
    pub motor_velocity_max: f64,
    /// tau_max, N m: bound on the joint (spring plus damper) torque; also used in eq. 35.
    pub spring_torque_max: f64,
}

/// One contact (a foot sole) and its wrench constraints (eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    pub name: String,
    /// The joints whose torques realize this contact's wrench (J_C,i,l is square, eq. 21).
    pub joints: Vec<String>,
    /// Coulomb friction coefficient mu.
    pub friction: f64,
    /// The sole, as distances from the contact frame origin.
    pub cop: Cop,
    /// Lower bound of the normal force, N (unilaterality).
    pub normal_force_min: f64,
    /// Upper bound of the normal force, N.
    pub normal_force_max: f64,
}

/// Support polygon of a sole, measured from the contact frame origin along its x axis
/// (and, for spatial contacts, its y axis).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cop {
    /// Distance from the origin back to the heel, m (>= 0).
    pub heel: f64,
    /// Distance from the origin forward to the toe, m (>= 0).
    pub toe: f64,
    /// Half width of the sole, m; required when `wrench_dim` is 6, absent when it is 3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub side: Option<f64>,
}

/// The cost terms of Sec. VI.A. Weights are the diagonal of G^T G (quadratic weights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cost {
    /// G of Gamma_T (eq. 11, 28).
    pub task: TaskWeights,
    /// G_1 of Gamma_T1 (eq. 31); absent means zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_rate: Option<TaskWeights>,
    /// G_2 of Gamma_T2 (eq. 32); absent means zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_accel: Option<TaskWeights>,
    /// Gamma_R (eq. 26).
    pub regularization: Regularization,
    /// lambda of the damped inverse of J_C,i,l (Sec. VI.A).
    pub jacobian_damping: f64,
}

/// Task weights: constant weights of the base (CoM and hip orientation) wrench, one per base
/// coordinate, and the weight of a contact's wrench error while it is in interaction mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskWeights {
    /// One weight per base coordinate (length `base_dofs`).
    pub com: Vec<f64>,
    /// Weight of every wrench component of a contact in interaction mode.
    pub interaction: f64,
}

/// Weights of Gamma_R (eq. 26).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regularization {
    /// R_tau_m.
    pub motor_torque: f64,
    /// R_tau_m_dot.
    pub motor_torque_rate: f64,
    /// R_theta_dot.
    pub motor_velocity: f64,
}

/// Whether a constraint kind must hold exactly or may be violated at a price.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hardness {
    Hard,
    Soft,
}

/// The constraint kinds of Sec. VI.B and their hardness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Motor torque bounds (eq. 7). Saturation is physical, so this must be `hard`.
    pub motor_torque: Hardness,
    /// Motor velocity bounds (eq. 6).
    pub motor_velocity: Hardness,
    /// Joint (spring) torque bound |tau| <= tau_max; `soft` when absent.
    #[serde(default = "soft")]
    pub spring_torque: Hardness,
    /// Contact wrench constraints (eq. 3) on contacts in balancing mode.
    pub contact: Hardness,
    /// Penalty rho of a soft row's slack s (free in sign): rho / 2 s^2 (docs/formulation.md).
    pub soft_weight: f64,
}

fn soft() -> Hardness {
    Hardness::Soft
}

impl Spec {
    /// Number of joints N_J.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// Number of contacts N_C.
    pub fn n_contacts(&self) -> usize {
        self.contacts.len()
    }

    /// Length of the task wrench vector W_T (eq. 8): base wrench plus one wrench per contact.
    pub fn task_dim(&self) -> usize {
        self.base_dofs + self.wrench_dim * self.contacts.len()
    }
}
