//! Errors of the robot model: building it from a URDF and querying it.

use thiserror::Error;

/// Everything that can go wrong when building or evaluating a [`super::RobotModel`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("cannot read URDF file {path}: {message}")]
    Io {
        /// Path given by the caller.
        path: String,
        /// Operating system message.
        message: String,
    },
    /// The XML is not a valid URDF document.
    #[error("URDF could not be parsed: {0}")]
    Parse(String),
    /// Two links share one name.
    #[error("URDF has two links named `{0}`")]
    DuplicateLink(String),
    /// Two joints share one name.
    #[error("URDF has two joints named `{0}`")]
    DuplicateJoint(String),
    /// A joint refers to a link the URDF does not define.
    #[error("joint `{joint}` refers to link `{link}`, which the URDF does not define")]
    MissingLink {
        /// Joint name.
        joint: String,
        /// Name of the missing link.
        link: String,
    },
    /// A joint type the model cannot represent (floating, planar, spherical inside the tree).
    #[error(
        "joint `{joint}` has type `{kind}`; supported are revolute, continuous, prismatic and fixed (the base motion is chosen with BaseKind)"
    )]
    UnsupportedJointType {
        /// Joint name.
        joint: String,
        /// URDF type name.
        kind: String,
    },
    /// The links do not form a tree: a link with two parents, or a cycle without a root.
    #[error("the URDF links do not form a tree (kinematic loop): {0}")]
    KinematicLoop(String),
    /// More than one link has no parent joint.
    #[error("the URDF has several root links (links without a parent joint): {0:?}")]
    MultipleRoots(Vec<String>),
    /// A movable joint with a zero axis.
    #[error("joint `{0}` has a zero axis")]
    ZeroAxis(String),
    /// A number in the URDF is NaN or infinite.
    #[error("non-finite number in the URDF: {0}")]
    NonFinite(String),
    /// Negative mass or an inertia tensor that is not positive semidefinite.
    #[error("link `{link}` has an invalid inertial: {reason}")]
    InvalidInertia {
        /// Link name.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// The robot has no mass at all, so its CoM is undefined.
    #[error("the robot has zero total mass")]
    ZeroMass,
    /// A planar base needs every revolute axis parallel to y and every prismatic axis in x-z.
    #[error(
        "joint `{joint}` has axis {axis:?} in the base frame, which leaves the x-z plane of a planar base (revolute axes must be parallel to y, prismatic axes perpendicular to y)"
    )]
    NonPlanarAxis {
        /// Joint name.
        joint: String,
        /// The axis expressed in the base (root link) frame at q = 0.
        axis: [f64; 3],
    },
    /// The caller's joint list names a joint the URDF does not have as a movable joint.
    #[error("joint `{0}` of the joint list is not a movable joint of the URDF")]
    UnknownJoint(String),
    /// The caller's joint list names a joint twice.
    #[error("joint `{0}` appears twice in the joint list")]
    DuplicateJointName(String),
    /// A movable URDF joint is missing from the caller's joint list.
    #[error("movable URDF joint `{0}` is missing from the joint list")]
    JointNotListed(String),
    /// A frame name that is not a link of the URDF.
    #[error("unknown frame `{0}` (frames are the URDF link names)")]
    UnknownFrame(String),
    /// A frame id that does not belong to this model.
    #[error("frame id {0} is out of range for this model")]
    InvalidFrameId(usize),
    /// An input or output buffer of the wrong size.
    #[error("{what} has shape {got:?} (rows, columns), expected {expected:?}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected (rows, columns); a vector has one column.
        expected: (usize, usize),
        /// Given (rows, columns).
        got: (usize, usize),
    },
    /// A configuration, velocity, acceleration or force entry is NaN or infinite.
    #[error("{what}[{index}] is not finite")]
    NonFiniteInput {
        /// Which argument.
        what: &'static str,
        /// First offending entry.
        index: usize,
    },
    /// The base quaternion of a floating base is far from unit length.
    #[error("base quaternion has norm {0}, expected 1")]
    NonUnitQuaternion(f64),
    /// The mass matrix is not numerically positive definite (forward dynamics failed).
    #[error("mass matrix is not positive definite (pivot {0})")]
    SingularMassMatrix(usize),
}
