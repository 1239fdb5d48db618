//! Initial state in static stance on the compliant ground: a Newton solve of the base rows
//! of eq. (2) at rest, then the motor positions that preload the springs (eq. 5).

use super::{Plant, PlantError};
use mpc_runtime::robot::BaseKind;
use nalgebra::Isometry3;

/// Pitch about world y of a frame of the planar robot, from R_y(phi).
fn frame_pitch(pose: &Isometry3<f64>) -> f64 {
    let r = pose.rotation.to_rotation_matrix();
    r[(0, 2)].atan2(r[(0, 0)])
}

/// The level joint `a` of one contact: its frame pitch is p + c + s (angle - a0).
struct Level {
    a: usize,
    a0: f64,
    c: f64,
    s: f64,
}

impl Level {
    /// Joint angle that levels the frame at base pitch p.
    fn angle(&self, p: f64) -> f64 {
        self.a0 - (p + self.c) / self.s
    }
}

/// Newton iterations and the residual tolerance relative to m g.
const MAX_ITER: usize = 50;
const REL_TOL: f64 = 1e-10;

impl Plant {
    /// Puts the planar robot at rest in static stance with joint angles `q` (except the level
    /// joints, see below) and base x position `base_x`, and returns the motor torque that
    /// holds it (tau_m = tau).
    ///
    /// With the velocities zero, friction vanishes (its Coulomb part is regularized) and the
    /// ground forces are vertical, so the x row of eq. (2) holds trivially. Newton's method
    /// (finite-difference Jacobian) finds the base height z and pitch at which the ground
    /// forces balance the z and pitch rows of g(y); the joint rows then give the spring
    /// torques tau = g_l - sum J_l^T F, and theta = q + K^-1 tau preloads the springs.
    /// Every state derivative is then zero under the returned tau_m. Each contact group with
    /// a [`super::ContactGroup::level_joint`] (the ankles, for a spec's soles) has that joint
    /// set so that its frame is level (feet flat) at the solved base pitch; the others keep
    /// the angle of `q`. Flat soles press every point equally deep, so the solved base pitch
    /// puts the CoM above the centroid of the contact points.
    pub fn set_static_stance(&mut self, q: &[f64], base_x: f64) -> Result<Vec<f64>, PlantError> {
        let (nc, nv, nj) = (self.model.nc, self.model.nv, self.model.nj);
        if self.robot_model().base_kind() != BaseKind::Planar {
            return Err(PlantError::Stance("needs a planar base".into()));
        }
        let Some(ground) = self.model.opts.ground else {
            return Err(PlantError::Stance("needs the ground".into()));
        };
        if q.len() != nj {
            return Err(PlantError::Dimension {
                what: "q",
                expected: nj,
                got: q.len(),
            });
        }
        if let Some(a) = self.model.actuators.iter().find(|a| a.K <= 0.0) {
            return Err(PlantError::Stance(format!(
                "joint `{}` has no spring (K = 0)",
                a.name
            )));
        }
        let n_points: usize = self.model.groups.iter().map(|g| g.points.len()).sum();
        if n_points == 0 {
            return Err(PlantError::Stance("no contact points".into()));
        }
        let mut y = vec![0.0; nc];
        y[0] = base_x;
        y[3..].copy_from_slice(q);
        let zeros = vec![0.0; nv];
        self.set_state(&y, &zeros, q, &zeros[..nj])?;
        let mg = self.robot_model().total_mass() * self.robot_model().gravity().norm();
        // Levelling: on the planar robot a frame's pitch is affine in the base pitch p and in
        // its level joint a: pitch = p + c + s (a - a_0) with s = +-1.
        let mut level = Vec::new();
        for (k, joint) in self.model.level_joints.iter().enumerate() {
            let Some(a) = *joint else { continue };
            let frame = self.model.group_frames[k];
            self.ws.robot.update(&y, &zeros)?;
            let c = frame_pitch(&self.ws.robot.frame_pose(frame)?);
            let mut yp = y.clone();
            yp[3 + a] += 1e-6;
            self.ws.robot.update(&yp, &zeros)?;
            let s = (frame_pitch(&self.ws.robot.frame_pose(frame)?) - c) / 1e-6;
            if (s.abs() - 1.0).abs() > 1e-3 {
                return Err(PlantError::Stance(format!(
                    "level joint of contact `{}` does not pitch its frame",
                    self.model.groups[k].name
                )));
            }
            level.push(Level { a, a0: q[a], c, s });
        }
        for l in &level {
            y[3 + l.a] = l.angle(0.0);
        }
        // Start with the lowest point sunk by the mean static penetration.
        self.ws.robot.update(&y, &zeros)?;
        let mut lowest = f64::INFINITY;
        for (k, g) in self.model.groups.iter().enumerate() {
            for p in &g.points {
                let pos = self
                    .ws
                    .robot
                    .point_position(self.model.group_frames[k], &(*p).into())?;
                lowest = lowest.min(pos.z);
            }
        }
        let pen0 = mg / (n_points as f64 * ground.stiffness);
        let mut u = [ground.height - pen0 - lowest, 0.0];
        let mut r = self.stance_residual(&mut y, &level, u)?;
        let mut converged = false;
        for _ in 0..MAX_ITER {
            if r[0].abs().max(r[1].abs()) <= REL_TOL * mg {
                converged = true;
                break;
            }
            let steps = [1e-7, 1e-7];
            let mut jac = [[0.0; 2]; 2];
            for c in 0..2 {
                let mut up = u;
                up[c] += steps[c];
                let rp = self.stance_residual(&mut y, &level, up)?;
                jac[0][c] = (rp[0] - r[0]) / steps[c];
                jac[1][c] = (rp[1] - r[1]) / steps[c];
            }
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            if !(det.is_finite() && det != 0.0) {
                return Err(PlantError::Stance(
                    "singular Jacobian (no ground contact?)".into(),
                ));
            }
            let dz = -(jac[1][1] * r[0] - jac[0][1] * r[1]) / det;
            let dp = -(-jac[1][0] * r[0] + jac[0][0] * r[1]) / det;
            u[0] += dz.clamp(-pen0, pen0);
            u[1] += dp.clamp(-0.05, 0.05);
            r = self.stance_residual(&mut y, &level, u)?;
        }
        if !converged {
            return Err(PlantError::Stance(format!(
                "no equilibrium after {MAX_ITER} Newton steps (residual {:e} N)",
                r[0].abs().max(r[1].abs())
            )));
        }
        // Joint rows: tau = g_l - (sum J^T F)_l, at theta = q (zero spring torque).
        let g = self.ws.robot.gravity_forces();
        let mut theta = y[3..].to_vec();
        let mut tau_m = vec![0.0; nj];
        for (i, a) in self.model.actuators.iter().enumerate() {
            let tau = g[3 + i] - self.ws.f_gen[3 + i];
            tau_m[i] = tau;
            theta[i] += tau / a.K;
        }
        self.set_state(&y, &zeros, &theta, &zeros[..nj])?;
        Ok(tau_m)
    }

    /// (z, pitch) rows of sum J^T F - g at rest for base height u[0] and pitch u[1], with
    /// the springs unloaded (theta = q); leaves the workspace evaluated there.
    fn stance_residual(
        &mut self,
        y: &mut [f64],
        level: &[Level],
        u: [f64; 2],
    ) -> Result<[f64; 2], PlantError> {
        y[1] = u[0];
        y[2] = u[1];
        for l in level {
            y[3 + l.a] = l.angle(u[1]);
        }
        let (nc, nv, nj) = (self.model.nc, self.model.nv, self.model.nj);
        let mut x = std::mem::take(&mut self.x);
        x[..nc].copy_from_slice(y);
        x[nc..].fill(0.0);
        x[nc + nv..nc + nv + nj].copy_from_slice(&y[3..]);
        let r = self.ws.forces(&self.model, &[], &x);
        self.x = x;
        r?;
        let g = self.ws.robot.gravity_forces();
        Ok([self.ws.f_gen[1] - g[1], self.ws.f_gen[2] - g[2]])
    }
}
