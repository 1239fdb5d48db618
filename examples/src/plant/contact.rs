//! Compliant ground contact at points fixed on the robot (heel and toe of each sole): the
//! force law of [`Ground`] and the per-contact wrench used for logging.

use super::params::Ground;
use nalgebra::Vector3;

/// A set of contact points on one frame, e.g. one sole with its heel and toe.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactGroup {
    /// Name used in logs (the spec's contact name).
    pub name: String,
    /// URDF link (frame) carrying the points.
    pub frame: String,
    /// Point coordinates in the frame (m).
    pub points: Vec<[f64; 3]>,
    /// Coulomb friction coefficient mu.
    pub friction: f64,
    /// Joint that [`super::Plant::set_static_stance`] turns to put the frame level (the
    /// ankle of a sole), or `None`.
    pub level_joint: Option<String>,
}

impl ContactGroup {
    /// A sole with the heel `heel` behind and the toe `toe` ahead of the frame origin along
    /// its x axis.
    pub fn sole(name: &str, frame: &str, heel: f64, toe: f64, friction: f64) -> Self {
        Self {
            name: name.to_string(),
            frame: frame.to_string(),
            points: vec![[-heel, 0.0, 0.0], [toe, 0.0, 0.0]],
            friction,
            level_joint: None,
        }
    }

    /// The same group, levelled by `joint` in the static stance.
    pub fn leveled_by(mut self, joint: &str) -> Self {
        self.level_joint = Some(joint.to_string());
        self
    }
}

/// Ground force on a point at world position `p` moving with `v` (see [`Ground`]).
pub(crate) fn point_force(g: &Ground, mu: f64, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let pen = g.height - p.z;
    if pen <= 0.0 {
        return Vector3::zeros();
    }
    let fade = (pen / g.damping_depth).min(1.0);
    let f_n = (g.stiffness * pen - g.damping * fade * v.z).max(0.0);
    let speed = v.x.hypot(v.y);
    // tanh(s / v_slip) / s, continuous at s = 0.
    let r = speed / g.slip_velocity;
    let gain = if r < 1e-8 {
        1.0 / g.slip_velocity
    } else {
        r.tanh() / speed
    };
    Vector3::new(-mu * f_n * gain * v.x, -mu * f_n * gain * v.y, f_n)
}

/// Elastic energy 1/2 k p^2 stored in the ground at a point at world position `p`.
pub(crate) fn point_energy(g: &Ground, p: &Vector3<f64>) -> f64 {
    let pen = (g.height - p.z).max(0.0);
    0.5 * g.stiffness * pen * pen
}

/// The true ground wrench on one contact group: total force (world axes) and moment about
/// the group's frame origin (world axes), plus every point's force.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactReading {
    /// Contact name.
    pub name: String,
    /// Total force (N), world axes.
    pub force: Vector3<f64>,
    /// Moment (N m) about the frame origin, world axes; on the planar robot `moment.y` is
    /// the m_y of the planar wrench (f_x, f_z, m_y).
    pub moment: Vector3<f64>,
    /// Force of every point (world axes), in the group's point order.
    pub point_forces: Vec<Vector3<f64>>,
}

impl ContactReading {
    /// The planar wrench (f_x, f_z, m_y), the W_C,i layout of a wrench_dim-3 spec.
    pub fn planar_wrench(&self) -> [f64; 3] {
        [self.force.x, self.force.z, self.moment.y]
    }

    /// Normal (vertical) force f_z.
    pub fn normal_force(&self) -> f64 {
        self.force.z
    }
}
