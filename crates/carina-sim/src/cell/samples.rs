//! The cell's configuration sampled at a fixed rate of sim time, for a recording to draw the
//! robots from (the physics steps at 240 Hz; a viewer needs a few tens of frames a second).

use super::{ArmId, SimCell};
use carina_core::CellPose;

/// One sample of the cell's true configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSample {
    /// Sim time (s).
    pub time_s: f64,
    /// The actual joint positions and the actual electrode tip ([`SimCell::tip_world`],
    /// bending included).
    pub pose: CellPose,
}

/// Samples kept since the last [`SimCell::take_samples`].
#[derive(Debug, Clone)]
pub(crate) struct SampleTrack {
    every_steps: u64,
    samples: Vec<CellSample>,
}

impl SimCell {
    /// Samples the configuration every `1 / rate_hz` s of sim time (rounded to whole steps;
    /// at least one step) from now on; `None` stops and drops what was kept.
    pub fn record_samples(&mut self, rate_hz: Option<f64>) {
        self.samples = rate_hz.filter(|r| *r > 0.0).map(|r| SampleTrack {
            every_steps: ((1.0 / (r * self.dt_s)).round() as u64).max(1),
            samples: Vec::new(),
        });
        self.push_sample_if_due(true);
    }

    /// The samples kept since the last call, oldest first.
    pub fn take_samples(&mut self) -> Vec<CellSample> {
        self.samples
            .as_mut()
            .map(|t| std::mem::take(&mut t.samples))
            .unwrap_or_default()
    }

    /// Keeps a sample when sampling is on and this step is on the rate (or `now`).
    pub(crate) fn push_sample_if_due(&mut self, now: bool) {
        let Some(every) = self.samples.as_ref().map(|t| t.every_steps) else {
            return;
        };
        if !now && !self.step.is_multiple_of(every) {
            return;
        }
        let s = CellSample {
            time_s: self.time_s(),
            pose: CellPose {
                ur10e_q_rad: self.actual_q(ArmId::Ur10e).to_vec(),
                ur5_q_rad: self.actual_q(ArmId::Ur5).to_vec(),
                world_from_tool_tip: self.tip_world(),
                gripper_q_m: self.gripper_q_m,
            },
        };
        if let Some(t) = self.samples.as_mut() {
            t.samples.push(s);
        }
    }
}
