//! The model evaluated at one (y, nu): forward kinematics of every body, frame poses,
//! velocities and Jacobians, the CoM and its Jacobian. All buffers are allocated once in
//! [`RobotState::new`]; [`RobotState::update`] and the queries allocate nothing.

use super::error::RobotError;
use super::model::{BaseKind, FrameId, JointKind, RobotModel};
use super::spatial::{Force, Motion, SpatialInertia};
use nalgebra::{
    DMatrix, DMatrixView, DVector, Isometry3, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

/// Axes in which a frame velocity or Jacobian is expressed. Both refer to the frame origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// World-aligned axes: linear velocity of the frame origin and angular velocity in world
    /// coordinates (contact wrenches then are world-aligned, moments about the frame origin).
    World,
    /// Axes of the frame itself ('local'): the world-aligned quantities rotated by R^T.
    Local,
}

/// Linear velocity of a frame origin and angular velocity of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity of the frame origin.
    pub linear: Vector3<f64>,
    /// Angular velocity.
    pub angular: Vector3<f64>,
}

impl Twist {
    /// The twist as one 6-vector (linear; angular), the row order of the frame Jacobians.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }
}

/// Preallocated workspace holding the kinematics and dynamics of a [`RobotModel`] at the
/// (y, nu) of the last [`RobotState::update`]. It owns a copy of the model, so the two cannot
/// be mismatched.
#[derive(Debug, Clone)]
pub struct RobotState {
    pub(crate) model: RobotModel,
    pub(crate) y: Vec<f64>,
    pub(crate) nu: Vec<f64>,
    /// Pose of every body frame in the world.
    pub(crate) pose: Vec<Isometry3<f64>>,
    /// Motion subspace (world coordinates) of the joint of every body; zero for body 0.
    pub(crate) s: Vec<Motion>,
    /// Motion subspace of the base coordinates (first N_B entries used).
    pub(crate) base_s: [Motion; 6],
    /// Spatial velocity of every body.
    pub(crate) vel: Vec<Motion>,
    /// Spatial inertia of every body in world coordinates.
    pub(crate) inertia: Vec<SpatialInertia>,
    /// Composite inertia of the subtree rooted at every body.
    pub(crate) composite: Vec<SpatialInertia>,
    pub(crate) acc: Vec<Motion>,
    /// Spatial acceleration of every body for nu_dot = 0 and no gravity (gives J_dot nu).
    pub(crate) acc_bias: Vec<Motion>,
    pub(crate) force: Vec<Force>,
    pub(crate) M: DMatrix<f64>,
    pub(crate) h: DVector<f64>,
    pub(crate) g: DVector<f64>,
    pub(crate) tau: DVector<f64>,
    pub(crate) chol: DMatrix<f64>,
}

impl RobotState {
    /// Allocates the workspace and evaluates the model at the neutral configuration, at rest.
    pub fn new(model: &RobotModel) -> Self {
        let nbodies = model.bodies.len();
        let n = model.n_dof();
        let mut state = Self {
            model: model.clone(),
            y: model.neutral_configuration(),
            nu: vec![0.0; n],
            pose: vec![Isometry3::identity(); nbodies],
            s: vec![Motion::zero(); nbodies],
            base_s: [Motion::zero(); 6],
            vel: vec![Motion::zero(); nbodies],
            inertia: vec![SpatialInertia::default(); nbodies],
            composite: vec![SpatialInertia::default(); nbodies],
            acc: vec![Motion::zero(); nbodies],
            acc_bias: vec![Motion::zero(); nbodies],
            force: vec![Force::default(); nbodies],
            M: DMatrix::zeros(n, n),
            h: DVector::zeros(n),
            g: DVector::zeros(n),
            tau: DVector::zeros(n),
            chol: DMatrix::zeros(n, n),
        };
        state.evaluate();
        state
    }

    /// The model this state evaluates.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Configuration y of the last update.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Velocity nu of the last update.
    pub fn nu(&self) -> &[f64] {
        &self.nu
    }

    /// Evaluates everything at (y, nu): forward kinematics and velocities of every body, the
    /// composite inertias, M(y), h(y, nu) and g(y). Invalid input (wrong length, NaN or
    /// infinity, a floating-base quaternion far from unit norm) returns an error and leaves
    /// the state as it was.
    pub fn update(&mut self, y: &[f64], nu: &[f64]) -> Result<(), RobotError> {
        self.model.check_state(y, nu)?;
        self.y.copy_from_slice(y);
        self.nu.copy_from_slice(nu);
        self.evaluate();
        Ok(())
    }

    fn evaluate(&mut self) {
        self.kinematics();
        self.compute_mass_matrix();
        self.rnea(None, true, true);
        self.h.copy_from(&self.tau);
        // The gravity pass shifted every body acceleration by the same (0, -g_0).
        let g0 = self.model.gravity();
        for (bias, a) in self.acc_bias.iter_mut().zip(&self.acc) {
            *bias = Motion {
                w: a.w,
                v: a.v + g0,
            };
        }
        self.rnea(None, false, true);
        self.g.copy_from(&self.tau);
    }

    fn kinematics(&mut self) {
        let m = &self.model;
        let (nbc, nb) = (m.base_kind().n_config(), m.n_base());
        let base = m.base_pose(&self.y);
        let p = base.translation.vector;
        self.pose[0] = base;
        let rot = |a: Vector3<f64>| Motion {
            w: a,
            v: p.cross(&a),
        };
        let lin = |a: Vector3<f64>| Motion {
            w: Vector3::zeros(),
            v: a,
        };
        match m.base_kind() {
            BaseKind::Fixed => {}
            BaseKind::Planar => {
                self.base_s[0] = lin(Vector3::x());
                self.base_s[1] = lin(Vector3::z());
                self.base_s[2] = rot(Vector3::y());
            }
            BaseKind::Floating => {
                self.base_s[0] = lin(Vector3::x());
                self.base_s[1] = lin(Vector3::y());
                self.base_s[2] = lin(Vector3::z());
                self.base_s[3] = rot(Vector3::x());
                self.base_s[4] = rot(Vector3::y());
                self.base_s[5] = rot(Vector3::z());
            }
        }
        let mut v0 = Motion::zero();
        for c in 0..nb {
            v0 += self.base_s[c] * self.nu[c];
        }
        self.vel[0] = v0;
        for i in 0..m.bodies.len() {
            let body = &m.bodies[i];
            if let Some(j) = &body.joint {
                let q = self.y[nbc + j.index];
                let qd = self.nu[nb + j.index];
                let motion = match j.kind {
                    JointKind::Revolute => Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&Unit::new_unchecked(j.axis), q),
                    ),
                    JointKind::Prismatic => Isometry3::from_parts(
                        Translation3::from(j.axis * q),
                        UnitQuaternion::identity(),
                    ),
                };
                let pose = self.pose[body.parent] * j.placement * motion;
                let a = pose.rotation * j.axis;
                self.s[i] = match j.kind {
                    JointKind::Revolute => Motion {
                        w: a,
                        v: pose.translation.vector.cross(&a),
                    },
                    JointKind::Prismatic => lin(a),
                };
                self.pose[i] = pose;
                self.vel[i] = self.vel[body.parent] + self.s[i] * qd;
            }
            self.inertia[i] = body.inertia.transformed(&self.pose[i]);
            self.composite[i] = self.inertia[i];
        }
        for i in (1..m.bodies.len()).rev() {
            let parent = m.bodies[i].parent;
            let c = self.composite[i];
            self.composite[parent] += c;
        }
    }

    /// Index in nu and motion subspace S of the joint that moves `body`; `None` at the root,
    /// which ends every walk from a body to the root.
    pub(crate) fn joint_column(&self, body: usize) -> Option<(usize, Motion)> {
        let j = self.model.bodies[body].joint.as_ref()?;
        Some((self.model.n_base() + j.index, self.s[body]))
    }

    fn frame_data(&self, id: FrameId) -> Result<(usize, Isometry3<f64>), RobotError> {
        let f = self
            .model
            .frames
            .get(id.0)
            .ok_or(RobotError::InvalidFrameId(id.0))?;
        Ok((f.body, self.pose[f.body] * f.placement))
    }

    /// Pose of a frame in the world (rotation maps frame coordinates to world coordinates).
    pub fn frame_pose(&self, id: FrameId) -> Result<Isometry3<f64>, RobotError> {
        Ok(self.frame_data(id)?.1)
    }

    /// Velocity of a frame: of its origin, and its angular velocity, in world or frame axes.
    pub fn frame_velocity(&self, id: FrameId, axes: JacobianFrame) -> Result<Twist, RobotError> {
        let (b, x) = self.frame_data(id)?;
        let r = x.translation.vector;
        let v = &self.vel[b];
        let t = Twist {
            linear: v.point_velocity(&r),
            angular: v.w,
        };
        Ok(match axes {
            JacobianFrame::World => t,
            JacobianFrame::Local => Twist {
                linear: x.rotation.inverse_transform_vector(&t.linear),
                angular: x.rotation.inverse_transform_vector(&t.angular),
            },
        })
    }

    /// Frame Jacobian J_C,i (eq. 2), 6 x N_D: rows (v_x, v_y, v_z, omega_x, omega_y, omega_z)
    /// of the frame origin in world or frame axes, so that the twist is `J nu` and a wrench
    /// W = (force, moment about the frame origin) maps to generalized forces `J^T W`. The
    /// first N_B columns are J_C,i,u, the rest J_C,i,l (see [`RobotModel::split_columns`]).
    pub fn frame_jacobian(
        &self,
        id: FrameId,
        axes: JacobianFrame,
        out: &mut DMatrix<f64>,
    ) -> Result<(), RobotError> {
        let n = self.model.n_dof();
        check_shape("frame Jacobian", out, 6, n)?;
        let (body, x) = self.frame_data(id)?;
        let r = x.translation.vector;
        out.fill(0.0);
        let mut column = |k: usize, s: &Motion| {
            let (mut lin, mut ang) = (s.point_velocity(&r), s.w);
            if axes == JacobianFrame::Local {
                lin = x.rotation.inverse_transform_vector(&lin);
                ang = x.rotation.inverse_transform_vector(&ang);
            }
            for d in 0..3 {
                out[(d, k)] = lin[d];
                out[(3 + d, k)] = ang[d];
            }
        };
        for c in 0..self.model.n_base() {
            column(c, &self.base_s[c]);
        }
        let mut b = body;
        while let Some((k, s)) = self.joint_column(b) {
            column(k, &s);
            b = self.model.bodies[b].parent;
        }
        Ok(())
    }

    /// World position of a point given by its coordinates `offset` in a frame (e.g. the heel
    /// or toe of a sole).
    pub fn point_position(
        &self,
        id: FrameId,
        offset: &Vector3<f64>,
    ) -> Result<Vector3<f64>, RobotError> {
        let (_, x) = self.frame_data(id)?;
        Ok(x.translation.vector + x.rotation * offset)
    }

    /// World velocity of a point fixed in a frame.
    pub fn point_velocity(
        &self,
        id: FrameId,
        offset: &Vector3<f64>,
    ) -> Result<Vector3<f64>, RobotError> {
        let (b, x) = self.frame_data(id)?;
        Ok(self.vel[b].point_velocity(&(x.translation.vector + x.rotation * offset)))
    }

    /// Linear Jacobian (3 x N_D, world axes) of a point fixed in a frame: its velocity is
    /// `J nu`.
    pub fn point_jacobian(
        &self,
        id: FrameId,
        offset: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) -> Result<(), RobotError> {
        check_shape("point Jacobian", out, 3, self.model.n_dof())?;
        let (body, x) = self.frame_data(id)?;
        let r = x.translation.vector + x.rotation * offset;
        out.fill(0.0);
        let mut column = |k: usize, s: &Motion| {
            let v = s.point_velocity(&r);
            for d in 0..3 {
                out[(d, k)] = v[d];
            }
        };
        for c in 0..self.model.n_base() {
            column(c, &self.base_s[c]);
        }
        let mut b = body;
        while let Some((k, s)) = self.joint_column(b) {
            column(k, &s);
            b = self.model.bodies[b].parent;
        }
        Ok(())
    }

    /// J_dot nu for the world-aligned Jacobian of a point fixed in a frame: the point's
    /// acceleration (`linear`) and the frame's angular acceleration (`angular`) when
    /// nu_dot = 0, so that the full acceleration is `J nu_dot + J_dot nu`.
    pub fn point_acceleration_bias(
        &self,
        id: FrameId,
        offset: &Vector3<f64>,
    ) -> Result<Twist, RobotError> {
        let (b, x) = self.frame_data(id)?;
        let r = x.translation.vector + x.rotation * offset;
        let (a, v) = (&self.acc_bias[b], &self.vel[b]);
        Ok(Twist {
            linear: a.point_velocity(&r) + v.w.cross(&v.point_velocity(&r)),
            angular: a.w,
        })
    }

    /// Total mass m.
    pub fn total_mass(&self) -> f64 {
        self.composite[0].m
    }

    /// CoM position x_c in world coordinates.
    pub fn com(&self) -> Vector3<f64> {
        self.composite[0].com()
    }

    /// CoM velocity in world coordinates.
    pub fn com_velocity(&self) -> Vector3<f64> {
        let mut p = Vector3::zeros();
        for (v, i) in self.vel.iter().zip(&self.inertia) {
            p += v.v * i.m + v.w.cross(&i.h);
        }
        p / self.total_mass()
    }

    /// CoM Jacobian (3 x N_D, world axes): `x_c_dot = J_com nu`.
    pub fn com_jacobian(&self, out: &mut DMatrix<f64>) -> Result<(), RobotError> {
        check_shape("CoM Jacobian", out, 3, self.model.n_dof())?;
        out.fill(0.0);
        let m = self.total_mass();
        let mut column = |k: usize, s: &Motion, sub: &SpatialInertia| {
            let c = (s.v * sub.m + s.w.cross(&sub.h)) / m;
            for d in 0..3 {
                out[(d, k)] = c[d];
            }
        };
        for c in 0..self.model.n_base() {
            column(c, &self.base_s[c], &self.composite[0]);
        }
        for b in 1..self.model.bodies.len() {
            if let Some((k, s)) = self.joint_column(b) {
                column(k, &s, &self.composite[b]);
            }
        }
        Ok(())
    }

    /// Kinetic energy 1/2 nu^T M nu, summed over the bodies.
    pub fn kinetic_energy(&self) -> f64 {
        self.vel
            .iter()
            .zip(&self.inertia)
            .map(|(v, i)| 0.5 * v.dot(&i.apply(v)))
            .sum()
    }

    /// Potential energy -m g_0 . x_c (zero for a CoM at the world origin).
    pub fn potential_energy(&self) -> f64 {
        -self.total_mass() * self.model.gravity().dot(&self.com())
    }
}

impl RobotModel {
    /// Splits a matrix with N_D columns (a Jacobian J_C,i) into the base columns J_C,i,u and
    /// the joint columns J_C,i,l (eq. 10).
    pub fn split_columns<'a>(
        &self,
        j: &'a DMatrix<f64>,
    ) -> Result<(DMatrixView<'a, f64>, DMatrixView<'a, f64>), RobotError> {
        if j.ncols() != self.n_dof() {
            return Err(RobotError::DimensionMismatch {
                what: "Jacobian",
                expected: (j.nrows(), self.n_dof()),
                got: j.shape(),
            });
        }
        Ok((
            j.columns(0, self.n_base()),
            j.columns(self.n_base(), self.n_joints()),
        ))
    }
}

pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), RobotError> {
    if m.shape() == (rows, cols) {
        Ok(())
    } else {
        Err(RobotError::DimensionMismatch {
            what,
            expected: (rows, cols),
            got: m.shape(),
        })
    }
}
