//! The joint motion that keeps the balancing feet still while the base moves: the link-side
//! prediction of the MPC's parameters (Sec. VI.C).

use crate::balancer::ContactKinematics;
use crate::linalg;
use crate::mpc::ContactMode;

/// For every balancing contact i, J_u,i x_dot + J_q,i q_dot = 0 (CoM coordinates: J_q,i has
/// a column for every joint, since any joint moves the CoM). Solved for the joints of the
/// balancing contacts in the damped least-squares sense of Sec. VI.A; the other joints
/// keep the velocity they are given, and their effect on the standing feet is compensated.
#[derive(Debug, Clone)]
pub struct StandingMotion<const NJ: usize> {
    /// Cholesky factor of sum_i J_s,i' J_s,i + lambda^2 I over the standing joints s
    /// (identity on the others).
    L: [[f64; NJ]; NJ],
    standing: [bool; NJ],
}

impl<const NJ: usize> StandingMotion<NJ> {
    /// None when the damped normal matrix is not positive definite (lambda = 0 at a
    /// singular configuration, or non-finite kinematics).
    pub fn new(
        kin: &[ContactKinematics],
        modes: &[ContactMode],
        contact_joints: &[[usize; 3]],
        lambda: f64,
    ) -> Option<Self> {
        if kin.len() != modes.len() || kin.iter().any(|k| k.J_q.len() != 3 * NJ) {
            return None;
        }
        let mut standing = [false; NJ];
        for (joints, mode) in contact_joints.iter().zip(modes) {
            if *mode == ContactMode::Balancing {
                for &j in joints {
                    *standing.get_mut(j)? = true;
                }
            }
        }
        let mut L = [[0.0; NJ]; NJ];
        for r in 0..NJ {
            for c in 0..NJ {
                if standing[r] && standing[c] {
                    L[r][c] = balancing(kin, modes)
                        .map(|k| {
                            (0..3)
                                .map(|a| k.J_q[a * NJ + r] * k.J_q[a * NJ + c])
                                .sum::<f64>()
                        })
                        .sum();
                }
            }
            L[r][r] += if standing[r] { lambda * lambda } else { 1.0 };
        }
        linalg::cholesky_in_place(&mut L).then_some(Self { L, standing })
    }

    /// Joint velocities (or displacements, or higher derivatives: the map is linear) for a
    /// base motion `x` in CoM coordinates, with `free` for the joints that are not standing.
    pub fn joint_motion(
        &self,
        kin: &[ContactKinematics],
        modes: &[ContactMode],
        x: &[f64; 3],
        free: &[f64; NJ],
    ) -> [f64; NJ] {
        let mut rhs = [0.0; NJ];
        for k in balancing(kin, modes) {
            // Sole velocity from the base and the free joints, which the standing ones cancel.
            let v: [f64; 3] = core::array::from_fn(|a| {
                (0..3).map(|b| k.J_u[a * 3 + b] * x[b]).sum::<f64>()
                    + (0..NJ)
                        .filter(|&j| !self.standing[j])
                        .map(|j| k.J_q[a * NJ + j] * free[j])
                        .sum::<f64>()
            });
            for (j, r) in rhs.iter_mut().enumerate() {
                if self.standing[j] {
                    *r -= (0..3).map(|a| k.J_q[a * NJ + j] * v[a]).sum::<f64>();
                }
            }
        }
        linalg::cholesky_solve(&self.L, &mut rhs);
        core::array::from_fn(|j| if self.standing[j] { rhs[j] } else { free[j] })
    }
}

fn balancing<'a>(
    kin: &'a [ContactKinematics],
    modes: &'a [ContactMode],
) -> impl Iterator<Item = &'a ContactKinematics> {
    kin.iter()
        .zip(modes)
        .filter(|(_, m)| **m == ContactMode::Balancing)
        .map(|(k, _)| k)
}
