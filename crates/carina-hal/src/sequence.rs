//! Scripted sequences written only against the hal traits, so the same code drives the
//! simulated cell, the real cell and the dummies.
//!
//! [`run_motion`] sends a trajectory and waits (on the backend's clock) until it ends;
//! [`run_scripted_cuts`] runs the open-loop procedure *capture → reach-in → cut with the
//! cautery on → retract home* once per planned cut. Any error switches the cautery off and
//! stops the arm before it is returned.

use crate::traits::{Arm, Cautery, Clock, MotionStatus, RgbdCamera};
use crate::{HalError, Result, safety};
use carina_core::{RgbdFrame, Trajectory};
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
    let id = arm.send_trajectory(trajectory)?;
    let budget = Duration::from_secs_f64(trajectory.duration_s()) + margin;
    let start = clock.now();
    loop {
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

/// One planned cut: approach from home to the cut start, the cut itself (cautery on), and the
/// way back home. Each trajectory must start where the previous one ends.
#[derive(Debug, Clone)]
pub struct CutPlan {
    /// Home → cut start (cautery off).
    pub reach_in: Trajectory,
    /// The cut (cautery on at `power_w`).
    pub cut: Trajectory,
    /// Cut end → home (cautery off).
    pub retract: Trajectory,
    /// Cautery power during the cut (W).
    pub power_w: f64,
}

/// What one cycle observed.
#[derive(Debug, Clone)]
pub struct CycleReport {
    /// The capture taken before the cut.
    pub frame: RgbdFrame,
    /// Joints at the cut start.
    pub q_cut_start_rad: Vec<f64>,
    /// Joints at the cut end.
    pub q_cut_end_rad: Vec<f64>,
    /// Joints back home.
    pub q_home_rad: Vec<f64>,
    /// Clock time the cautery was on (s).
    pub energized_s: f64,
}

/// The devices a sequence drives.
#[derive(Clone, Copy)]
pub struct Devices<'a> {
    /// The cautery arm.
    pub arm: &'a dyn Arm,
    /// The cautery.
    pub cautery: &'a dyn Cautery,
    /// The camera.
    pub camera: &'a dyn RgbdCamera,
    /// The backend's clock.
    pub clock: &'a dyn Clock,
}

/// Runs the plans in order; `on_cycle` sees each cycle's report as it completes (e.g. to
/// write captures or retract the gripper) and may abort by returning an error.
pub fn run_scripted_cuts(
    dev: Devices<'_>,
    plans: &[CutPlan],
    margin: Duration,
    mut on_cycle: impl FnMut(usize, &CycleReport) -> Result<()>,
) -> Result<Vec<CycleReport>> {
    let mut reports = Vec::with_capacity(plans.len());
    for (i, plan) in plans.iter().enumerate() {
        let report = safety::guarded(dev.cautery, &[dev.arm], || {
            let frame = dev.camera.capture()?;
            let q_cut_start_rad = run_motion(dev.arm, dev.clock, &plan.reach_in, margin)?;
            dev.cautery.set_power_w(plan.power_w)?;
            let t_on = dev.clock.now();
            let q_cut_end_rad = run_motion(dev.arm, dev.clock, &plan.cut, margin)?;
            dev.cautery.set_power_w(0.0)?;
            let energized_s = (dev.clock.now() - t_on).as_secs_f64();
            let q_home_rad = run_motion(dev.arm, dev.clock, &plan.retract, margin)?;
            let report = CycleReport {
                frame,
                q_cut_start_rad,
                q_cut_end_rad,
                q_home_rad,
                energized_s,
            };
            on_cycle(i, &report)?;
            Ok(report)
        })?;
        reports.push(report);
    }
    Ok(reports)
}
