//! Proves that the QP kernel builds and solves without std: a fixed-size QP on
//! `ArrayStorage` (no heap), callable from a `#![no_std]` crate.
#![no_std]

use mpc_runtime::qp::{ArrayStorage, QpSolver, Settings, Status};

/// minimize 1/2 (x0^2 + 2 x1^2 + x2^2) - x0 - 4 x1 - x2
/// s.t. x0 + x1 + x2 = 1, x1 <= 0.5 (a row), 0 <= x <= 1.
///
/// By hand: unconstrained x = (1, 2, 1). With x1 = 0.5 (row upper side active) the
/// equality gives x0 + x2 = 0.5, and symmetry in x0, x2 gives x0 = x2 = 0.25. KKT with
/// Hx + f + A'y + z = 0: components 0 and 2 give y_eq = 1 - 0.25 = 0.75; component 1 gives
/// 2 * 0.5 - 4 + 0.75 + y_row = 0, so y_row = 2.25 > 0 (upper side). Objective:
/// 1/2 (0.0625 + 0.5 + 0.0625) - 0.25 - 2 - 0.25 = -2.1875.
pub fn solve_example() -> Example {
    let mut solver = match QpSolver::new(ArrayStorage::<3, 2>::new(), Settings::default()) {
        Ok(s) => s,
        Err(_) => {
            return Example {
                status: Status::NumericalError,
                x: [f64::NAN; 3],
                y: [f64::NAN; 2],
                objective: f64::NAN,
            };
        }
    };
    let d = solver.data_mut();
    d.H.copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0]);
    d.f.copy_from_slice(&[-1.0, -4.0, -1.0]);
    d.lb.fill(0.0);
    d.ub.fill(1.0);
    d.A.copy_from_slice(&[1.0, 1.0, 1.0, 0.0, 1.0, 0.0]);
    d.l.copy_from_slice(&[1.0, f64::NEG_INFINITY]);
    d.u.copy_from_slice(&[1.0, 0.5]);
    let status = solver.solve();
    let (x, y) = (solver.x(), solver.row_duals());
    Example {
        status,
        x: [x[0], x[1], x[2]],
        y: [y[0], y[1]],
        objective: solver.objective(),
    }
}

/// Result of [`solve_example`].
#[derive(Debug, Clone, Copy)]
pub struct Example {
    pub status: Status,
    pub x: [f64; 3],
    /// Row multipliers (equality row, x1 row).
    pub y: [f64; 2],
    pub objective: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_the_hand_derived_optimum() {
        let Example {
            status,
            x,
            y,
            objective: obj,
        } = solve_example();
        assert_eq!(status, Status::Solved);
        for (a, b) in x.iter().zip([0.25, 0.5, 0.25]) {
            assert!((a - b).abs() < 1e-14, "{x:?}");
        }
        assert!((obj + 2.1875).abs() < 1e-14, "{obj}");
        assert!(
            (y[0] - 0.75).abs() < 1e-14 && (y[1] - 2.25).abs() < 1e-14,
            "{y:?}"
        );
    }
}
