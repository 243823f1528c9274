//! Cut paths: the tool-tip poses the cautery follows across the tumor.

use crate::{CoreError, Frame, Pose, Result};
use serde::{Deserialize, Serialize};

/// A cut path: tool-tip poses (z axis = electrode axis) in a frame, traversed at a constant
/// tool speed with the cautery energized.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutPath {
    /// The frame the poses are expressed in.
    pub frame: Frame,
    /// Tool-tip poses along the path, in traversal order.
    pub frame_from_tip: Vec<Pose>,
    /// Tool speed along the path (m/s).
    pub speed_m_per_s: f64,
    /// Cautery power while traversing (W).
    pub power_w: f64,
}

impl CutPath {
    /// Polyline length of the tip positions (m).
    pub fn length_m(&self) -> f64 {
        self.frame_from_tip
            .windows(2)
            .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
            .sum()
    }

    /// Checks the path: at least two poses, positive speed, non-negative power.
    pub fn validate(&self) -> Result<()> {
        if self.frame_from_tip.len() < 2 {
            return Err(CoreError::invalid(
                "CutPath",
                "frame_from_tip",
                "needs at least two poses",
            ));
        }
        if !(self.speed_m_per_s.is_finite() && self.speed_m_per_s > 0.0) {
            return Err(CoreError::invalid(
                "CutPath",
                "speed_m_per_s",
                "must be > 0",
            ));
        }
        if !(self.power_w.is_finite() && self.power_w >= 0.0) {
            return Err(CoreError::invalid("CutPath", "power_w", "must be ≥ 0"));
        }
        Ok(())
    }
}
