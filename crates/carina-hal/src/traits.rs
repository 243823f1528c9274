//! The backend traits.

use crate::Result;
use carina_core::{JointLimits, JointState, RgbdFrame, Trajectory};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Identifies one trajectory sent to an arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct MotionId(pub u64);

/// State of a motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum MotionStatus {
    /// Executing; `progress` in [0, 1] of the trajectory's duration.
    Running {
        /// Fraction of the duration elapsed.
        progress: f64,
    },
    /// Finished at the last sample.
    Succeeded,
    /// Stopped on request (or superseded by a newer motion).
    Stopped,
    /// Stopped by a fault.
    Faulted {
        /// What happened.
        reason: String,
    },
}

impl MotionStatus {
    /// True once the motion will not move any more.
    pub fn is_terminal(&self) -> bool {
        !matches!(self, MotionStatus::Running { .. })
    }
}

/// A position-controlled arm.
pub trait Arm: Send + Sync {
    /// A short name (`ur10e`, `ur5`).
    fn name(&self) -> &str;
    /// The joint limits the backend enforces.
    fn joint_limits(&self) -> JointLimits;
    /// Current measured joint state.
    fn joint_state(&self) -> Result<JointState>;
    /// Starts executing a trajectory whose first sample is the current state. A new trajectory
    /// supersedes a running one.
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId>;
    /// Status of a motion.
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus>;
    /// Stops the arm (decelerating as fast as allowed); idempotent.
    fn stop(&self) -> Result<()>;
}

/// An RGBD camera.
pub trait RgbdCamera: Send + Sync {
    /// Takes one capture.
    fn capture(&self) -> Result<RgbdFrame>;
}

/// The electrocautery generator output.
pub trait Cautery: Send + Sync {
    /// Sets the output power (W); 0 switches it off.
    fn set_power_w(&self, power_w: f64) -> Result<()>;
    /// The output power currently commanded (W).
    fn power_w(&self) -> Result<f64>;
}

/// The gripper that tensions the tumor.
pub trait Gripper: Send + Sync {
    /// Pulls the held tissue back by `distance_m` (negative releases tension).
    fn retract_m(&self, distance_m: f64) -> Result<()>;
    /// Current retraction (m) from the initial grip.
    fn retraction_m(&self) -> Result<f64>;
}

/// Time source. In simulation it is physics time, so a seeded run is deterministic.
pub trait Clock: Send + Sync {
    /// Time since the backend started.
    fn now(&self) -> Duration;
    /// Waits (simulation: advances physics) for `duration`.
    fn sleep(&self, duration: Duration);
}

/// Shared arms are arms (the workflow and a safety monitor may hold the same one).
impl<T: Arm + ?Sized> Arm for std::sync::Arc<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn joint_limits(&self) -> JointLimits {
        (**self).joint_limits()
    }
    fn joint_state(&self) -> Result<JointState> {
        (**self).joint_state()
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        (**self).send_trajectory(trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        (**self).motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        (**self).stop()
    }
}
