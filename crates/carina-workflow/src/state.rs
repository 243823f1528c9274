//! The procedure's states.

use serde::{Deserialize, Serialize};

/// A stage of one resection cycle, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Capture an RGBD snapshot.
    Imaging,
    /// Detector boxes for the trachea and the tumor.
    Detection,
    /// The supervisor accepts the boxes, draws new ones or rejects.
    SegmentationReview,
    /// Box-prompted masks → masked depth → trachea and tumor clouds.
    Segmentation,
    /// The electrode held over the tumor, imaged, and its tip offset measured.
    ToolCheck,
    /// z = P(x, y) fitted to the trachea cloud.
    SurfaceFit,
    /// Cut path i and the prediction of path i + 1; the self-supervision RMSE.
    Planning,
    /// The supervisor approves the cut (or asks to re-image).
    CutReview,
    /// Home → above the cut start → the cut start, cautery off.
    ReachIn,
    /// The cut, left to right and retraced, cautery on.
    Resect,
    /// Straight up, then home, cautery off.
    Retract,
    /// The gripper tensions the tumor to expose the next cut.
    Tension,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 12] = [
        Stage::Imaging,
        Stage::Detection,
        Stage::SegmentationReview,
        Stage::Segmentation,
        Stage::ToolCheck,
        Stage::SurfaceFit,
        Stage::Planning,
        Stage::CutReview,
        Stage::ReachIn,
        Stage::Resect,
        Stage::Retract,
        Stage::Tension,
    ];

    /// The `snake_case` name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Imaging => "imaging",
            Stage::Detection => "detection",
            Stage::SegmentationReview => "segmentation_review",
            Stage::Segmentation => "segmentation",
            Stage::ToolCheck => "tool_check",
            Stage::SurfaceFit => "surface_fit",
            Stage::Planning => "planning",
            Stage::CutReview => "cut_review",
            Stage::ReachIn => "reach_in",
            Stage::Resect => "resect",
            Stage::Retract => "retract",
            Stage::Tension => "tension",
        }
    }

    /// True for the stages in which the arm moves (a fault there stops arm and cautery).
    pub fn moves(self) -> bool {
        matches!(
            self,
            Stage::ToolCheck | Stage::ReachIn | Stage::Resect | Stage::Retract
        )
    }
}

/// How the procedure ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Ended {
    /// Every planned cut was made.
    CutsDone,
    /// The detector found no tumor and the supervisor agreed: the tumor is detached.
    TumorDetached {
        /// The cycle in which no tumor was seen.
        cycle: u32,
    },
    /// The supervisor stopped the procedure (too many rejections in one cycle).
    Stopped {
        /// Cycle.
        cycle: u32,
        /// Stage.
        stage: Stage,
        /// The supervisor's last reason.
        reason: String,
    },
    /// A stage failed; the cautery was switched off and the arm stopped.
    Faulted {
        /// Cycle.
        cycle: u32,
        /// Stage.
        stage: Stage,
        /// The error.
        error: String,
    },
    /// A stop was requested from outside (SIGINT/SIGTERM, a stop button); the cautery was
    /// switched off and the arm stopped.
    Interrupted {
        /// Cycle.
        cycle: u32,
        /// Stage.
        stage: Stage,
    },
}

impl Ended {
    /// True when the procedure ran to its end (all cuts, or the tumor came off).
    pub fn is_complete(&self) -> bool {
        matches!(self, Ended::CutsDone | Ended::TumorDetached { .. })
    }
}
