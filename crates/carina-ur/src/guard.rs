//! The cut speed cap: while the cautery is on, the tool may not move faster than the cut
//! speed (2 mm/s in the paper). Complements the hal guards, which cap every motion.

use carina_core::{ForwardKinematics, JointLimits, JointState, Pose, Trajectory};
use carina_hal::{Arm, Cautery, HalError, MotionId, MotionStatus, Result};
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
        trajectory.validate(self.kinematics.dof())?;
        let tool = |q: &[f64]| -> Pose { self.kinematics.base_from_tcp(q) };
        for (s, w) in trajectory.points.windows(2).enumerate() {
            let a = tool(&w[0].positions_rad).translation.vector;
            let b = tool(&w[1].positions_rad).translation.vector;
            let speed = (b - a).norm() / (w[1].time_from_start_s - w[0].time_from_start_s);
            if speed > self.max_cut_speed_m_per_s * (1.0 + 1e-6) {
                return Err(HalError::ToolSpeed {
                    sample: s,
                    speed_m_per_s: speed,
                    limit_m_per_s: self.max_cut_speed_m_per_s,
                });
            }
        }
        Ok(())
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
