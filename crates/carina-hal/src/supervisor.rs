//! The supervisor: the person (or simulated expert) who approves segmentations and cuts.

pub use carina_core::detection::{DetectionClass, LabeledBox};
use carina_core::{CutPath, RgbdFrame};
use serde::{Deserialize, Serialize};

/// What the supervisor is shown before segmentation.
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
}
