//! The kinematic tree built from a URDF: bodies, joints, frames and the kind of base.

use super::error::RobotError;
use super::spatial::SpatialInertia;
use nalgebra::{Isometry3, Matrix3, SymmetricEigen, Translation3, UnitQuaternion, Vector3};

/// Tolerance for the planar-axis test and the quaternion norm.
const AXIS_TOL: f64 = 1e-9;
const QUAT_NORM_TOL: f64 = 1e-3;

/// How the root link of the URDF moves relative to the world: the base coordinates x of eq. (1).
///
/// | kind | configuration entries | velocity entries N_B |
/// |---|---|---|
/// | `Fixed` | none | 0 |
/// | `Planar` | (x, z, pitch) | (v_x, v_z, omega_y) |
/// | `Floating` | (p_x, p_y, p_z, q_x, q_y, q_z, q_w) | (v_x, v_y, v_z, omega_x, omega_y, omega_z) |
///
/// Base velocities are world-aligned: v is the velocity of the root link origin and omega the
/// angular velocity of the root link, both in world coordinates. The generalized base force
/// dual to them is (force, moment about the root link origin), world-aligned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// Root link welded to the world at the identity pose.
    Fixed,
    /// Root link moves in the world x-z plane: translation along x and z, rotation `pitch`
    /// about world y (pose = (x, 0, z), R_y(pitch)). Construction fails unless every revolute
    /// axis is parallel to y and every prismatic axis lies in the x-z plane, so that the whole
    /// robot stays in the plane.
    Planar,
    /// Free root link: position and unit quaternion (x, y, z, w order, as URDF's `quat_xyzw`);
    /// the quaternion rotates root-link coordinates into world coordinates.
    Floating,
}

impl BaseKind {
    /// Number of base configuration entries.
    pub fn n_config(self) -> usize {
        match self {
            BaseKind::Fixed => 0,
            BaseKind::Planar => 3,
            BaseKind::Floating => 7,
        }
    }

    /// N_B, the number of base velocity coordinates.
    pub fn n_velocity(self) -> usize {
        match self {
            BaseKind::Fixed => 0,
            BaseKind::Planar => 3,
            BaseKind::Floating => 6,
        }
    }
}

/// Kind of a one-degree-of-freedom joint (URDF `continuous` is a revolute joint without limits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis.
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// A movable joint, connecting its body to the parent body.
#[derive(Debug, Clone)]
pub(crate) struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Unit axis in the child body frame.
    pub axis: Vector3<f64>,
    /// Pose of the child body frame in the parent body frame at q = 0.
    pub placement: Isometry3<f64>,
    /// Index of the joint in q.
    pub index: usize,
    /// Effort limit from the URDF (`<limit effort>`), informative.
    pub effort_limit: f64,
}

/// A rigid body of the tree: the root link (body 0) or the link moved by one joint, with all
/// links attached to it through fixed joints lumped in.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    /// Parent body; body 0 (the root) is its own parent.
    pub parent: usize,
    /// `None` only for body 0.
    pub joint: Option<Joint>,
    /// Lumped inertia in the body frame.
    pub inertia: SpatialInertia,
}

/// A named frame: every URDF link is one, rigidly attached to a body.
#[derive(Debug, Clone)]
pub(crate) struct Frame {
    pub name: String,
    pub body: usize,
    /// Pose of the frame in its body frame.
    pub placement: Isometry3<f64>,
}

/// Handle of a frame (a URDF link) of one [`RobotModel`]; look it up with
/// [`RobotModel::frame_id`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(pub(crate) usize);

/// The link-side rigid-body model of eq. (2): a kinematic tree of revolute and prismatic
/// joints on a fixed, planar or floating base, built from a URDF.
///
/// Generalized coordinates are y = [x; q] (eq. 1) and velocities nu = [v_base; q_dot], where
/// the base part follows [`BaseKind`] and q follows the joint list given at construction (so
/// it matches the spec's joint order). Evaluate it with a [`super::RobotState`].
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    base: BaseKind,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    joint_names: Vec<String>,
    /// Body moved by joint index i.
    pub(crate) joint_body: Vec<usize>,
    gravity: Vector3<f64>,
    total_mass: f64,
}

fn finite3(v: &[f64; 3], what: impl Fn() -> String) -> Result<Vector3<f64>, RobotError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err(RobotError::NonFinite(what()))
    }
}

fn pose(p: &urdf_rs::Pose, what: impl Fn() -> String) -> Result<Isometry3<f64>, RobotError> {
    let t = finite3(&p.xyz.0, &what)?;
    let r = finite3(&p.rpy.0, &what)?;
    Ok(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_euler_angles(r.x, r.y, r.z),
    ))
}

/// Spatial inertia of a URDF link in its own link frame, after validation.
fn link_inertia(link: &urdf_rs::Link) -> Result<SpatialInertia, RobotError> {
    let ctx = || format!("inertial of link `{}`", link.name);
    let inertial = &link.inertial;
    let origin = pose(&inertial.origin, ctx)?;
    let m = inertial.mass.value;
    let i = &inertial.inertia;
    let entries = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if !m.is_finite() || entries.iter().any(|x| !x.is_finite()) {
        return Err(RobotError::NonFinite(ctx()));
    }
    let invalid = |reason: String| RobotError::InvalidInertia {
        link: link.name.clone(),
        reason,
    };
    if m < 0.0 {
        return Err(invalid(format!("negative mass {m}")));
    }
    let i_in = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let eig = SymmetricEigen::new(i_in).eigenvalues;
    let scale = i_in.abs().max().max(f64::MIN_POSITIVE);
    if eig.min() < -1e-9 * scale {
        return Err(invalid(format!(
            "inertia tensor is not positive semidefinite (eigenvalues {:?})",
            eig.as_slice()
        )));
    }
    let r = origin.rotation.to_rotation_matrix();
    let i_c = r.matrix() * i_in * r.matrix().transpose();
    Ok(SpatialInertia::from_mass_com(
        m,
        origin.translation.vector,
        i_c,
    ))
}

impl RobotModel {
    /// Reads a URDF file; see [`RobotModel::from_urdf_str`].
    pub fn from_urdf_file<S: AsRef<str>>(
        path: impl AsRef<std::path::Path>,
        base: BaseKind,
        joint_names: &[S],
    ) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, base, joint_names)
    }

    /// Builds the model from URDF text. The root link (the one link without a parent joint) is
    /// the base. `joint_names` fixes the order of q and must list every movable (revolute,
    /// continuous, prismatic) joint of the URDF exactly once. Fixed joints are lumped into
    /// their parent body; every link stays available as a frame.
    pub fn from_urdf_str<S: AsRef<str>>(
        urdf: &str,
        base: BaseKind,
        joint_names: &[S],
    ) -> Result<Self, RobotError> {
        let robot =
            urdf_rs::read_from_string(urdf).map_err(|e| RobotError::Parse(e.to_string()))?;
        let n_links = robot.links.len();
        let link_index = |name: &str| robot.links.iter().position(|l| l.name == name);
        for (k, l) in robot.links.iter().enumerate() {
            if robot.links[..k].iter().any(|o| o.name == l.name) {
                return Err(RobotError::DuplicateLink(l.name.clone()));
            }
        }
        // Parent joint of every link and children joints of every link.
        let mut parent_joint: Vec<Option<usize>> = vec![None; n_links];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n_links];
        for (k, j) in robot.joints.iter().enumerate() {
            if robot.joints[..k].iter().any(|o| o.name == j.name) {
                return Err(RobotError::DuplicateJoint(j.name.clone()));
            }
            let missing = |link: &str| RobotError::MissingLink {
                joint: j.name.clone(),
                link: link.to_string(),
            };
            let p = link_index(&j.parent.link).ok_or_else(|| missing(&j.parent.link))?;
            let c = link_index(&j.child.link).ok_or_else(|| missing(&j.child.link))?;
            if let Some(other) = parent_joint[c] {
                return Err(RobotError::KinematicLoop(format!(
                    "link `{}` is the child of both `{}` and `{}`",
                    j.child.link, robot.joints[other].name, j.name
                )));
            }
            parent_joint[c] = Some(k);
            children[p].push(k);
        }
        let roots: Vec<usize> = (0..n_links)
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(RobotError::KinematicLoop(
                    "every link has a parent joint, so there is no root link".into(),
                ));
            }
            _ => {
                return Err(RobotError::MultipleRoots(
                    roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
                ));
            }
        };

        let mut bodies = vec![Body {
            parent: 0,
            joint: None,
            inertia: SpatialInertia::default(),
        }];
        let mut frames = Vec::with_capacity(n_links);
        // Depth-first: (link, its body, link pose in the body, link pose in the root at q = 0).
        let mut stack = vec![(root, 0usize, Isometry3::identity(), Isometry3::identity())];
        while let Some((l, b, x_bl, x_rl)) = stack.pop() {
            let link = &robot.links[l];
            bodies[b].inertia += link_inertia(link)?.transformed(&x_bl);
            frames.push(Frame {
                name: link.name.clone(),
                body: b,
                placement: x_bl,
            });
            for &k in children[l].iter().rev() {
                let j = &robot.joints[k];
                let c = link_index(&j.child.link).unwrap_or(l);
                let x_origin = pose(&j.origin, || format!("origin of joint `{}`", j.name))?;
                let kind = match j.joint_type {
                    urdf_rs::JointType::Fixed => {
                        stack.push((c, b, x_bl * x_origin, x_rl * x_origin));
                        continue;
                    }
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        JointKind::Revolute
                    }
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    ref other => {
                        return Err(RobotError::UnsupportedJointType {
                            joint: j.name.clone(),
                            kind: format!("{other:?}").to_lowercase(),
                        });
                    }
                };
                let axis = finite3(&j.axis.xyz.0, || format!("axis of joint `{}`", j.name))?;
                let norm = axis.norm();
                if norm < 1e-12 {
                    return Err(RobotError::ZeroAxis(j.name.clone()));
                }
                let axis = axis / norm;
                let x_rc = x_rl * x_origin;
                if base == BaseKind::Planar {
                    let a = x_rc.rotation * axis;
                    let off_plane = match kind {
                        JointKind::Revolute => a.cross(&Vector3::y()).norm(),
                        JointKind::Prismatic => a.y.abs(),
                    };
                    if off_plane > AXIS_TOL {
                        return Err(RobotError::NonPlanarAxis {
                            joint: j.name.clone(),
                            axis: [a.x, a.y, a.z],
                        });
                    }
                }
                bodies.push(Body {
                    parent: b,
                    joint: Some(Joint {
                        name: j.name.clone(),
                        kind,
                        axis,
                        placement: x_bl * x_origin,
                        index: usize::MAX,
                        effort_limit: j.limit.effort,
                    }),
                    inertia: SpatialInertia::default(),
                });
                stack.push((c, bodies.len() - 1, Isometry3::identity(), x_rc));
            }
        }
        if frames.len() != n_links {
            let reached: Vec<&str> = frames.iter().map(|f| f.name.as_str()).collect();
            let cut: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !reached.contains(n))
                .collect();
            return Err(RobotError::KinematicLoop(format!(
                "links {cut:?} are not reachable from the root link `{}`",
                robot.links[root].name
            )));
        }

        let mut joint_body = Vec::with_capacity(joint_names.len());
        let mut names = Vec::with_capacity(joint_names.len());
        for (i, name) in joint_names.iter().enumerate() {
            let name = name.as_ref();
            if names.iter().any(|n: &String| n == name) {
                return Err(RobotError::DuplicateJointName(name.to_string()));
            }
            let b = bodies
                .iter()
                .position(|b| b.joint.as_ref().is_some_and(|j| j.name == name))
                .ok_or_else(|| RobotError::UnknownJoint(name.to_string()))?;
            if let Some(j) = bodies[b].joint.as_mut() {
                j.index = i;
            }
            joint_body.push(b);
            names.push(name.to_string());
        }
        if let Some(j) = bodies
            .iter()
            .filter_map(|b| b.joint.as_ref())
            .find(|j| j.index == usize::MAX)
        {
            return Err(RobotError::JointNotListed(j.name.clone()));
        }
        let total_mass: f64 = bodies.iter().map(|b| b.inertia.m).sum();
        if total_mass <= 0.0 {
            return Err(RobotError::ZeroMass);
        }
        Ok(Self {
            name: robot.name,
            base,
            bodies,
            frames,
            joint_names: names,
            joint_body,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            total_mass,
        })
    }

    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The base kind chosen at construction.
    pub fn base_kind(&self) -> BaseKind {
        self.base
    }

    /// N_B: number of base velocity coordinates (0, 3 or 6).
    pub fn n_base(&self) -> usize {
        self.base.n_velocity()
    }

    /// N_J: number of joints.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// N_D = N_B + N_J: size of nu, of the square mass matrix M and of the Jacobian rows.
    pub fn n_dof(&self) -> usize {
        self.n_base() + self.n_joints()
    }

    /// Size of the configuration y (differs from `n_dof` only for a floating base: 7 + N_J).
    pub fn n_config(&self) -> usize {
        self.base.n_config() + self.n_joints()
    }

    /// Index of a joint in q (add [`RobotModel::n_base`] for its index in y or nu).
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// The joint names in the order of q.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Kind of joint `i` (revolute or prismatic).
    pub fn joint_kind(&self, i: usize) -> Option<JointKind> {
        let b = *self.joint_body.get(i)?;
        self.bodies[b].joint.as_ref().map(|j| j.kind)
    }

    /// The effort limit of joint `i` as written in the URDF (0 when absent).
    pub fn joint_effort_limit(&self, i: usize) -> Option<f64> {
        let b = *self.joint_body.get(i)?;
        self.bodies[b].joint.as_ref().map(|j| j.effort_limit)
    }

    /// Handle of the frame of a URDF link.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frames.iter().position(|f| f.name == name).map(FrameId)
    }

    /// Like [`RobotModel::frame_id`], with an error naming the frame.
    pub fn frame(&self, name: &str) -> Result<FrameId, RobotError> {
        self.frame_id(name)
            .ok_or_else(|| RobotError::UnknownFrame(name.to_string()))
    }

    /// Name of a frame.
    pub fn frame_name(&self, id: FrameId) -> Option<&str> {
        self.frames.get(id.0).map(|f| f.name.as_str())
    }

    /// Total mass m (eq. 10).
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Gravity acceleration g_0 in world coordinates; (0, 0, -9.81) m/s^2 unless changed.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Replaces the gravity acceleration (world coordinates).
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// The configuration with the base at the world origin (identity orientation) and q = 0.
    pub fn neutral_configuration(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.n_config()];
        if self.base == BaseKind::Floating {
            y[6] = 1.0;
        }
        y
    }

    /// Checks the lengths and finiteness of y and nu; a floating-base quaternion must have
    /// unit norm within 1e-3 (it is normalized when used).
    pub fn check_state(&self, y: &[f64], nu: &[f64]) -> Result<(), RobotError> {
        check_vector("y", y, self.n_config())?;
        check_vector("nu", nu, self.n_dof())?;
        if self.base == BaseKind::Floating {
            let n = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]).sqrt();
            if (n - 1.0).abs() > QUAT_NORM_TOL {
                return Err(RobotError::NonUnitQuaternion(n));
            }
        }
        Ok(())
    }

    /// Pose of the root link in the world for configuration y (checked by the caller).
    pub(crate) fn base_pose(&self, y: &[f64]) -> Isometry3<f64> {
        match self.base {
            BaseKind::Fixed => Isometry3::identity(),
            BaseKind::Planar => Isometry3::from_parts(
                Translation3::new(y[0], 0.0, y[1]),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), y[2]),
            ),
            BaseKind::Floating => Isometry3::from_parts(
                Translation3::new(y[0], y[1], y[2]),
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(y[6], y[3], y[4], y[5])),
            ),
        }
    }

    /// Time derivative of the configuration, y_dot(y, nu): nu itself for joints and a planar
    /// base; for a floating base p_dot = v and quaternion_dot = 1/2 (omega, 0) * quaternion
    /// (world-frame omega, so the product is from the left).
    pub fn configuration_rate(
        &self,
        y: &[f64],
        nu: &[f64],
        y_dot: &mut [f64],
    ) -> Result<(), RobotError> {
        self.check_state(y, nu)?;
        if y_dot.len() != self.n_config() {
            return Err(RobotError::DimensionMismatch {
                what: "y_dot",
                expected: (self.n_config(), 1),
                got: (y_dot.len(), 1),
            });
        }
        let (nbc, nbv) = (self.base.n_config(), self.base.n_velocity());
        match self.base {
            BaseKind::Fixed | BaseKind::Planar => y_dot[..nbc].copy_from_slice(&nu[..nbc]),
            BaseKind::Floating => {
                y_dot[..3].copy_from_slice(&nu[..3]);
                let q = nalgebra::Quaternion::new(y[6], y[3], y[4], y[5]);
                let w = nalgebra::Quaternion::new(0.0, nu[3], nu[4], nu[5]);
                let d = (w * q) * 0.5;
                y_dot[3] = d.i;
                y_dot[4] = d.j;
                y_dot[5] = d.k;
                y_dot[6] = d.w;
            }
        }
        y_dot[nbc..].copy_from_slice(&nu[nbv..]);
        Ok(())
    }

    /// Moves configuration y along velocity nu for time dt: `y_out = y (+) nu dt`. Joints and
    /// the planar base add nu dt; a floating base adds v dt to the position and rotates the
    /// quaternion by the world-frame rotation vector omega dt (exponential map), then
    /// normalizes it.
    pub fn integrate(
        &self,
        y: &[f64],
        nu: &[f64],
        dt: f64,
        y_out: &mut [f64],
    ) -> Result<(), RobotError> {
        self.check_state(y, nu)?;
        if y_out.len() != self.n_config() {
            return Err(RobotError::DimensionMismatch {
                what: "y_out",
                expected: (self.n_config(), 1),
                got: (y_out.len(), 1),
            });
        }
        if !dt.is_finite() {
            return Err(RobotError::NonFiniteInput {
                what: "dt",
                index: 0,
            });
        }
        let (nbc, nbv) = (self.base.n_config(), self.base.n_velocity());
        match self.base {
            BaseKind::Fixed | BaseKind::Planar => {
                for k in 0..nbc {
                    y_out[k] = y[k] + nu[k] * dt;
                }
            }
            BaseKind::Floating => {
                for k in 0..3 {
                    y_out[k] = y[k] + nu[k] * dt;
                }
                let q = nalgebra::Quaternion::new(y[6], y[3], y[4], y[5]).normalize();
                let dq = UnitQuaternion::from_scaled_axis(Vector3::new(nu[3], nu[4], nu[5]) * dt);
                let r = dq.into_inner() * q;
                let r = r.normalize();
                y_out[3] = r.i;
                y_out[4] = r.j;
                y_out[5] = r.k;
                y_out[6] = r.w;
            }
        }
        for i in 0..self.n_joints() {
            y_out[nbc + i] = y[nbc + i] + nu[nbv + i] * dt;
        }
        Ok(())
    }
}

/// Length and finiteness check of an input vector.
pub(crate) fn check_vector(what: &'static str, v: &[f64], n: usize) -> Result<(), RobotError> {
    if v.len() != n {
        return Err(RobotError::DimensionMismatch {
            what,
            expected: (n, 1),
            got: (v.len(), 1),
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(RobotError::NonFiniteInput { what, index }),
        None => Ok(()),
    }
}
