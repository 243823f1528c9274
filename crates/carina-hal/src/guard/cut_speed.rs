//! The cut-speed rule: while the cautery is on, the tool may not move faster than the cut
//! speed (2 mm/s in the paper). It complements the workspace rule's tool speed cap, which
//! applies to every motion.

use super::{Guarded, TrajectoryCheck, check_tool_speed};
use crate::Result;
use crate::traits::{Arm, Cautery};
use carina_core::{ForwardKinematics, Trajectory};
use std::sync::Arc;

/// Refuses a trajectory whose tool speed exceeds the cut speed cap while the cautery reports
/// a non-zero power.
pub type CutSpeedGuard<A, K> = Guarded<A, CutSpeedCheck<K>>;

/// The cap of a [`CutSpeedGuard`]: which cautery, and the tool speed while it is on.
#[derive(Clone)]
pub struct CutSpeedLimit {
    /// The cautery whose reported power arms the cap.
    pub cautery: Arc<dyn Cautery>,
    /// Tool speed cap while it is on (m/s).
    pub max_cut_speed_m_per_s: f64,
}

/// The rule of [`CutSpeedGuard`]; without a limit it accepts everything.
pub struct CutSpeedCheck<K> {
    kinematics: K,
    limit: Option<CutSpeedLimit>,
}

impl<A: Arm, K: ForwardKinematics> CutSpeedGuard<A, K> {
    /// Guards `inner` with the cut speed cap (`None`: no cap); `kinematics` maps joints to
    /// `base_from_tcp`.
    pub fn new(inner: A, kinematics: K, limit: Option<CutSpeedLimit>) -> Self {
        Self::from_parts(inner, CutSpeedCheck { kinematics, limit })
    }
}

impl<K: ForwardKinematics> CutSpeedCheck<K> {
    /// The cap, if any.
    pub fn limit(&self) -> Option<&CutSpeedLimit> {
        self.limit.as_ref()
    }

    /// Checks a trajectory against the cut speed, whatever the cautery state (Ok without a
    /// cap).
    pub fn check_cut_speed(&self, trajectory: &Trajectory) -> Result<()> {
        match &self.limit {
            Some(l) => check_tool_speed(&self.kinematics, trajectory, l.max_cut_speed_m_per_s),
            None => Ok(()),
        }
    }
}

impl<K: ForwardKinematics> TrajectoryCheck for CutSpeedCheck<K> {
    fn check(&self, trajectory: &Trajectory) -> Result<()> {
        if let Some(l) = &self.limit
            && l.cautery.power_w()? > 0.0
        {
            self.check_cut_speed(trajectory)?;
        }
        Ok(())
    }
}
