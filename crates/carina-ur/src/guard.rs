//! The cut speed cap: while the cautery is on, the tool may not move faster than the cut
//! speed (2 mm/s in the paper). Complements the hal guards, which cap every motion.

use carina_core::{ForwardKinematics, Trajectory};
use carina_hal::guard::{Guarded, TrajectoryCheck, check_tool_speed};
use carina_hal::{Arm, Cautery, Result};
use std::sync::Arc;

/// Refuses a trajectory whose tool speed exceeds `max_cut_speed_m_per_s` while the cautery
/// reports a non-zero power.
pub type CutSpeedGuard<A, K> = Guarded<A, CutSpeedCheck<K>>;

/// The rule of [`CutSpeedGuard`].
pub struct CutSpeedCheck<K> {
    kinematics: K,
    cautery: Arc<dyn Cautery>,
    max_cut_speed_m_per_s: f64,
}

/// Guards `inner` with the cut speed cap; `kinematics` maps joints to `base_from_tcp`.
pub fn cut_speed_guard<A: Arm, K: ForwardKinematics>(
    inner: A,
    kinematics: K,
    cautery: Arc<dyn Cautery>,
    max_cut_speed_m_per_s: f64,
) -> CutSpeedGuard<A, K> {
    Guarded::from_parts(
        inner,
        CutSpeedCheck {
            kinematics,
            cautery,
            max_cut_speed_m_per_s,
        },
    )
}

impl<K: ForwardKinematics> CutSpeedCheck<K> {
    /// Checks a trajectory against the cut speed (whatever the cautery state).
    pub fn check_cut_speed(&self, trajectory: &Trajectory) -> Result<()> {
        check_tool_speed(&self.kinematics, trajectory, self.max_cut_speed_m_per_s)
    }
}

impl<K: ForwardKinematics> TrajectoryCheck for CutSpeedCheck<K> {
    fn check(&self, trajectory: &Trajectory) -> Result<()> {
        if self.cautery.power_w()? > 0.0 {
            self.check_cut_speed(trajectory)?;
        }
        Ok(())
    }
}
