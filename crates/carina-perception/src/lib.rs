//! `carina-perception`: detector + box-prompted segmenter behind traits, their ONNX
//! implementations, mask → depth → pinhole projection and trachea-minus-tumor clouds, IoU, and
//! the failure flags raised to the supervisor.
//!
//! The paper's pipeline is Faster R-CNN (boxes + scores) prompting SAM (masks). Here:
//! - **detector** ([`onnx::OnnxPerception`]): one small per-pixel CNN (`training/train.py`)
//!   whose class-probability map gives the boxes and scores ([`ClassMap::detect`]) and the
//!   gripper's box ([`Detector::gripper_box`]). It is not a two-stage detector yet;
//! - **segmenter** ([`onnx::OnnxPromptSegmenter`]): genuinely box-prompted. The crop around
//!   the prompt box, at the frame's own resolution, and the box go in; the object's mask over
//!   the crop and a predicted IoU (its quality score) come out (`training/segmenter.py`,
//!   trained with jittered boxes, so a loose or shifted box still gives the whole object). A
//!   box drawn by the supervisor can add pixels as well as remove them;
//! - the first stand-in segmenter, the class map cut to the box ([`ClassMap::segment_in_box`]),
//!   stays for comparison.
//!
//! Gripper and tool pixels are classes of their own, so they never enter the trachea mask;
//! where a segmenter puts them there anyway, [`segmentation_flags`] says so.
//!
//! # Char policy
//!
//! Char (tissue the electrocautery burnt) is **a class of its own, neither tumor nor trachea**.
//! The paper reports char detected as tumor as a segmentation fault, and after the last cut the
//! char is the cut surface left on the goal, not tumor still to remove. One policy holds
//! everywhere the question arises:
//! - labels: the camera renders char voxels with their own label id ([`carina_core::label`]);
//! - training and evaluation: the class-map model learns char as its own class, the
//!   segmenter's tumor target is the tumor label only, and the test sets' tumor masks are
//!   label 2 only (`models/README.md`);
//! - segmentation and planning: the tumor mask holds tumor-class pixels only, so the planner's
//!   tumor cloud never holds char;
//! - ground truth in a simulated trial: the true tumor mask and box, which the simulated expert
//!   draws and the trial scores IoU against, are the tumor label only (`carina-trial`).

mod classmap;
mod error;
mod flags;
mod geometry;
pub mod onnx;
mod tool;

pub use classmap::{ClassMap, KEEP_FRACTION, MIN_AREA_FRACTION, class_id, class_of};
pub use error::{PerceptionError, Result};
pub use flags::{
    MAX_GRIPPER_IN_TRACHEA_FRACTION, MAX_TUMOR_AREA_GROWTH, MAX_TUMOR_OUTSIDE_FRACTION,
    MIN_SEGMENTER_QUALITY, MIN_VALID_DEPTH_FRACTION, perception_flags, segmentation_flags,
};
pub use geometry::{box_iou, mask_box, mask_iou, mask_minus, masked_cloud};
pub use tool::{MIN_TOOL_BRIGHTNESS, TOOL_CHROMA_TOLERANCE, tool_color_mask, tool_points};

use carina_core::{Box2, DetectionClass, LabeledBox, Mask, PointCloud, RgbdFrame};

/// Path of the shipped model relative to the workspace root.
pub const DEFAULT_MODEL: &str = "models/carina_seg_cnn.onnx";
/// Path of the shipped box-prompted segmenter ([`onnx::OnnxPromptSegmenter`]) relative to the
/// workspace root.
pub const PROMPT_SEGMENTER_MODEL: &str = "models/carina_prompt_seg.onnx";
/// Path of the nearest-mean colour baseline (same interface) relative to the workspace root.
pub const BASELINE_MODEL: &str = "models/baseline_color.onnx";

/// Finds the trachea and the tumor in a frame.
pub trait Detector: Send + Sync {
    /// Boxes for the classes found in the frame (at most one per class), scores in [0, 1].
    fn detect(&self, frame: &RgbdFrame) -> Result<Vec<LabeledBox>>;

    /// The box of the gripper jaws, for a detector with a gripper class; the default has none.
    fn gripper_box(&self, _frame: &RgbdFrame) -> Result<Option<Box2>> {
        Ok(None)
    }
}

/// Segments one class inside a prompt box.
pub trait Segmenter: Send + Sync {
    /// Mask (frame resolution) of `prompt.class` prompted by `prompt.bbox`.
    fn segment(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> Result<Mask>;

    /// The mask and, for a segmenter that predicts one, its quality score: the IoU it expects
    /// the mask to have with the truth, in [0, 1]. The default has no score.
    fn segment_with_quality(
        &self,
        frame: &RgbdFrame,
        prompt: &LabeledBox,
    ) -> Result<(Mask, Option<f64>)> {
        Ok((self.segment(frame, prompt)?, None))
    }

    /// The gripper's mask prompted by its box, for a segmenter that segments the gripper; the
    /// default does not. (The gripper is no [`DetectionClass`]: it is never resected, only
    /// kept out of the trachea mask.)
    fn segment_gripper(&self, _frame: &RgbdFrame, _bbox: &Box2) -> Result<Option<Mask>> {
        Ok(None)
    }
}

/// Masks and world-frame clouds of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// Trachea mask as the segmenter returned it (frame resolution).
    pub trachea_mask: Mask,
    /// Tumor mask (frame resolution).
    pub tumor_mask: Mask,
    /// The segmenter's quality score of the trachea mask, if it gives one.
    pub trachea_quality: Option<f64>,
    /// The segmenter's quality score of the tumor mask, if it gives one.
    pub tumor_quality: Option<f64>,
    /// Trachea minus tumor, world frame (frame.world_from_camera), valid depth only, unorganized.
    pub trachea_cloud_in_world: PointCloud,
    /// Tumor, world frame, valid depth only, unorganized.
    pub tumor_cloud_in_world: PointCloud,
}

/// The highest-scoring box of `class` (first one on ties), if any.
pub(crate) fn best_box(boxes: &[LabeledBox], class: DetectionClass) -> Option<&LabeledBox> {
    boxes.iter().filter(|b| b.class == class).fold(
        None,
        |best: Option<&LabeledBox>, b| match best {
            Some(a) if a.score >= b.score => Some(a),
            _ => Some(b),
        },
    )
}

/// [`best_box`], or an error naming the missing class.
fn required_box(boxes: &[LabeledBox], class: DetectionClass) -> Result<&LabeledBox> {
    best_box(boxes, class).ok_or(PerceptionError::MissingClass {
        class,
        given: boxes.len(),
    })
}

/// Segments with one trachea and one tumor box (the highest-scoring of each class when several
/// are given; an error naming the missing class otherwise). The trachea cloud holds the trachea
/// pixels that are not tumor pixels, so the two clouds never share a pixel.
pub fn segment_frame(
    segmenter: &dyn Segmenter,
    frame: &RgbdFrame,
    boxes: &[LabeledBox],
) -> Result<Segmentation> {
    segment_frame_excluding(segmenter, frame, boxes, None)
}

/// [`segment_frame`], with the pixels of `exclude` (the gripper's, say, which never belong to
/// the wall) also kept out of the trachea cloud; the masks are as the segmenter returned them.
pub fn segment_frame_excluding(
    segmenter: &dyn Segmenter,
    frame: &RgbdFrame,
    boxes: &[LabeledBox],
    exclude: Option<&Mask>,
) -> Result<Segmentation> {
    let trachea_box = required_box(boxes, DetectionClass::Trachea)?;
    let tumor_box = required_box(boxes, DetectionClass::Tumor)?;
    let (trachea_mask, trachea_quality) = segmenter.segment_with_quality(frame, trachea_box)?;
    let (tumor_mask, tumor_quality) = segmenter.segment_with_quality(frame, tumor_box)?;
    geometry::check_mask_size(frame, &trachea_mask, "segmenter trachea mask")?;
    geometry::check_mask_size(frame, &tumor_mask, "segmenter tumor mask")?;
    let mut wall = mask_minus(&trachea_mask, &tumor_mask)?;
    if let Some(exclude) = exclude {
        geometry::check_mask_size(frame, exclude, "excluded mask")?;
        wall = mask_minus(&wall, exclude)?;
    }
    Ok(Segmentation {
        trachea_cloud_in_world: masked_cloud(frame, &wall)?,
        tumor_cloud_in_world: masked_cloud(frame, &tumor_mask)?,
        trachea_mask,
        tumor_mask,
        trachea_quality,
        tumor_quality,
    })
}

#[cfg(test)]
mod tests;
