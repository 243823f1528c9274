//! Detections: a class and a scored box in the image.

use crate::Box2;
use serde::{Deserialize, Serialize};

/// Detection classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectionClass {
    /// The trachea.
    Trachea,
    /// The tumor.
    Tumor,
}

/// A box with its class and detector score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabeledBox {
    /// Class.
    pub class: DetectionClass,
    /// Box in pixels.
    pub bbox: Box2,
    /// Detector score in [0, 1] (1 for a box the supervisor drew).
    pub score: f64,
}

/// Something about a snapshot's detections a person should look at before they are used,
/// raised to the supervisor with the segmentation review (`carina_perception::flags` computes
/// them). A flag informs the review; what to do about it is the supervisor's decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "flag", rename_all = "snake_case")]
pub enum PerceptionFlag {
    /// The detector found no trachea: nothing to fit the goal surface to.
    NoTrachea,
    /// Too few pixels of the trachea box hold a depth point.
    LowValidDepth {
        /// Share of the trachea box's pixels with a depth point.
        valid_fraction: f64,
        /// The least share that raises no flag.
        min_fraction: f64,
    },
    /// Part of the tumor box lies outside the trachea box (the tumor grows inside the airway).
    TumorOutsideTrachea {
        /// Share of the tumor box's area outside the trachea box.
        outside_fraction: f64,
        /// The largest share that raises no flag.
        max_fraction: f64,
    },
    /// The tumor box grew between cycles (resection only takes tumor away).
    TumorAreaJump {
        /// This snapshot's tumor box area over the one the last cycle used.
        ratio: f64,
        /// The largest growth factor that raises no flag.
        max_growth: f64,
    },
    /// Pixels the detector sees as gripper lie inside the trachea mask (the paper's fault: the
    /// wall fit would take the jaws for tissue).
    GripperInTrachea {
        /// Share of the gripper's pixels that lie inside the trachea mask.
        fraction: f64,
        /// The largest share that raises no flag.
        max_fraction: f64,
    },
    /// The segmenter's own quality score of a mask is low.
    LowSegmenterQuality {
        /// The class whose mask it is.
        class: DetectionClass,
        /// The segmenter's predicted IoU of the mask.
        predicted_iou: f64,
        /// The least predicted IoU that raises no flag.
        min_iou: f64,
    },
}

impl PerceptionFlag {
    /// A short name (`no_trachea`, `low_valid_depth`, …), as in `cycles.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::NoTrachea => "no_trachea",
            Self::LowValidDepth { .. } => "low_valid_depth",
            Self::TumorOutsideTrachea { .. } => "tumor_outside_trachea",
            Self::TumorAreaJump { .. } => "tumor_area_jump",
            Self::GripperInTrachea { .. } => "gripper_in_trachea",
            Self::LowSegmenterQuality { .. } => "low_segmenter_quality",
        }
    }

    /// One line for a person.
    pub fn describe(&self) -> String {
        match self {
            Self::NoTrachea => "no trachea detected".into(),
            Self::LowValidDepth {
                valid_fraction,
                min_fraction,
            } => format!(
                "only {:.0} % of the trachea box has depth (at least {:.0} % expected)",
                valid_fraction * 100.0,
                min_fraction * 100.0
            ),
            Self::TumorOutsideTrachea {
                outside_fraction,
                max_fraction,
            } => format!(
                "{:.0} % of the tumor box lies outside the trachea box (at most {:.0} % expected)",
                outside_fraction * 100.0,
                max_fraction * 100.0
            ),
            Self::TumorAreaJump { ratio, max_growth } => format!(
                "tumor box area ×{ratio:.2} since the last cycle (resection only shrinks it; at most ×{max_growth:.1} expected)"
            ),
            Self::GripperInTrachea {
                fraction,
                max_fraction,
            } => format!(
                "{:.0} % of the gripper lies inside the trachea mask (at most {:.0} % expected)",
                fraction * 100.0,
                max_fraction * 100.0
            ),
            Self::LowSegmenterQuality {
                class,
                predicted_iou,
                min_iou,
            } => format!(
                "the segmenter rates its {class:?} mask at IoU {predicted_iou:.2} (at least {min_iou:.2} expected)"
            ),
        }
    }
}
