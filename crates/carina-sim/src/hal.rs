//! `carina-hal` implementations over a shared [`SimCell`].
//!
//! Every handle holds an `Arc<Mutex<SimCell>>`; the clock's `sleep` is the only thing that
//! advances time (whole physics steps), so a seeded run is deterministic.

use crate::cell::{ArmId, SimCell};
use carina_core::{JointLimits, JointState, Trajectory};
use carina_hal::{Arm, Cautery, Clock, Gripper, HalError, MotionId, MotionStatus, Result};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// The shared cell.
pub type SharedCell = Arc<Mutex<SimCell>>;

pub(crate) fn lock(cell: &SharedCell) -> MutexGuard<'_, SimCell> {
    // A poisoned lock means a panic elsewhere mid-step; the cell is still readable.
    cell.lock().unwrap_or_else(|e| e.into_inner())
}

/// One simulated arm.
#[derive(Clone)]
pub struct SimArm {
    cell: SharedCell,
    id: ArmId,
    limits: JointLimits,
}

impl SimArm {
    /// The arm `id` of `cell`.
    pub fn new(cell: SharedCell, id: ArmId) -> Self {
        let limits = lock(&cell).joint_limits(id).clone();
        Self { cell, id, limits }
    }

    /// Which arm.
    pub fn id(&self) -> ArmId {
        self.id
    }

    /// Clears a fault (like "unlock protective stop").
    pub fn clear_fault(&self) {
        lock(&self.cell).clear_fault(self.id);
    }

    /// The active fault, if any.
    pub fn fault(&self) -> Option<String> {
        lock(&self.cell).fault(self.id).map(str::to_string)
    }
}

impl Arm for SimArm {
    fn name(&self) -> &str {
        self.id.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.limits.clone()
    }
    fn joint_state(&self) -> Result<JointState> {
        Ok(lock(&self.cell).measured_state(self.id))
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        lock(&self.cell).send_trajectory(self.id, trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        lock(&self.cell).motion_status(self.id, id)
    }
    fn stop(&self) -> Result<()> {
        lock(&self.cell).stop(self.id);
        Ok(())
    }
}

/// The simulated electrocautery generator.
#[derive(Clone)]
pub struct SimCautery {
    cell: SharedCell,
}

impl SimCautery {
    /// The cautery of `cell`.
    pub fn new(cell: SharedCell) -> Self {
        Self { cell }
    }
}

impl Cautery for SimCautery {
    fn set_power_w(&self, power_w: f64) -> Result<()> {
        lock(&self.cell).set_power_w(power_w)
    }
    fn power_w(&self) -> Result<f64> {
        Ok(lock(&self.cell).power_w())
    }
}

/// The simulated gripper stage.
#[derive(Clone)]
pub struct SimGripper {
    cell: SharedCell,
}

impl SimGripper {
    /// The gripper of `cell`.
    pub fn new(cell: SharedCell) -> Self {
        Self { cell }
    }
}

impl Gripper for SimGripper {
    fn retract_m(&self, distance_m: f64) -> Result<()> {
        lock(&self.cell).retract_gripper(distance_m)
    }
    fn retraction_m(&self) -> Result<f64> {
        Ok(lock(&self.cell).gripper_retraction_m())
    }
}

/// The sim clock: physics time; `sleep` steps the physics.
#[derive(Clone)]
pub struct SimClock {
    cell: SharedCell,
}

impl SimClock {
    /// The clock of `cell`.
    pub fn new(cell: SharedCell) -> Self {
        Self { cell }
    }

    /// Steps the physics for at least `duration` (whole steps); the first step error, if any.
    pub fn advance(&self, duration: Duration) -> Result<()> {
        let mut cell = lock(&self.cell);
        let n = steps_for(duration, cell.dt_s());
        cell.step_n(n).map_err(HalError::from)
    }
}

/// Whole steps of `dt_s` whose total is at least `d` (in nanoseconds, so `now` read back as
/// a `Duration` never falls short of it).
pub fn steps_for(d: Duration, dt_s: f64) -> u64 {
    let dt_ns = dt_s * 1e9;
    ((d.as_nanos() as f64 + 1.0) / dt_ns).ceil() as u64
}

/// Sim time as a `Duration` (rounded up to the nanosecond).
pub fn sim_now(steps: u64, dt_s: f64) -> Duration {
    Duration::from_nanos((steps as f64 * dt_s * 1e9).ceil() as u64)
}

impl Clock for SimClock {
    fn now(&self) -> Duration {
        let cell = lock(&self.cell);
        sim_now(cell.steps(), cell.dt_s())
    }
    fn sleep(&self, duration: Duration) {
        // The trait cannot report errors; a failed step is recorded as a fault event by the
        // cell where possible, and the clock still advanced by the steps taken.
        let _ = self.advance(duration);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sleeping_never_falls_short() {
        let dt = 1.0 / 240.0;
        for ms in [1u64, 4, 5, 50, 333, 1000] {
            let d = Duration::from_millis(ms);
            let n = steps_for(d, dt);
            assert!(sim_now(n, dt) >= d, "{ms} ms");
            assert!(
                sim_now(n - 1, dt) < d + Duration::from_nanos(2),
                "{ms} ms overshoots"
            );
        }
        let (a, b) = (sim_now(7, dt), sim_now(19, dt));
        assert!(b - a >= Duration::from_secs_f64(12.0 * dt) - Duration::from_nanos(1));
    }
}
