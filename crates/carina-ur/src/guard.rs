//! The cut speed cap: while the cautery is on, the tool may not move faster than the cut
//! speed (2 mm/s in the paper). Complements the hal guards, which cap every motion.

use carina_core::{ForwardKinematics, JointLimits, JointState, Trajectory};
use carina_hal::{Arm, Cautery, MotionId, MotionStatus, Result};
use std::sync::Arc;

/// Refuses a trajectory whose tool speed exceeds `max_cut_speed_m_per_s` while the cautery
/// reports a non-zero power.
pub struct CutSpeedGuard<A, K> {
    inner: A,
    kinematics: K,
    cautery: Arc<dyn Cautery>,
    max_cut_speed_m_per_s: f64,
}

impl<A: Arm, K: ForwardKinematics> CutSpeedGuard<A, K> {
    /// Guards `inner`; `kinematics` maps joints to `base_from_tcp`.
    pub fn new(
        inner: A,
        kinematics: K,
        cautery: Arc<dyn Cautery>,
        max_cut_speed_m_per_s: f64,
    ) -> Self {
        Self {
            inner,
            kinematics,
            cautery,
            max_cut_speed_m_per_s,
        }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// Checks a trajectory against the cut speed (whatever the cautery state).
    pub fn check_cut_speed(&self, trajectory: &Trajectory) -> Result<()> {
        carina_hal::guard::check_tool_speed(
            &self.kinematics,
            trajectory,
            self.max_cut_speed_m_per_s,
        )
    }
}

impl<A: Arm, K: ForwardKinematics> Arm for CutSpeedGuard<A, K> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.inner.joint_limits()
    }
    fn joint_state(&self) -> Result<JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        if self.cautery.power_w()? > 0.0 {
            self.check_cut_speed(trajectory)?;
        }
        self.inner.send_trajectory(trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.inner.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        self.inner.stop()
    }
}
