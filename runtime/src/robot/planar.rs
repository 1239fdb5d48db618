//! The planar (x-z plane) view of spatial quantities, for robots on a [`super::BaseKind::Planar`]
//! base with wrench_dim 3.
//!
//! Planar twists are (v_x, v_z, omega_y) and planar wrenches (f_x, f_z, m_y), with m_y the
//! moment about +y (right-handed: a positive m_y turns +z toward +x, i.e. pitches a foot's
//! toe down). Selecting the rows (v_x, v_z, omega_y) of a 6 x N_D Jacobian J gives J_p with
//! J_p^T (f_x, f_z, m_y) = J^T (f_x, 0, f_z, 0, m_y, 0). On a planar robot every frame rotates
//! only about y, so this holds for world-aligned and frame-aligned Jacobians alike.

use super::error::RobotError;
use super::state::check_shape;
use nalgebra::{DMatrix, Vector3, Vector6};

/// Rows (v_x, v_z, omega_y) of a (linear, angular) 6-row Jacobian.
pub const PLANAR_ROWS: [usize; 3] = [0, 2, 4];

/// Copies the planar rows of a 6 x n Jacobian into the 3 x n `out`.
pub fn planar_rows(j: &DMatrix<f64>, out: &mut DMatrix<f64>) -> Result<(), RobotError> {
    check_shape("spatial Jacobian", j, 6, j.ncols())?;
    check_shape("planar Jacobian", out, 3, j.ncols())?;
    for (r, &row) in PLANAR_ROWS.iter().enumerate() {
        for c in 0..j.ncols() {
            out[(r, c)] = j[(row, c)];
        }
    }
    Ok(())
}

/// Planar components (v_x, v_z, omega_y) of a (linear, angular) 6-vector.
pub fn planar_of(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[2], v[4])
}

/// The spatial wrench (f_x, 0, f_z, 0, m_y, 0) of a planar wrench (f_x, f_z, m_y).
pub fn spatial_wrench(w: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(w[0], 0.0, w[1], 0.0, w[2], 0.0)
}
