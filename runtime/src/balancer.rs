//! The multi-contact balancer of Sec. III for a planar robot: CoM and hip (pelvis pitch)
//! compliance with feed-forward (eq. 10), foot compliances of interaction-mode contacts, and
//! the task wrench W_T (eq. 8) in the contract of docs/formulation.md.
//!
//! # Coordinates (**choice**: the CoM coordinates of eq. 39)
//!
//! The base coordinates of W_T and of every J_C,i,u are x = (x_c, z_c, pitch): the CoM
//! position and the pelvis pitch, with the joints q kept (eq. 39 with L = [L_b L_q], the CoM
//! Jacobian and the pitch row). In the coordinates (x, q):
//!
//! * the gravity forces are [m g_0; 0]: the potential energy depends on z_c only, so
//!   statics needs no joint gravity term and tau_d = -sum_i J_C,i,l^T W_C,i (eq. 10, the
//!   sign of docs/formulation.md) holds exactly, as the MPC contract assumes;
//! * m g_0 is taken from the robot model as L_b^-T g_b(y), so it is consistent with g(y)
//!   (tested against (0, m g, 0) and a zero joint part g_q - L_q^T L_b^-T g_b);
//! * a contact's Jacobian becomes J_C,i,u = J_b L_b^-1, J_C,i,l = J_q - J_b L_b^-1 L_q, with
//!   J_b, J_q the base and joint columns of the sole frame Jacobian (rows v_x, v_z, omega_y
//!   in sole axes) and, for the planar base, L_b^-1 = [1 0 -r_z; 0 1 r_x; 0 0 1],
//!   r = x_c - p_pelvis.
//!
//! The model's own base coordinates (pelvis origin) would need the joint gravity g_q in
//! tau_d, which the MPC contract (W_C = -X tau_hat) does not have.
//!
//! # Task wrench (eq. 8-10, 41)
//!
//! With the errors e = (x_c - x_c,d, z_c - z_c,d, pitch - pitch_d) and e_dot,
//!
//! ```text
//! W_x,d = K_CoM e + D_CoM e_dot                          (the wrench the contacts resist, eq. 9)
//! W_ff  = Lambda a_d,  Lambda = diag(m, m, I_c)          (PD+ feed-forward of the desired accel.)
//! W_T[base] = m g_0 - W_x,d + W_ff                       (first line of eq. 10)
//! W_T[contact i] = W_C,i,d = K_i d_i + D_i d_i_dot       (interaction mode; 0 when balancing)
//! ```
//!
//! with I_c the robot's rotational inertia about its CoM (from M's base block; Lambda is
//! approximated by this diagonal) and d_i the sole pose error (x, z, pitch, world axes).
//! W_C,i,d is rotated into the sole axes, like the contact wrenches: the wrench the
//! environment would exert on the foot (eq. 9-10), so tau_d = -J_C,i,l^T W_C,i,d drives the
//! foot toward its goal. Whenever the contacts produce W_T, the linear momentum obeys
//! m x_c_ddot = m a_d - W_x,d exactly (the CoM rows are Newton's law).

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
    /// m g_0 in CoM coordinates: L_b^-T g_b(y).
    pub g_x: [f64; 3],
    /// W_ff = Lambda a_d.
    pub W_ff: [f64; 3],
}

impl ComTask {
    /// The base rows of W_T for a compliance wrench `W_xd`: m g_0 - W_xd + W_ff.
    pub fn base_wrench(&self, W_xd: &[f64; 3]) -> [f64; 3] {
        core::array::from_fn(|k| self.g_x[k] - W_xd[k] + self.W_ff[k])
    }

    /// The base rows of a time derivative of W_T: only W_x,d varies (m g_0, W_ff held).
    pub fn base_wrench_rate(&self, W_xd_rate: &[f64; 3]) -> [f64; 3] {
        core::array::from_fn(|k| -W_xd_rate[k])
    }
}

/// L_b^-1 (row-major) of the planar base for the lever arm r = x_c - p_pelvis: base velocity
/// per CoM-coordinate velocity when the joints are still.
pub fn base_from_com(r: [f64; 2]) -> [f64; 9] {
    [1.0, 0.0, -r[1], 0.0, 1.0, r[0], 0.0, 0.0, 1.0]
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
    /// J_C,i,u (3 x 3, row-major): rows (v_x, v_z, omega_y) in sole axes, columns the CoM
    /// coordinates (x_c, z_c, pitch).
    pub J_u: [f64; 9],
    /// J_C,i,l (3 x 3, row-major): the contact's joint columns (in the CoM coordinates) in
    /// its joint order.
    pub J_l: [f64; 9],
    /// The same columns with the hip held still instead of the CoM: the per-leg Jacobian,
    /// which depends on the contact's own joints only (the MPC's J_C,i,l, Sec. VI).
    /// J_l = J_l_hip - J_u J_x,l[:, own joints] ([`Balancer::base_joint_jacobian`]).
    pub J_l_hip: [f64; 9],
    /// All joint columns (3 x n_joints, row-major): tau_d = -J_q^T W_C,i also covers
    /// joints outside the contact's list.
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
            J_l_hip: [0.0; 9],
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
    com: DMatrix<f64>,
}

impl JacobianBuffers {
    pub fn new(n_dof: usize) -> Self {
        Self {
            j6: DMatrix::zeros(6, n_dof),
            j3: DMatrix::zeros(3, n_dof),
            com: DMatrix::zeros(3, n_dof),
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
    /// indices (into q) in its order; `J_xl` is [`Self::base_joint_jacobian`] at `state`.
    pub fn contact_kinematics(
        state: &RobotState,
        frame: FrameId,
        joints: &[usize; 3],
        J_xl: &[f64],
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
        if J_xl.len() != 3 * nj {
            return Err(BalancerError::Length {
                what: "J_xl",
                got: J_xl.len(),
                expected: 3 * nj,
            });
        }
        state.frame_jacobian(frame, JacobianFrame::Local, &mut buf.j6)?;
        planar::planar_rows(&buf.j6, &mut buf.j3)?;
        let (y, c) = (state.y(), state.com());
        let Tb = base_from_com([c.x - y[0], c.z - y[1]]);
        // J_u = J_b L_b^-1; J_q = J_hip - J_u J_x,l (the pitch row of J_x,l is zero).
        for a in 0..3 {
            for b in 0..3 {
                out.J_u[a * 3 + b] = (0..3).map(|k| buf.j3[(a, k)] * Tb[k * 3 + b]).sum();
            }
            for j in 0..nj {
                out.J_q[a * nj + j] = buf.j3[(a, 3 + j)]
                    - out.J_u[a * 3] * J_xl[j]
                    - out.J_u[a * 3 + 1] * J_xl[nj + j];
            }
            for b in 0..3 {
                out.J_l[a * 3 + b] = out.J_q[a * nj + joints[b]];
                out.J_l_hip[a * 3 + b] = buf.j3[(a, 3 + joints[b])];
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

    /// J_x,l (3 x n_joints, row-major): the velocity of the base coordinates (x_c, z_c,
    /// pitch) per joint velocity with the hip held still. The CoM moves, the hip does not
    /// turn, so the pitch row is zero. It is what couples every contact to every joint in
    /// CoM coordinates (J_q = J_hip - J_u J_x,l).
    pub fn base_joint_jacobian(
        state: &RobotState,
        buf: &mut JacobianBuffers,
        out: &mut [f64],
    ) -> Result<(), BalancerError> {
        let model = state.model();
        if model.base_kind() != BaseKind::Planar {
            return Err(BalancerError::NotPlanar);
        }
        let nj = model.n_joints();
        if out.len() != 3 * nj {
            return Err(BalancerError::Length {
                what: "J_xl",
                got: out.len(),
                expected: 3 * nj,
            });
        }
        state.com_jacobian(&mut buf.com)?;
        for j in 0..nj {
            out[j] = buf.com[(0, 3 + j)];
            out[nj + j] = buf.com[(2, 3 + j)];
            out[2 * nj + j] = 0.0;
        }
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
        // m g_0 = L_b^-T g_b.
        let Tb = base_from_com(r);
        let g_x = core::array::from_fn(|k| (0..3).map(|i| Tb[i * 3 + k] * g[i]).sum());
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
            g_x,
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
