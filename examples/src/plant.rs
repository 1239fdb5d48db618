//! The simulated planar elastic biped: the plant of the closed-loop scenario (paper Sec. VII.B,
//! "a custom variable step multi-body simulation" with joint and motor friction).
//!
//! - Link side: the runtime's rigid-body model of eq. (2) ([`mpc_runtime::robot`]), built
//!   from the same URDF as the controller; [`PlantOptions::mass_scale`] scales every link
//!   mass and inertia for a plant/controller mismatch.
//! - Every joint has the actuator of eq. (4)-(5): motor inertia B, spring K, damper D; the
//!   motor torque is held (zero-order hold) over each [`Plant::step`] and clamped to
//!   tau_m,max (eq. 7). Viscous and regularized Coulomb friction act on the motor and on the
//!   joint ([`Friction`]).
//! - Compliant ground at the heel and toe of each sole ([`Ground`], [`ContactGroup`]).
//! - Dop853 (crate `ode_solvers`, 8th-order Dormand-Prince, variable step) integrates each
//!   control period with relative/absolute tolerances [`PlantOptions::rtol`] /
//!   [`PlantOptions::atol`] and the step size carried over between periods.
//!
//! Not modelled: joint limits (the URDF's are ignored), collisions other than the contact
//! points with the ground, sensor noise. [`Plant::step`] allocates (inside `ode_solvers`);
//! that is the simulator's side, not the controller's per-tick code.
//!
//! ```
//! use mpc_examples::plant::{C_RUNNER_SOLES, Plant, PlantOptions};
//! let dir = env!("CARGO_MANIFEST_DIR");
//! let urdf = std::fs::read_to_string(format!("{dir}/robots/c_runner.urdf")).unwrap();
//! let spec = mpc_spec::Spec::load(format!("{dir}/../specs/c_runner_sea.json")).unwrap();
//! let mut plant = Plant::new(&urdf, &spec, &C_RUNNER_SOLES, PlantOptions::default())?;
//! let tau_m = plant.set_static_stance(&[-0.3, 0.6, -0.3, -0.3, 0.6, -0.3], 0.0)?;
//! let mut m = plant.new_measurement();
//! for _ in 0..10 {
//!     plant.step(&tau_m, 1e-3)?; // 1 kHz controller, zero-order hold on tau_m
//!     plant.measure_into(&mut m)?; // sensors + true contact wrenches for the log
//! }
//! let weight = plant.robot_model().total_mass() * 9.81;
//! let f_z: f64 = m.contacts.iter().map(|c| c.normal_force()).sum();
//! assert!((f_z - weight).abs() < 1e-6 * weight);
//! # Ok::<(), mpc_examples::plant::PlantError>(())
//! ```

mod contact;
mod dynamics;
mod error;
mod params;
mod stance;

pub use contact::{ContactGroup, ContactReading};
pub use dynamics::ExternalForce;
pub use error::PlantError;
pub use params::{Friction, Ground, JointActuator, PlantOptions};

use contact::point_energy;
use dynamics::{Model, Rhs, Workspace};
use mpc_runtime::robot::{BaseKind, FrameId, RobotModel, RobotState};
use nalgebra::Vector3;
use std::cell::RefCell;

/// Sole frames of `examples/robots/c_runner.urdf`, in the order of the spec's contacts.
pub const C_RUNNER_SOLES: [&str; 2] = ["left_sole", "right_sole"];

/// Sensor readout at one instant, plus the true contact wrenches for logging.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Simulation time (s).
    pub time: f64,
    /// Base configuration x (planar: x, z, pitch).
    pub base: Vec<f64>,
    /// Base velocity (planar: v_x, v_z, omega_y; world-aligned).
    pub base_velocity: Vec<f64>,
    /// Joint positions q.
    pub q: Vec<f64>,
    /// Joint velocities q_dot.
    pub q_dot: Vec<f64>,
    /// Motor positions theta.
    pub theta: Vec<f64>,
    /// Motor velocities theta_dot.
    pub theta_dot: Vec<f64>,
    /// Spring torques tau of eq. (5) (the joint torque sensors).
    pub tau: Vec<f64>,
    /// Motor torque held in the last step, after saturation.
    pub tau_m: Vec<f64>,
    /// True ground wrench per contact group (not available to a real controller).
    pub contacts: Vec<ContactReading>,
}

/// Energy split of the plant (J).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Link kinetic energy 1/2 nu^T M nu.
    pub link_kinetic: f64,
    /// Link potential energy -m g_0 . x_c.
    pub link_potential: f64,
    /// Motor kinetic energy 1/2 theta_dot^T B theta_dot.
    pub motor_kinetic: f64,
    /// Spring energy 1/2 (theta - q)^T K (theta - q).
    pub spring: f64,
    /// Elastic energy stored in the ground, 1/2 k p^2 per point.
    pub ground: f64,
}

impl Energy {
    /// Sum of all terms.
    pub fn total(&self) -> f64 {
        self.link_kinetic + self.link_potential + self.motor_kinetic + self.spring + self.ground
    }
}

/// Integrator work, summed over all steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegratorStats {
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Accepted Dop853 steps.
    pub accepted: u64,
    /// Rejected Dop853 steps.
    pub rejected: u64,
}

/// The simulated elastic robot; see the module documentation.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Model,
    ws: Workspace,
    /// State X = [y; nu; theta; theta_dot].
    x: Vec<f64>,
    time: f64,
    /// Held, saturated motor torque.
    tau_m: Vec<f64>,
    ext: Vec<ExternalForce>,
    /// Step-size guess for the next interval (0: let Dop853 choose).
    h: f64,
    stats: IntegratorStats,
}

/// Multiplies every link mass and inertia tensor of a URDF by `s`.
fn scale_masses(urdf: &str, s: f64) -> Result<String, PlantError> {
    let mut robot = urdf_rs::read_from_string(urdf).map_err(|e| PlantError::Urdf(e.to_string()))?;
    for l in &mut robot.links {
        let i = &mut l.inertial;
        i.mass.value *= s;
        for v in [
            &mut i.inertia.ixx,
            &mut i.inertia.ixy,
            &mut i.inertia.ixz,
            &mut i.inertia.iyy,
            &mut i.inertia.iyz,
            &mut i.inertia.izz,
        ] {
            *v *= s;
        }
    }
    urdf_rs::write_to_string(&robot).map_err(|e| PlantError::Urdf(e.to_string()))
}

impl Plant {
    /// The plant of a spec: base from `base_dofs` (0 fixed, 3 planar, 6 floating), one
    /// [`JointActuator`] per spec joint (B, K, D, tau_m,max) and one sole [`ContactGroup`]
    /// per spec contact on the frame `sole_frames[i]` (heel/toe from the spec's cop, mu from
    /// its friction, levelled in stance by the last joint of the contact's chain).
    pub fn new<S: AsRef<str>>(
        urdf: &str,
        spec: &mpc_spec::Spec,
        sole_frames: &[S],
        options: PlantOptions,
    ) -> Result<Self, PlantError> {
        let base = match spec.base_dofs {
            0 => BaseKind::Fixed,
            3 => BaseKind::Planar,
            6 => BaseKind::Floating,
            n => {
                return Err(PlantError::InvalidParameter {
                    what: "spec.base_dofs".into(),
                    reason: format!("{n} is not 0, 3 or 6"),
                });
            }
        };
        if sole_frames.len() != spec.contacts.len() {
            return Err(PlantError::Dimension {
                what: "sole_frames",
                expected: spec.contacts.len(),
                got: sole_frames.len(),
            });
        }
        let actuators = spec
            .joints
            .iter()
            .map(|j| JointActuator {
                name: j.name.clone(),
                B: j.motor_inertia,
                K: j.stiffness,
                D: j.damping,
                tau_m_max: j.motor_torque_max,
            })
            .collect();
        let groups = spec
            .contacts
            .iter()
            .zip(sole_frames)
            .map(|(c, f)| {
                let sole =
                    ContactGroup::sole(&c.name, f.as_ref(), c.cop.heel, c.cop.toe, c.friction);
                match c.joints.last() {
                    Some(ankle) => sole.leveled_by(ankle),
                    None => sole,
                }
            })
            .collect();
        Self::from_parts(urdf, base, actuators, groups, options)
    }

    /// The plant of explicit parts: the URDF (joints ordered as `actuators`), its base kind,
    /// the actuators and the contact groups. Starts at the neutral configuration, at rest.
    pub fn from_parts(
        urdf: &str,
        base: BaseKind,
        actuators: Vec<JointActuator>,
        groups: Vec<ContactGroup>,
        options: PlantOptions,
    ) -> Result<Self, PlantError> {
        options.validate()?;
        for a in &actuators {
            a.validate()?;
        }
        for g in &groups {
            let finite = g.points.iter().flatten().all(|v| v.is_finite());
            if !(g.friction.is_finite() && g.friction >= 0.0 && finite) {
                return Err(PlantError::InvalidParameter {
                    what: format!("contact `{}`", g.name),
                    reason: "needs a finite friction >= 0 and finite points".into(),
                });
            }
        }
        let text = if options.mass_scale == 1.0 {
            urdf.to_string()
        } else {
            scale_masses(urdf, options.mass_scale)?
        };
        let names: Vec<&str> = actuators.iter().map(|a| a.name.as_str()).collect();
        let robot = RobotModel::from_urdf_str(&text, base, &names)?
            .with_gravity(Vector3::from(options.gravity));
        let mut level_joints = Vec::with_capacity(groups.len());
        for g in &groups {
            level_joints.push(match &g.level_joint {
                Some(j) => {
                    Some(
                        robot
                            .joint_index(j)
                            .ok_or_else(|| PlantError::InvalidParameter {
                                what: format!("contact `{}` level_joint", g.name),
                                reason: format!("`{j}` is not a joint of the plant"),
                            })?,
                    )
                }
                None => None,
            });
        }
        let group_frames = groups
            .iter()
            .map(|g| robot.frame(&g.frame))
            .collect::<Result<Vec<_>, _>>()?;
        let model = Model {
            nc: robot.n_config(),
            nv: robot.n_dof(),
            nb: robot.n_base(),
            nj: robot.n_joints(),
            actuators,
            groups,
            group_frames,
            level_joints,
            opts: options,
        };
        let mut x = vec![0.0; model.n_state()];
        x[..model.nc].copy_from_slice(&robot.neutral_configuration());
        let ws = Workspace::new(&model, RobotState::new(&robot));
        Ok(Self {
            tau_m: vec![0.0; model.nj],
            ws,
            x,
            time: 0.0,
            ext: Vec::new(),
            h: 0.0,
            stats: IntegratorStats::default(),
            model,
        })
    }

    /// The plant's rigid-body model (with the mass scaling applied).
    pub fn robot_model(&self) -> &RobotModel {
        self.ws.robot.model()
    }

    /// Handle of a frame (URDF link) of the plant's model.
    pub fn frame(&self, name: &str) -> Result<FrameId, PlantError> {
        Ok(self.robot_model().frame(name)?)
    }

    /// Number of joints N_J.
    pub fn n_joints(&self) -> usize {
        self.model.nj
    }

    /// The actuators, in joint order.
    pub fn actuators(&self) -> &[JointActuator] {
        &self.model.actuators
    }

    /// The options the plant was built with.
    pub fn options(&self) -> &PlantOptions {
        &self.model.opts
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Full state X = [y; nu; theta; theta_dot].
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Link configuration y = [x; q].
    pub fn y(&self) -> &[f64] {
        self.model.split(&self.x).0
    }

    /// Link velocity nu.
    pub fn nu(&self) -> &[f64] {
        self.model.split(&self.x).1
    }

    /// Motor positions theta.
    pub fn theta(&self) -> &[f64] {
        self.model.split(&self.x).2
    }

    /// Motor velocities theta_dot.
    pub fn theta_dot(&self) -> &[f64] {
        self.model.split(&self.x).3
    }

    /// Integrator work so far.
    pub fn stats(&self) -> IntegratorStats {
        self.stats
    }

    /// Replaces the state (lengths and finiteness checked; time unchanged).
    pub fn set_state(
        &mut self,
        y: &[f64],
        nu: &[f64],
        theta: &[f64],
        theta_dot: &[f64],
    ) -> Result<(), PlantError> {
        self.robot_model().check_state(y, nu)?;
        let nj = self.model.nj;
        for (what, v) in [("theta", theta), ("theta_dot", theta_dot)] {
            if v.len() != nj {
                return Err(PlantError::Dimension {
                    what,
                    expected: nj,
                    got: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|a| !a.is_finite()) {
                return Err(PlantError::NonFiniteInput { what, index });
            }
        }
        let (nc, nv) = (self.model.nc, self.model.nv);
        self.x[..nc].copy_from_slice(y);
        self.x[nc..nc + nv].copy_from_slice(nu);
        self.x[nc + nv..nc + nv + nj].copy_from_slice(theta);
        self.x[nc + nv + nj..].copy_from_slice(theta_dot);
        self.h = 0.0;
        Ok(())
    }

    /// Forces held constant from now on (replacing earlier ones), e.g. a push.
    pub fn set_external_forces(&mut self, forces: &[ExternalForce]) {
        self.ext.clear();
        self.ext.extend_from_slice(forces);
    }

    /// Integrates the interval [t, t + dt] under the motor torque `tau_m` held constant
    /// (zero-order hold), clamped to +-tau_m,max. On error the state is left at the interval
    /// start.
    pub fn step(&mut self, tau_m: &[f64], dt: f64) -> Result<(), PlantError> {
        let nj = self.model.nj;
        if tau_m.len() != nj {
            return Err(PlantError::Dimension {
                what: "tau_m",
                expected: nj,
                got: tau_m.len(),
            });
        }
        if let Some(index) = tau_m.iter().position(|v| !v.is_finite()) {
            return Err(PlantError::NonFiniteInput {
                what: "tau_m",
                index,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::NonFiniteInput {
                what: "dt (finite, > 0)",
                index: 0,
            });
        }
        for (i, a) in self.model.actuators.iter().enumerate() {
            self.tau_m[i] = tau_m[i].clamp(-a.tau_m_max, a.tau_m_max);
        }
        let o = &self.model.opts;
        let (rtol, atol, max_steps) = (o.rtol, o.atol, o.max_steps);
        self.ws.error = None;
        let rhs = Rhs {
            model: &self.model,
            tau_m: &self.tau_m,
            ext: &self.ext,
            ws: RefCell::new(&mut self.ws),
        };
        let x0 = ode_solvers::DVector::from_column_slice(&self.x);
        let t0 = self.time;
        let mut solver = ode_solvers::Dop853::from_param(
            rhs,
            t0,
            t0 + dt,
            dt,
            x0,
            rtol,
            atol,
            0.9,
            0.0,
            0.333,
            6.0,
            dt,
            self.h.min(dt),
            max_steps,
            u32::MAX,
            ode_solvers::OutputType::Sparse,
        );
        let result = solver.integrate();
        let (ts, xs) = solver.results().get();
        let last = xs.last().map(|v| v.as_slice().to_vec());
        // The last step is cut to hit t0 + dt; the one before is the controller's choice.
        let h_next = match ts.len() {
            0 | 1 => 0.0,
            2 => ts[1] - ts[0],
            n => ts[n - 2] - ts[n - 3],
        };
        drop(solver);
        let stats = result.map_err(|e| PlantError::Integration {
            time: t0,
            message: e.to_string(),
        })?;
        if let Some(e) = self.ws.error.take() {
            return Err(match e {
                PlantError::NonFiniteState { .. } => PlantError::NonFiniteState { time: t0 },
                e => e,
            });
        }
        let last = last.ok_or_else(|| PlantError::Integration {
            time: t0,
            message: "no output".into(),
        })?;
        if last.len() != self.x.len() || !last.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFiniteState { time: t0 });
        }
        self.x.copy_from_slice(&last);
        self.time = t0 + dt;
        self.h = h_next;
        self.stats.evaluations += u64::from(stats.num_eval);
        self.stats.accepted += u64::from(stats.accepted_steps);
        self.stats.rejected += u64::from(stats.rejected_steps);
        Ok(())
    }

    /// A [`Measurement`] sized for this plant (fill it with [`Plant::measure_into`]).
    pub fn new_measurement(&self) -> Measurement {
        let m = &self.model;
        Measurement {
            time: 0.0,
            base: vec![0.0; m.nc - m.nj],
            base_velocity: vec![0.0; m.nb],
            q: vec![0.0; m.nj],
            q_dot: vec![0.0; m.nj],
            theta: vec![0.0; m.nj],
            theta_dot: vec![0.0; m.nj],
            tau: vec![0.0; m.nj],
            tau_m: vec![0.0; m.nj],
            contacts: m
                .groups
                .iter()
                .map(|g| ContactReading {
                    name: g.name.clone(),
                    force: Vector3::zeros(),
                    moment: Vector3::zeros(),
                    point_forces: vec![Vector3::zeros(); g.points.len()],
                })
                .collect(),
        }
    }

    /// Reads the sensors and the true contact wrenches at the current state.
    pub fn measurement(&mut self) -> Result<Measurement, PlantError> {
        let mut out = self.new_measurement();
        self.measure_into(&mut out)?;
        Ok(out)
    }

    /// [`Plant::measurement`] into a preallocated `out` (from [`Plant::new_measurement`]);
    /// allocates nothing.
    pub fn measure_into(&mut self, out: &mut Measurement) -> Result<(), PlantError> {
        let m = &self.model;
        let nj = m.nj;
        let sizes = [
            ("measurement.base", out.base.len(), m.nc - nj),
            ("measurement.base_velocity", out.base_velocity.len(), m.nb),
            ("measurement.q", out.q.len(), nj),
            ("measurement.q_dot", out.q_dot.len(), nj),
            ("measurement.theta", out.theta.len(), nj),
            ("measurement.theta_dot", out.theta_dot.len(), nj),
            ("measurement.tau", out.tau.len(), nj),
            ("measurement.tau_m", out.tau_m.len(), nj),
            ("measurement.contacts", out.contacts.len(), m.groups.len()),
        ];
        for (what, got, expected) in sizes {
            if got != expected {
                return Err(PlantError::Dimension {
                    what,
                    expected,
                    got,
                });
            }
        }
        for (c, g) in out.contacts.iter().zip(&m.groups) {
            if c.point_forces.len() != g.points.len() {
                return Err(PlantError::Dimension {
                    what: "measurement.contacts[..].point_forces",
                    expected: g.points.len(),
                    got: c.point_forces.len(),
                });
            }
        }
        self.ws.forces(m, &self.ext, &self.x)?;
        let (y, nu, th, thd) = m.split(&self.x);
        let nbc = m.nc - m.nj;
        out.time = self.time;
        out.base.copy_from_slice(&y[..nbc]);
        out.base_velocity.copy_from_slice(&nu[..m.nb]);
        out.q.copy_from_slice(&y[nbc..]);
        out.q_dot.copy_from_slice(&nu[m.nb..]);
        out.theta.copy_from_slice(th);
        out.theta_dot.copy_from_slice(thd);
        out.tau.copy_from_slice(&self.ws.tau);
        out.tau_m.copy_from_slice(&self.tau_m);
        for (k, g) in m.groups.iter().enumerate() {
            let frame = m.group_frames[k];
            let origin = self.ws.robot.frame_pose(frame)?.translation.vector;
            let reading = &mut out.contacts[k];
            reading.force = Vector3::zeros();
            reading.moment = Vector3::zeros();
            for (j, p) in g.points.iter().enumerate() {
                let f = self.ws.forces[k][j];
                let pos = self.ws.robot.point_position(frame, &Vector3::from(*p))?;
                reading.point_forces[j] = f;
                reading.force += f;
                reading.moment += (pos - origin).cross(&f);
            }
        }
        Ok(())
    }

    /// The energy terms at the current state.
    pub fn energy(&mut self) -> Result<Energy, PlantError> {
        let m = &self.model;
        let (y, nu, th, thd) = m.split(&self.x);
        self.ws.robot.update(y, nu)?;
        let nbc = m.nc - m.nj;
        let mut e = Energy {
            link_kinetic: self.ws.robot.kinetic_energy(),
            link_potential: self.ws.robot.potential_energy(),
            motor_kinetic: 0.0,
            spring: 0.0,
            ground: 0.0,
        };
        for (i, a) in m.actuators.iter().enumerate() {
            let d = th[i] - y[nbc + i];
            e.motor_kinetic += 0.5 * a.B * thd[i] * thd[i];
            e.spring += 0.5 * a.K * d * d;
        }
        if let Some(g) = &m.opts.ground {
            for (k, group) in m.groups.iter().enumerate() {
                for p in &group.points {
                    let pos = self
                        .ws
                        .robot
                        .point_position(m.group_frames[k], &Vector3::from(*p))?;
                    e.ground += point_energy(g, &pos);
                }
            }
        }
        Ok(e)
    }
}
