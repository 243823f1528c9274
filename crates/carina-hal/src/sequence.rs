//! Motion execution written only against the hal traits, so the same code drives the
//! simulated cell, the real cell and the dummies: [`run_motion`] sends a trajectory and waits
//! (on the backend's clock) until it ends. The procedure itself is `carina-workflow`'s.

use crate::traits::{Arm, Clock, MotionStatus};
use crate::{HalError, Interrupt, Result};
use carina_core::Trajectory;
use std::time::Duration;

/// Polling period while waiting for a motion.
pub const POLL: Duration = Duration::from_millis(10);

/// Sends `trajectory` and waits until it succeeds; a stop, a fault or a motion that runs
/// `margin` past its duration is an error. Returns the final joint positions.
pub fn run_motion(
    arm: &dyn Arm,
    clock: &dyn Clock,
    trajectory: &Trajectory,
    margin: Duration,
) -> Result<Vec<f64>> {
    run_motion_until(arm, clock, trajectory, margin, &Interrupt::default())
}

/// [`run_motion`] that also stops the arm and returns [`HalError::Interrupted`] as soon as
/// `interrupt` is raised (checked before the motion is sent and at every poll, every [`POLL`]
/// of the backend's clock).
pub fn run_motion_until(
    arm: &dyn Arm,
    clock: &dyn Clock,
    trajectory: &Trajectory,
    margin: Duration,
    interrupt: &Interrupt,
) -> Result<Vec<f64>> {
    if interrupt.is_raised() {
        return Err(stopped_on_request(arm));
    }
    let id = arm.send_trajectory(trajectory)?;
    let budget = Duration::from_secs_f64(trajectory.duration_s()) + margin;
    let start = clock.now();
    loop {
        if interrupt.is_raised() {
            return Err(stopped_on_request(arm));
        }
        match arm.motion_status(id)? {
            MotionStatus::Succeeded => return Ok(arm.joint_state()?.positions_rad),
            MotionStatus::Running { .. } => {
                if clock.now() - start > budget {
                    let _ = arm.stop();
                    return Err(HalError::Timeout(format!(
                        "{}: motion {id:?} not done after {budget:?}",
                        arm.name()
                    )));
                }
                clock.sleep(POLL);
            }
            MotionStatus::Stopped => {
                return Err(HalError::Fault(format!(
                    "{}: motion {id:?} was stopped",
                    arm.name()
                )));
            }
            MotionStatus::Faulted { reason } => {
                return Err(HalError::Fault(format!("{}: {reason}", arm.name())));
            }
        }
    }
}

/// An arm is still when no joint moves faster than this (rad/s): at the 1.3 m reach of a
/// UR10e, 0.13 mm/s at the tool, so less than a tenth of a millimetre in a capture of a
/// second. A motion "succeeds" when the arm is within its settle tolerance of the last
/// sample, not when it has stopped: it may still be creeping onto it.
pub const STILL_SPEED_RAD_PER_S: f64 = 1e-4;

/// How long [`wait_until_still`] waits at most (the settle timeout of both backends).
pub const STILL_TIMEOUT: Duration = Duration::from_secs(2);

/// Waits (on the backend's clock, every [`POLL`]) until no joint of `arm` is faster than
/// [`STILL_SPEED_RAD_PER_S`], and returns that joint state: before a capture that measures
/// the arm's tool, whose pose is computed from the joints, so that the pose holds for the
/// whole exposure. An arm still moving after [`STILL_TIMEOUT`] is a timeout; `interrupt`
/// stops the arm, as in [`run_motion_until`].
pub fn wait_until_still(
    arm: &dyn Arm,
    clock: &dyn Clock,
    interrupt: &Interrupt,
) -> Result<carina_core::JointState> {
    let start = clock.now();
    loop {
        if interrupt.is_raised() {
            return Err(stopped_on_request(arm));
        }
        let s = arm.joint_state()?;
        let fastest = s.fastest_rad_per_s();
        if fastest <= STILL_SPEED_RAD_PER_S {
            return Ok(s);
        }
        if clock.now() - start > STILL_TIMEOUT {
            return Err(HalError::Timeout(format!(
                "{}: still moving at {fastest:.2e} rad/s {STILL_TIMEOUT:?} after its motion \
                 ended (still is {STILL_SPEED_RAD_PER_S:.0e} rad/s)",
                arm.name()
            )));
        }
        clock.sleep(POLL);
    }
}

/// Stops `arm` on a stop request and says so.
fn stopped_on_request(arm: &dyn Arm) -> HalError {
    let _ = arm.stop();
    HalError::Interrupted(format!(
        "{}: stop requested; the arm was stopped",
        arm.name()
    ))
}
