//! The link-side rigid-body model of eq. (2), M(y) y_ddot + C(y, y_dot) y_dot + g(y) =
//! [0; tau] + sum_i J_C,i^T W_C,i, built from a URDF.
//!
//! [`RobotModel`] is the kinematic tree (revolute, continuous, prismatic and fixed joints on a
//! [`BaseKind::Fixed`], [`BaseKind::Planar`] or [`BaseKind::Floating`] base, joints ordered as
//! the caller's list). [`RobotState`] is the preallocated workspace: `update(y, nu)` runs
//! forward kinematics, CRBA and RNEA without allocating, after which frame poses, velocities,
//! Jacobians J_C,i = [J_C,i,u J_C,i,l], the CoM and its Jacobian, M, h and g are read.
//! Spatial algebra follows Featherstone, in world coordinates ([`spatial`]).

mod dynamics;
mod error;
mod model;
pub mod planar;
pub mod spatial;
mod state;

pub use error::RobotError;
pub use model::{BaseKind, FrameId, JointKind, RobotModel};
pub use state::{JacobianFrame, RobotState, Twist};
