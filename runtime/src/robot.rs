//! The link-side rigid-body model of eq. (2), M(y) y_ddot + C(y, y_dot) y_dot + g(y) =
//! [0; tau] + sum_i J_C,i^T W_C,i, built from a URDF.
//!
//! [`RobotModel`] is the kinematic tree (revolute, continuous, prismatic and fixed joints on a
//! [`BaseKind::Fixed`], [`BaseKind::Planar`] or [`BaseKind::Floating`] base, joints ordered as
//! the caller's list). [`RobotState`] is the preallocated workspace: `update(y, nu)` runs
//! forward kinematics, CRBA and RNEA without allocating, after which frame poses, velocities,
//! Jacobians J_C,i = [J_C,i,u J_C,i,l], the CoM and its Jacobian, M, h and g are read.
//! Spatial algebra follows Featherstone, in world coordinates ([`spatial`]).
//!
//! ```
//! use mpc_runtime::robot::{BaseKind, JacobianFrame, RobotModel, RobotState, planar};
//! use nalgebra::DMatrix;
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/robots/c_runner.urdf");
//! let joints = ["left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle"];
//! let model = RobotModel::from_urdf_file(path, BaseKind::Planar, &joints)?;
//! let mut state = RobotState::new(&model);
//! let mut y = model.neutral_configuration();
//! y[1] = 0.8; // base height
//! y[3 + 1] = 0.3; // left knee
//! state.update(&y, &vec![0.0; model.n_dof()])?;
//!
//! let sole = model.frame("left_sole")?;
//! let mut j = DMatrix::zeros(6, model.n_dof());
//! state.frame_jacobian(sole, JacobianFrame::World, &mut j)?;
//! let mut j_planar = DMatrix::zeros(3, model.n_dof());
//! planar::planar_rows(&j, &mut j_planar)?;
//! let (j_u, j_l) = model.split_columns(&j_planar)?; // J_C,i,u (3 x 3), J_C,i,l (3 x 6)
//! assert_eq!((j_u.ncols(), j_l.ncols()), (3, 6));
//! // Standing still, the base rows of g carry the weight m g_0.
//! assert!((state.gravity_forces()[1] - model.total_mass() * 9.81).abs() < 1e-9);
//! # Ok::<(), mpc_runtime::robot::RobotError>(())
//! ```

mod dynamics;
mod error;
mod model;
pub mod planar;
pub mod spatial;
mod state;

pub use error::RobotError;
pub use model::{BaseKind, FrameId, JointKind, RobotModel};
pub use state::{JacobianFrame, RobotState, Twist};
