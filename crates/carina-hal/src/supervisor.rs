//! The supervisor: the person (or simulated expert) who approves segmentations and cuts.

pub use carina_core::detection::{DetectionClass, LabeledBox, PerceptionFlag};
use carina_core::{CutPath, RgbdFrame};
use serde::{Deserialize, Serialize};

/// What the supervisor is shown before the segmentation is used: the detector's boxes, and the
/// flags of the boxes and of their masks (the workflow segments the detector's boxes first).
#[derive(Debug, Clone, Copy)]
pub struct SegmentationReview<'a> {
    /// Resection cycle (0-based).
    pub cycle: u32,
    /// The captured frame.
    pub frame: &'a RgbdFrame,
    /// The detector's boxes.
    pub detections: &'a [LabeledBox],
    /// Detections below this score need the supervisor.
    pub score_threshold: f64,
    /// What the checks of the detections and of their masks point out (empty: nothing).
    pub flags: &'a [PerceptionFlag],
}

/// What the supervisor is shown before a cut.
#[derive(Debug, Clone, Copy)]
pub struct CutReview<'a> {
    /// Resection cycle (0-based).
    pub cycle: u32,
    /// The planned path.
    pub path: &'a CutPath,
    /// RMSE between this path as predicted last cycle and as planned now (m).
    pub self_supervision_rmse_m: Option<f64>,
    /// Below this RMSE the cut may be approved automatically (m).
    pub threshold_m: f64,
    /// RMS distance of the previous cut, re-imaged on this snapshot, from the kerf surface it
    /// was planned to leave (m); none in cycle 0 or where too little of it was seen.
    pub executed_cut_rmse_m: Option<f64>,
    /// At or above this executed-cut RMSE the previous cut is flagged (m).
    pub executed_cut_threshold_m: f64,
}

/// What the supervisor is shown after a tool check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolCheckReview {
    /// Resection cycle (0-based).
    pub cycle: u32,
    /// Tip seen minus tip believed (world, m).
    pub offset_world_m: [f64; 3],
    /// One standard deviation of each component (m).
    pub sigma_world_m: [f64; 3],
    /// Tool points the estimate rests on.
    pub points: usize,
    /// Above this offset length a person must decide (m).
    pub limit_m: f64,
    /// Whether the workflow will correct the following paths by the offset.
    pub correcting: bool,
}

impl ToolCheckReview {
    /// Length of the offset (m).
    pub fn offset_norm_m(&self) -> f64 {
        self.offset_world_m
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    }

    /// True when the offset is longer than the limit.
    pub fn over_limit(&self) -> bool {
        self.offset_norm_m() > self.limit_m
    }

    /// One line for a person: the offset, its uncertainty and the limit.
    pub fn describe(&self) -> String {
        let [x, y, z] = self.offset_world_m.map(|v| v * 1e3);
        let [sx, sy, sz] = self.sigma_world_m.map(|v| v * 1e3);
        format!(
            "cycle {}: tool tip seen ({x:+.2}, {y:+.2}, {z:+.2}) mm from where the cell puts it (|d| = {:.2} mm, σ = ({sx:.2}, {sy:.2}, {sz:.2}) mm, {} points; limit {:.2} mm){}",
            self.cycle,
            self.offset_norm_m() * 1e3,
            self.points,
            self.limit_m * 1e3,
            if self.correcting {
                "; the following paths are corrected by it"
            } else {
                "; correction is off"
            }
        )
    }
}

/// The supervisor's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Decision {
    /// Go ahead as proposed.
    Approve,
    /// Use these boxes instead of the detector's.
    ReplaceBoxes(Vec<LabeledBox>),
    /// Do not proceed.
    Reject {
        /// Why.
        reason: String,
    },
}

/// The supervisor interface.
pub trait Supervisor: Send + Sync {
    /// Reviews the detections of one cycle.
    fn review_segmentation(&self, review: &SegmentationReview<'_>) -> Decision;
    /// Reviews a planned cut.
    fn review_cut(&self, review: &CutReview<'_>) -> Decision;
    /// Reviews a tool check. By default an offset within the limit goes ahead and a longer
    /// one stops the procedure: only a person (who overrides this) may go on past it.
    fn review_tool_check(&self, review: &ToolCheckReview) -> Decision {
        if review.over_limit() {
            Decision::Reject {
                reason: format!("tool offset over the limit: {}", review.describe()),
            }
        } else {
            Decision::Approve
        }
    }
}
