//! The plant's equations of motion: link side eq. (2) with ground contact forces, the elastic
//! coupling eq. (5) and the motor side eq. (4), with friction on both sides, as the
//! right-hand side of the first-order ODE integrated by Dop853.
//!
//! State layout: X = [y (n_config); nu (N_D); theta (N_J); theta_dot (N_J)].

use super::contact::{ContactGroup, point_force};
use super::error::PlantError;
use super::params::{JointActuator, PlantOptions};
use mpc_runtime::robot::{FrameId, RobotState};
use nalgebra::{DMatrix, Vector3};
use std::cell::RefCell;

/// A force held constant over a step, acting on a point fixed in a frame (world axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalForce {
    /// Frame carrying the point.
    pub frame: FrameId,
    /// Point coordinates in the frame (m).
    pub offset: Vector3<f64>,
    /// Force (N), world axes.
    pub force: Vector3<f64>,
}

/// Everything of the plant that does not change while it runs.
#[derive(Debug, Clone)]
pub(crate) struct Model {
    /// Configuration entries n_config, velocity entries N_D, base velocities N_B, joints N_J.
    pub nc: usize,
    pub nv: usize,
    pub nb: usize,
    pub nj: usize,
    pub actuators: Vec<JointActuator>,
    pub groups: Vec<ContactGroup>,
    pub group_frames: Vec<FrameId>,
    /// Index in q of every group's level joint.
    pub level_joints: Vec<Option<usize>>,
    pub opts: PlantOptions,
}

impl Model {
    /// Length of the ODE state.
    pub fn n_state(&self) -> usize {
        self.nc + self.nv + 2 * self.nj
    }

    /// (y, nu, theta, theta_dot) views of a state.
    pub fn split<'a>(&self, x: &'a [f64]) -> (&'a [f64], &'a [f64], &'a [f64], &'a [f64]) {
        let (y, r) = x.split_at(self.nc);
        let (nu, r) = r.split_at(self.nv);
        let (th, thd) = r.split_at(self.nj);
        (y, nu, th, thd)
    }
}

/// Preallocated buffers of one right-hand-side evaluation.
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    pub robot: RobotState,
    jac: DMatrix<f64>,
    /// Generalized force on the link side (N_D): [0; tau + joint friction] + sum J^T F.
    pub f_gen: Vec<f64>,
    nu_dot: Vec<f64>,
    y_dot: Vec<f64>,
    /// Spring torque tau of eq. (5).
    pub tau: Vec<f64>,
    /// Ground force of every contact point, per group.
    pub forces: Vec<Vec<Vector3<f64>>>,
    /// First error met inside the integrator (which cannot return one).
    pub error: Option<PlantError>,
}

impl Workspace {
    pub fn new(m: &Model, robot: RobotState) -> Self {
        Self {
            jac: DMatrix::zeros(3, m.nv),
            f_gen: vec![0.0; m.nv],
            nu_dot: vec![0.0; m.nv],
            y_dot: vec![0.0; m.nc],
            tau: vec![0.0; m.nj],
            forces: m
                .groups
                .iter()
                .map(|g| vec![Vector3::zeros(); g.points.len()])
                .collect(),
            robot,
            error: None,
        }
    }

    /// Adds J^T f of a point force to the generalized force.
    fn apply(
        &mut self,
        frame: FrameId,
        offset: &Vector3<f64>,
        f: &Vector3<f64>,
    ) -> Result<(), PlantError> {
        self.robot.point_jacobian(frame, offset, &mut self.jac)?;
        for c in 0..self.f_gen.len() {
            self.f_gen[c] +=
                self.jac[(0, c)] * f.x + self.jac[(1, c)] * f.y + self.jac[(2, c)] * f.z;
        }
        Ok(())
    }

    /// Kinematics and all forces at state x: spring torques (eq. 5), contact forces and the
    /// link-side generalized force (right-hand side of eq. 2 without the bias).
    pub fn forces(
        &mut self,
        m: &Model,
        ext: &[ExternalForce],
        x: &[f64],
    ) -> Result<(), PlantError> {
        let (y, nu, th, thd) = m.split(x);
        self.robot.update(y, nu)?;
        let o = &m.opts;
        self.f_gen.fill(0.0);
        for (i, a) in m.actuators.iter().enumerate() {
            let (q, qd) = (y[m.nc - m.nj + i], nu[m.nb + i]);
            self.tau[i] = a.K * (th[i] - q) + a.D * (thd[i] - qd);
            self.f_gen[m.nb + i] = self.tau[i] + o.joint_friction.torque(qd, o.friction_velocity);
        }
        for (k, group) in m.groups.iter().enumerate() {
            let frame = m.group_frames[k];
            for (j, p) in group.points.iter().enumerate() {
                let offset = Vector3::new(p[0], p[1], p[2]);
                let f = match &o.ground {
                    Some(g) => {
                        let pos = self.robot.point_position(frame, &offset)?;
                        let vel = self.robot.point_velocity(frame, &offset)?;
                        point_force(g, group.friction, &pos, &vel)
                    }
                    None => Vector3::zeros(),
                };
                self.forces[k][j] = f;
                if f != Vector3::zeros() {
                    self.apply(frame, &offset, &f)?;
                }
            }
        }
        for e in ext {
            self.apply(e.frame, &e.offset, &e.force)?;
        }
        Ok(())
    }

    /// X_dot = f(X) under the held (already saturated) motor torque tau_m.
    pub fn eval(
        &mut self,
        m: &Model,
        tau_m: &[f64],
        ext: &[ExternalForce],
        x: &[f64],
        dx: &mut [f64],
    ) -> Result<(), PlantError> {
        self.forces(m, ext, x)?;
        let (y, nu, _, thd) = m.split(x);
        self.robot.forward_dynamics(&self.f_gen, &mut self.nu_dot)?;
        self.robot
            .model()
            .configuration_rate(y, nu, &mut self.y_dot)?;
        let o = &m.opts;
        let (dy, r) = dx.split_at_mut(m.nc);
        let (dnu, r) = r.split_at_mut(m.nv);
        let (dth, dthd) = r.split_at_mut(m.nj);
        dy.copy_from_slice(&self.y_dot);
        dnu.copy_from_slice(&self.nu_dot);
        dth.copy_from_slice(thd);
        for (i, a) in m.actuators.iter().enumerate() {
            // Eq. (4) with motor friction.
            let friction = o.motor_friction.torque(thd[i], o.friction_velocity);
            dthd[i] = (tau_m[i] - self.tau[i] + friction) / a.B;
        }
        Ok(())
    }
}

/// The ODE handed to Dop853: the integrator's `System::system` takes `&self`, hence the
/// `RefCell`; an error is parked in the workspace and stops the integration at the next
/// accepted step.
pub(crate) struct Rhs<'a> {
    pub model: &'a Model,
    pub tau_m: &'a [f64],
    pub ext: &'a [ExternalForce],
    pub ws: RefCell<&'a mut Workspace>,
}

impl ode_solvers::System<f64, ode_solvers::DVector<f64>> for Rhs<'_> {
    fn system(&self, _t: f64, x: &ode_solvers::DVector<f64>, dx: &mut ode_solvers::DVector<f64>) {
        let mut ws = self.ws.borrow_mut();
        let r = ws.eval(
            self.model,
            self.tau_m,
            self.ext,
            x.as_slice(),
            dx.as_mut_slice(),
        );
        let r = r.and_then(|()| {
            if dx.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(PlantError::NonFiniteState { time: f64::NAN })
            }
        });
        if let Err(e) = r {
            ws.error.get_or_insert(e);
            dx.fill(0.0);
        }
    }

    fn solout(
        &mut self,
        _t: f64,
        _x: &ode_solvers::DVector<f64>,
        _dx: &ode_solvers::DVector<f64>,
    ) -> bool {
        self.ws.borrow().error.is_some()
    }
}
