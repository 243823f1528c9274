//! The error type of `carina-hal`.

use crate::MotionId;

/// Errors a backend or a guard reports.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HalError {
    /// A trajectory sample exceeds a joint position limit.
    #[error(
        "joint position limit: sample {sample}, joint `{joint}` at {value_rad:.6} rad is outside [{lower_rad:.6}, {upper_rad:.6}] rad"
    )]
    JointPositionLimit {
        /// Trajectory sample index.
        sample: usize,
        /// Joint name.
        joint: String,
        /// Commanded value (rad).
        value_rad: f64,
        /// Lower limit (rad).
        lower_rad: f64,
        /// Upper limit (rad).
        upper_rad: f64,
    },
    /// A trajectory sample exceeds a joint velocity limit.
    #[error(
        "joint velocity limit: sample {sample}, joint `{joint}` at {value_rad_per_s:.6} rad/s exceeds {limit_rad_per_s:.6} rad/s"
    )]
    JointVelocityLimit {
        /// Trajectory sample index.
        sample: usize,
        /// Joint name.
        joint: String,
        /// Commanded or implied velocity (rad/s).
        value_rad_per_s: f64,
        /// The limit (rad/s).
        limit_rad_per_s: f64,
    },
    /// The tool would leave the Cartesian workspace box.
    #[error("workspace limit: sample {sample}, tool at [{:.4}, {:.4}, {:.4}] m leaves the workspace box on axis {axis} (bounds [{lower_m:.4}, {upper_m:.4}] m)", position_m[0], position_m[1], position_m[2])]
    Workspace {
        /// Trajectory sample index.
        sample: usize,
        /// Tool position in the world frame (m).
        position_m: [f64; 3],
        /// `x`, `y` or `z`.
        axis: char,
        /// Lower bound on that axis (m).
        lower_m: f64,
        /// Upper bound on that axis (m).
        upper_m: f64,
    },
    /// The tool would move faster than the Cartesian speed cap.
    #[error("tool speed limit: between samples {sample} and {}, tool speed {speed_m_per_s:.6} m/s exceeds {limit_m_per_s:.6} m/s", sample + 1)]
    ToolSpeed {
        /// Trajectory sample index.
        sample: usize,
        /// Implied tool speed (m/s).
        speed_m_per_s: f64,
        /// The cap (m/s).
        limit_m_per_s: f64,
    },
    /// A trajectory or command is malformed.
    #[error("invalid command: {0}")]
    InvalidCommand(String),
    /// The trajectory does not start where the arm is.
    #[error(
        "trajectory starts {distance_rad:.6} rad (joint `{joint}`) away from the current joint state (tolerance {tolerance_rad:.6} rad)"
    )]
    StartMismatch {
        /// The joint with the largest deviation.
        joint: String,
        /// Its deviation (rad).
        distance_rad: f64,
        /// Allowed deviation (rad).
        tolerance_rad: f64,
    },
    /// The motion id is not known to this arm.
    #[error("unknown motion id {0:?}")]
    UnknownMotion(MotionId),
    /// The device is faulted (protective stop, collision, lost connection, …); it was stopped.
    #[error("fault: {0}")]
    Fault(String),
    /// A value outside the device's range (power, gripper travel).
    #[error("out of range: {0}")]
    OutOfRange(String),
    /// A communication timeout.
    #[error("timeout: {0}")]
    Timeout(String),
    /// A stop was requested from outside (signal, stop button); the arm was stopped.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// Any other backend error.
    #[error("backend: {0}")]
    Backend(String),
}

/// Result alias of `carina-hal`.
pub type Result<T> = std::result::Result<T, HalError>;

impl From<carina_core::CoreError> for HalError {
    fn from(e: carina_core::CoreError) -> Self {
        HalError::InvalidCommand(e.to_string())
    }
}
