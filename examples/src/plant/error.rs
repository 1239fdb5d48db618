//! Errors of the plant: bad construction input, bad step input, integration failure.

use mpc_runtime::robot::RobotError;

/// Everything that can go wrong when building or stepping the plant; never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The rigid-body model rejected the URDF, a frame name or a state.
    #[error("robot model: {0}")]
    Robot(#[from] RobotError),
    /// The URDF could not be read or rewritten (mass scaling).
    #[error("URDF: {0}")]
    Urdf(String),
    /// A construction parameter is out of range (named, with the reason).
    #[error("invalid parameter `{what}`: {reason}")]
    InvalidParameter {
        /// Which parameter.
        what: String,
        /// Why it is rejected.
        reason: String,
    },
    /// An input vector has the wrong length.
    #[error("`{what}` has length {got}, expected {expected}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An input (torque, time step) is NaN or infinite.
    #[error("`{what}` is not finite (entry {index})")]
    NonFiniteInput {
        /// Which input.
        what: &'static str,
        /// First offending entry.
        index: usize,
    },
    /// The simulated state or its derivative became NaN or infinite.
    #[error("non-finite plant state at t = {time} s")]
    NonFiniteState {
        /// Simulation time of the failure.
        time: f64,
    },
    /// The variable-step integrator gave up (step-size underflow, too many steps).
    #[error("integrator failed at t = {time} s: {message}")]
    Integration {
        /// Simulation time of the interval start.
        time: f64,
        /// The integrator's message.
        message: String,
    },
    /// The static-stance solve did not converge.
    #[error("static stance: {0}")]
    Stance(String),
}
