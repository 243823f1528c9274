//! In-memory implementations of every trait: a manual clock, a kinematic arm that plays
//! trajectories back on that clock, a fixed-frame camera, a cautery and a gripper that
//! remember what they were told, and two supervisors.

use crate::checks::{check_power, check_retraction, check_start};
use crate::motion::MotionTracker;
use crate::supervisor::{CutReview, Decision, SegmentationReview, Supervisor};
use crate::traits::{Arm, Cautery, Clock, Gripper, MotionId, MotionStatus, RgbdCamera};
use crate::{HalError, Result};
use carina_core::{JointLimits, JointState, RgbdFrame, Trajectory};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A poisoned lock only means another thread panicked mid-update; the data are plain values.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A clock that only moves when slept on: deterministic time for tests and simulations.
#[derive(Debug, Default)]
pub struct ManualClock {
    now: Mutex<Duration>,
}

impl ManualClock {
    /// A clock at t = 0.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        *lock(&self.now)
    }
    fn sleep(&self, duration: Duration) {
        *lock(&self.now) += duration;
    }
}

struct ArmState {
    q_rad: Vec<f64>,
    /// Motions, started at clock times.
    motions: MotionTracker<Duration>,
}

/// A kinematic arm: it follows any accepted trajectory exactly, in clock time.
pub struct DummyArm {
    name: String,
    limits: JointLimits,
    clock: Arc<dyn Clock>,
    start_tolerance_rad: f64,
    state: Mutex<ArmState>,
}

impl DummyArm {
    /// An arm at `q_rad` with the given limits, timed by `clock`.
    pub fn new(
        name: &str,
        limits: JointLimits,
        q_rad: Vec<f64>,
        clock: Arc<dyn Clock>,
    ) -> Result<Self> {
        limits.validate()?;
        if q_rad.len() != limits.dof() {
            return Err(HalError::InvalidCommand(format!(
                "{name}: {} initial joints for a {}-joint arm",
                q_rad.len(),
                limits.dof()
            )));
        }
        Ok(Self {
            name: name.to_string(),
            limits,
            clock,
            start_tolerance_rad: 1e-3,
            state: Mutex::new(ArmState {
                q_rad,
                motions: MotionTracker::new(),
            }),
        })
    }

    /// Advances the playing motion to the clock's time.
    fn update(&self, st: &mut ArmState) {
        let now = self.clock.now();
        if let Some(m) = st.motions.running_mut() {
            let t = (now - m.start).as_secs_f64();
            let duration = m.trajectory.duration_s();
            if let Some(q) = m.trajectory.sample_positions(t) {
                st.q_rad = q;
            }
            m.status = if t >= duration {
                MotionStatus::Succeeded
            } else {
                MotionStatus::Running {
                    progress: if duration > 0.0 { t / duration } else { 1.0 },
                }
            };
        }
    }
}

impl Arm for DummyArm {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_limits(&self) -> JointLimits {
        self.limits.clone()
    }
    fn joint_state(&self) -> Result<JointState> {
        let mut st = lock(&self.state);
        self.update(&mut st);
        Ok(JointState::at_rest(
            st.q_rad.clone(),
            self.clock.now().as_secs_f64(),
        ))
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        trajectory.validate(self.limits.dof())?;
        let mut st = lock(&self.state);
        self.update(&mut st);
        check_start(
            &self.limits,
            trajectory,
            &st.q_rad,
            self.start_tolerance_rad,
        )?;
        Ok(st.motions.start(trajectory.clone(), self.clock.now()))
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        let mut st = lock(&self.state);
        self.update(&mut st);
        st.motions.arm_status(id)
    }
    fn stop(&self) -> Result<()> {
        let mut st = lock(&self.state);
        self.update(&mut st);
        st.motions.end(MotionStatus::Stopped);
        Ok(())
    }
}

/// A camera that returns the same frame on every capture (time-stamped by the clock).
pub struct DummyCamera {
    frame: RgbdFrame,
    clock: Arc<dyn Clock>,
}

impl DummyCamera {
    /// A camera returning `frame`.
    pub fn new(frame: RgbdFrame, clock: Arc<dyn Clock>) -> Self {
        Self { frame, clock }
    }
}

impl RgbdCamera for DummyCamera {
    fn capture(&self) -> Result<RgbdFrame> {
        let mut f = self.frame.clone();
        f.timestamp_s = self.clock.now().as_secs_f64();
        Ok(f)
    }
}

/// A cautery that stores the commanded power; refuses values outside `[0, max_power_w]`.
#[derive(Debug)]
pub struct DummyCautery {
    max_power_w: f64,
    power_w: Mutex<f64>,
}

impl DummyCautery {
    /// A generator with the given maximum output (W), initially off.
    pub fn new(max_power_w: f64) -> Self {
        Self {
            max_power_w,
            power_w: Mutex::new(0.0),
        }
    }
}

impl Cautery for DummyCautery {
    fn set_power_w(&self, power_w: f64) -> Result<()> {
        check_power(power_w, self.max_power_w)?;
        *lock(&self.power_w) = power_w;
        Ok(())
    }
    fn power_w(&self) -> Result<f64> {
        Ok(*lock(&self.power_w))
    }
}

/// A gripper with a travel range `[0, max_retraction_m]`.
#[derive(Debug)]
pub struct DummyGripper {
    max_retraction_m: f64,
    retraction_m: Mutex<f64>,
}

impl DummyGripper {
    /// A gripper with the given travel (m).
    pub fn new(max_retraction_m: f64) -> Self {
        Self {
            max_retraction_m,
            retraction_m: Mutex::new(0.0),
        }
    }
}

impl Gripper for DummyGripper {
    fn retract_m(&self, distance_m: f64) -> Result<()> {
        let mut r = lock(&self.retraction_m);
        *r = check_retraction(*r, distance_m, self.max_retraction_m)?;
        Ok(())
    }
    fn retraction_m(&self) -> Result<f64> {
        Ok(*lock(&self.retraction_m))
    }
}

/// Approves everything (for tests of the mechanics, not of the judgement).
#[derive(Debug, Default)]
pub struct ApproveAll;

impl Supervisor for ApproveAll {
    fn review_segmentation(&self, _: &SegmentationReview<'_>) -> Decision {
        Decision::Approve
    }
    fn review_cut(&self, _: &CutReview<'_>) -> Decision {
        Decision::Approve
    }
}

/// Answers from a script of decisions; rejects once the script runs out.
#[derive(Debug, Default)]
pub struct ScriptedSupervisor {
    answers: Mutex<VecDeque<Decision>>,
}

impl ScriptedSupervisor {
    /// A supervisor giving `answers` in order (segmentation and cut reviews share the queue).
    pub fn new(answers: impl IntoIterator<Item = Decision>) -> Self {
        Self {
            answers: Mutex::new(answers.into_iter().collect()),
        }
    }
    fn next(&self) -> Decision {
        lock(&self.answers).pop_front().unwrap_or(Decision::Reject {
            reason: "supervisor script exhausted".into(),
        })
    }
}

impl Supervisor for ScriptedSupervisor {
    fn review_segmentation(&self, _: &SegmentationReview<'_>) -> Decision {
        self.next()
    }
    fn review_cut(&self, _: &CutReview<'_>) -> Decision {
        self.next()
    }
}
