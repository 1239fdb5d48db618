//! The multi-contact balancer of Sec. III for a planar robot: CoM and hip (pelvis pitch)
//! compliance with feed-forward (eq. 10), foot compliances of interaction-mode contacts, and
//! the task wrench W_T (eq. 8) in the contract of docs/formulation.md.
//!
//! # Coordinates (**choice**)
//!
//! The base rows of W_T are in the robot model's base coordinates: (v_x, v_z, omega_y) of the
//! pelvis origin, world-aligned; their dual is (f_x, f_z, moment about the pelvis origin).
//! In these coordinates the base rows of eq. 2 are the Newton-Euler equations of the whole
//! robot, J_C,i,u comes straight from the sole frame Jacobian, and the gravity compensation
//! is exactly the model's g_b(y). The paper's CoM coordinates (eq. 39) differ only by the
//! wrench transform between the CoM and the pelvis origin, which is applied to the
//! compliance wrench instead: a force F at the CoM and a moment M map to
//! (F_x, F_z, M + r_z F_x - r_x F_z), r = x_c - p_pelvis (the base block of L^T in eq. 39).
//!
//! # Task wrench (eq. 8-10, 41)
//!
//! With the errors e = (x_c - x_c,d, z_c - z_c,d, pitch - pitch_d) and e_dot,
//!
//! ```text
//! W_x,d = K_CoM e + D_CoM e_dot                          (the wrench the contacts resist, eq. 9)
//! W_ff  = Lambda a_d,  Lambda = diag(m, m, I_c)          (PD+ feed-forward of the desired accel.)
//! W_T[base] = g_b(y) + map_r(W_ff - W_x,d)               (first line of eq. 10)
//! W_T[contact i] = W_C,i,d = K_i d_i + D_i d_i_dot       (interaction mode; 0 when balancing)
//! ```
//!
//! with I_c the robot's rotational inertia about its CoM (from M's base block) and d_i the
//! sole pose error (x, z, pitch, world axes). W_C,i,d is rotated into the sole axes, like the
//! contact wrenches: the wrench the environment would exert on the foot (eq. 9-10), so
//! tau_d = -J_C,i,l^T W_C,i,d drives the foot toward its goal. The linear momentum then obeys
//! m x_c_ddot = m a_d - W_x,d exactly whenever the contacts produce W_T; the moment row acts
//! on the angular momentum about the CoM (the hip compliance of ref. [4]).

use crate::mpc::ContactMode;
use crate::robot::{BaseKind, FrameId, JacobianFrame, RobotError, RobotState, planar};
use nalgebra::{DMatrix, Vector3};

/// CoM (x, z) and hip pitch compliance (eq. 9-10); entries (x, z, pitch), >= 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalancerGains {
    /// K_CoM: N/m, N/m, N m/rad.
    pub K_com: [f64; 3],
    /// D_CoM: N s/m, N s/m, N m s/rad.
    pub D_com: [f64; 3],
}

/// Cartesian compliance of a foot in interaction mode; entries (x, z, pitch), world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootGains {
    pub K: [f64; 3],
    pub D: [f64; 3],
}

/// Desired CoM and hip motion (world x-z plane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BalanceReference {
    /// CoM position (x, z), velocity and acceleration.
    pub com: [f64; 2],
    pub com_vel: [f64; 2],
    pub com_acc: [f64; 2],
    /// Pelvis pitch, its rate and acceleration.
    pub pitch: f64,
    pub pitch_rate: f64,
    pub pitch_acc: f64,
}

/// Desired sole pose (x, z, pitch) and twist (v_x, v_z, omega_y), world axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootGoal {
    pub pose: [f64; 3],
    pub twist: [f64; 3],
}

/// The CoM task at the current state: what the balancer and the extrapolation (Sec. VI.C)
/// share.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ComTask {
    /// e and e_dot (x, z, pitch).
    pub e: [f64; 3],
    pub e_dot: [f64; 3],
    /// diag(Lambda) = (m, m, I_c).
    pub Lambda: [f64; 3],
    /// r = x_c - p_pelvis (x, z).
    pub r: [f64; 2],
    /// g_b(y): the base rows of the gravity forces.
    pub g_b: [f64; 3],
    /// W_ff = Lambda a_d.
    pub W_ff: [f64; 3],
}

impl ComTask {
    /// The base rows of W_T for a compliance wrench `W_xd`: g_b + map_r(W_ff - W_xd).
    pub fn base_wrench(&self, W_xd: &[f64; 3]) -> [f64; 3] {
        let F = [self.W_ff[0] - W_xd[0], self.W_ff[1] - W_xd[1]];
        let M = self.W_ff[2] - W_xd[2];
        self.g_b_plus(F, M)
    }

    /// The base rows of a derivative of W_T: only W_x,d varies (g_b, W_ff and r are held).
    pub fn base_wrench_rate(&self, W_xd_rate: &[f64; 3]) -> [f64; 3] {
        let (F, M) = ([-W_xd_rate[0], -W_xd_rate[1]], -W_xd_rate[2]);
        let m = map(self.r, F, M);
        [m[0], m[1], m[2]]
    }

    fn g_b_plus(&self, F: [f64; 2], M: f64) -> [f64; 3] {
        let m = map(self.r, F, M);
        [self.g_b[0] + m[0], self.g_b[1] + m[1], self.g_b[2] + m[2]]
    }
}

/// A force F at the CoM and a moment M as base generalized forces (base block of L^T).
fn map(r: [f64; 2], F: [f64; 2], M: f64) -> [f64; 3] {
    [F[0], F[1], M + r[1] * F[0] - r[0] * F[1]]
}

/// W_x,d = K e + D e_dot (eq. 9).
pub fn compliance_wrench(gains: &BalancerGains, e: &[f64; 3], e_dot: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|k| gains.K_com[k] * e[k] + gains.D_com[k] * e_dot[k])
}

/// Pitch angle of a planar rotation R_y(phi).
pub fn pitch_of(r: &nalgebra::UnitQuaternion<f64>) -> f64 {
    let m = r.to_rotation_matrix();
    m[(0, 2)].atan2(m[(0, 0)])
}

/// Angle difference wrapped to (-pi, pi].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b) % core::f64::consts::TAU;
    if d > core::f64::consts::PI {
        d - core::f64::consts::TAU
    } else if d <= -core::f64::consts::PI {
        d + core::f64::consts::TAU
    } else {
        d
    }
}

/// Kinematics of one planar contact at the current state.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactKinematics {
    /// J_C,i,u (3 x 3, row-major): rows (v_x, v_z, omega_y) in sole axes, base columns.
    pub J_u: [f64; 9],
    /// J_C,i,l (3 x 3, row-major): the contact's joint columns in its joint order.
    pub J_l: [f64; 9],
    /// Rows (v_x, v_z, omega_y) in sole axes for all joint columns (3 x n_joints,
    /// row-major): tau_d = -J_q^T W_C,i also covers joints outside the contact's list.
    pub J_q: Vec<f64>,
    /// Sole pose (x, z, pitch) and twist (v_x, v_z, omega_y), world axes.
    pub pose: [f64; 3],
    pub twist: [f64; 3],
}

impl ContactKinematics {
    pub fn new(n_joints: usize) -> Self {
        Self {
            J_u: [0.0; 9],
            J_l: [0.0; 9],
            J_q: vec![0.0; 3 * n_joints],
            pose: [0.0; 3],
            twist: [0.0; 3],
        }
    }
}

/// Work buffers of [`Balancer::contact_kinematics`], allocated once.
#[derive(Debug, Clone)]
pub struct JacobianBuffers {
    j6: DMatrix<f64>,
    j3: DMatrix<f64>,
}

impl JacobianBuffers {
    pub fn new(n_dof: usize) -> Self {
        Self {
            j6: DMatrix::zeros(6, n_dof),
            j3: DMatrix::zeros(3, n_dof),
        }
    }
}

/// The balancer: gains and the per-contact foot compliances.
#[derive(Debug, Clone, PartialEq)]
pub struct Balancer {
    gains: BalancerGains,
    feet: Vec<FootGains>,
}

/// Invalid balancer settings or a state it cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BalancerError {
    #[error("balancer gains must be finite and >= 0")]
    InvalidGains,
    #[error("the balancer needs a planar base")]
    NotPlanar,
    #[error("{what}: got {got} entries, expected {expected}")]
    Length {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error(transparent)]
    Robot(#[from] RobotError),
}

impl Balancer {
    pub fn new(gains: BalancerGains, feet: Vec<FootGains>) -> Result<Self, BalancerError> {
        let ok = |v: &[f64; 3]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
        if !(ok(&gains.K_com) && ok(&gains.D_com) && feet.iter().all(|f| ok(&f.K) && ok(&f.D))) {
            return Err(BalancerError::InvalidGains);
        }
        Ok(Self { gains, feet })
    }

    pub fn gains(&self) -> &BalancerGains {
        &self.gains
    }

    pub fn feet(&self) -> &[FootGains] {
        &self.feet
    }

    /// J_C,i (split), pose and twist of a sole frame. `joints` are the contact's joint
    /// indices (into q) in its order.
    pub fn contact_kinematics(
        state: &RobotState,
        frame: FrameId,
        joints: &[usize; 3],
        buf: &mut JacobianBuffers,
        out: &mut ContactKinematics,
    ) -> Result<(), BalancerError> {
        let model = state.model();
        if model.base_kind() != BaseKind::Planar {
            return Err(BalancerError::NotPlanar);
        }
        let nj = model.n_joints();
        if out.J_q.len() != 3 * nj {
            return Err(BalancerError::Length {
                what: "J_q",
                got: out.J_q.len(),
                expected: 3 * nj,
            });
        }
        state.frame_jacobian(frame, JacobianFrame::Local, &mut buf.j6)?;
        planar::planar_rows(&buf.j6, &mut buf.j3)?;
        for a in 0..3 {
            for b in 0..3 {
                out.J_u[a * 3 + b] = buf.j3[(a, b)];
                out.J_l[a * 3 + b] = buf.j3[(a, 3 + joints[b])];
            }
            for j in 0..nj {
                out.J_q[a * nj + j] = buf.j3[(a, 3 + j)];
            }
        }
        let pose = state.frame_pose(frame)?;
        out.pose = [
            pose.translation.vector.x,
            pose.translation.vector.z,
            pitch_of(&pose.rotation),
        ];
        let t = state.frame_velocity(frame, JacobianFrame::World)?;
        out.twist = [t.linear.x, t.linear.z, t.angular.y];
        Ok(())
    }

    /// The CoM task (errors, Lambda, lever arm, g_b, feed-forward) at the current state.
    pub fn com_task(
        &self,
        state: &RobotState,
        reference: &BalanceReference,
    ) -> Result<ComTask, BalancerError> {
        if state.model().base_kind() != BaseKind::Planar {
            return Err(BalancerError::NotPlanar);
        }
        let (y, nu) = (state.y(), state.nu());
        let (c, v) = (state.com(), state.com_velocity());
        let m = state.total_mass();
        let r = [c.x - y[0], c.z - y[1]];
        // M's base block about the pelvis origin: M_22 = I_o; I_c = I_o - m |r|^2.
        let I_c = (state.mass_matrix()[(2, 2)] - m * (r[0] * r[0] + r[1] * r[1])).max(0.0);
        let g = state.gravity_forces();
        Ok(ComTask {
            e: [
                c.x - reference.com[0],
                c.z - reference.com[1],
                angle_diff(y[2], reference.pitch),
            ],
            e_dot: [
                v.x - reference.com_vel[0],
                v.z - reference.com_vel[1],
                nu[2] - reference.pitch_rate,
            ],
            Lambda: [m, m, I_c],
            r,
            g_b: [g[0], g[1], g[2]],
            W_ff: [
                m * reference.com_acc[0],
                m * reference.com_acc[1],
                I_c * reference.pitch_acc,
            ],
        })
    }

    /// W_C,i,d of contact `i` (eq. 43), in sole axes.
    pub fn foot_wrench(&self, i: usize, kin: &ContactKinematics, goal: &FootGoal) -> [f64; 3] {
        let Some(g) = self.feet.get(i) else {
            return [0.0; 3];
        };
        let d = [
            kin.pose[0] - goal.pose[0],
            kin.pose[1] - goal.pose[1],
            angle_diff(kin.pose[2], goal.pose[2]),
        ];
        let w: [f64; 3] =
            core::array::from_fn(|k| g.K[k] * d[k] + g.D[k] * (kin.twist[k] - goal.twist[k]));
        // World axes -> sole axes (rotation R_y(pitch)).
        let rot = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), kin.pose[2]);
        let f = rot.inverse_transform_vector(&Vector3::new(w[0], 0.0, w[1]));
        [f.x, f.z, w[2]]
    }

    /// W_T (eq. 8) into `W_T` (3 + 3 n_c): base rows from the CoM task, contact rows
    /// W_C,i,d for interaction-mode contacts and 0 for balancing ones. `foot_wrenches` are
    /// the W_C,i,d of every contact ([`Self::foot_wrench`]).
    pub fn task_wrench(
        &self,
        task: &ComTask,
        foot_wrenches: &[[f64; 3]],
        modes: &[ContactMode],
        W_T: &mut [f64],
    ) -> Result<(), BalancerError> {
        let nc = foot_wrenches.len();
        if modes.len() != nc {
            return Err(BalancerError::Length {
                what: "modes",
                got: modes.len(),
                expected: nc,
            });
        }
        if W_T.len() != 3 + 3 * nc {
            return Err(BalancerError::Length {
                what: "W_T",
                got: W_T.len(),
                expected: 3 + 3 * nc,
            });
        }
        let W_xd = compliance_wrench(&self.gains, &task.e, &task.e_dot);
        W_T[..3].copy_from_slice(&task.base_wrench(&W_xd));
        for (i, (w, mode)) in foot_wrenches.iter().zip(modes).enumerate() {
            let rows = &mut W_T[3 + 3 * i..6 + 3 * i];
            match mode {
                ContactMode::Interaction => rows.copy_from_slice(w),
                ContactMode::Balancing => rows.fill(0.0),
            }
        }
        Ok(())
    }
}
