//! The simulated expert supervisor: what a careful person at the console would decide, judged
//! against the simulation's ground truth.
//!
//! * Segmentation: a class is accepted when the detector's box scores at least the scene's
//!   threshold and overlaps the true box with IoU ≥ [`BOX_IOU_ACCEPT`]; otherwise the expert
//!   draws the true boxes (as the paper's supervisor did in 5 of 27 steps). No tumor in view and
//!   none detected is accepted as "detached".
//! * Cut: approved when the self-supervision RMSE is under the threshold; above it the expert
//!   checks the path against the true trachea surface + offset and rejects (re-image) if any tool
//!   position is more than [`PATH_TOLERANCE_M`] off.

use super::truth::{LabeledCamera, heights_above_goal_m};
use carina_core::{DetectionClass, Frame};
use carina_hal::{CutReview, Decision, SegmentationReview, Supervisor};
use carina_perception::box_iou;
use carina_sim::SimBackend;
use std::sync::Mutex;

/// Box IoU with the truth at which the expert accepts a detection.
pub const BOX_IOU_ACCEPT: f64 = 0.5;
/// Largest deviation of a flagged path from the true surface + offset the expert accepts (m).
pub const PATH_TOLERANCE_M: f64 = 0.001;

/// The expert.
pub struct SimExpert<'a> {
    backend: &'a SimBackend,
    camera: &'a LabeledCamera,
    offset_m: f64,
    /// Lines describing each intervention, for the run's log.
    pub log: Mutex<Vec<String>>,
}

impl<'a> SimExpert<'a> {
    /// An expert judging captures of `camera` and cuts on `backend`'s tissue.
    pub fn new(backend: &'a SimBackend, camera: &'a LabeledCamera, offset_m: f64) -> Self {
        Self {
            backend,
            camera,
            offset_m,
            log: Mutex::new(Vec::new()),
        }
    }

    fn note(&self, line: String) {
        self.log
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(line);
    }
}

impl Supervisor for SimExpert<'_> {
    fn review_segmentation(&self, review: &SegmentationReview<'_>) -> Decision {
        let Some(truth) = self.camera.latest() else {
            return Decision::Reject {
                reason: "no ground truth for this capture".into(),
            };
        };
        // The flags point the expert at what to check; the truth decides.
        for f in review.flags {
            self.note(format!(
                "cycle {}: perception flag: {}",
                review.cycle,
                f.describe()
            ));
        }
        let mut ok = true;
        for class in [DetectionClass::Trachea, DetectionClass::Tumor] {
            let det = review.detections.iter().find(|d| d.class == class);
            match (truth.bbox(class), det) {
                (None, None) => {}
                (Some(t), Some(d)) => {
                    let iou = box_iou(&t, &d.bbox);
                    if d.score < review.score_threshold || iou < BOX_IOU_ACCEPT {
                        ok = false;
                        self.note(format!(
                            "cycle {}: {class:?} box score {:.2}, IoU {iou:.2} with the truth: expert draws the boxes",
                            review.cycle, d.score
                        ));
                    }
                }
                (Some(_), None) => {
                    ok = false;
                    self.note(format!(
                        "cycle {}: {class:?} not detected: expert draws the boxes",
                        review.cycle
                    ));
                }
                (None, Some(_)) => {
                    ok = false;
                    self.note(format!(
                        "cycle {}: {class:?} detected but not in view: expert draws the boxes",
                        review.cycle
                    ));
                }
            }
        }
        if ok {
            Decision::Approve
        } else {
            Decision::ReplaceBoxes(truth.boxes())
        }
    }

    fn review_cut(&self, review: &CutReview<'_>) -> Decision {
        match review.self_supervision_rmse_m {
            Some(r) if r >= review.threshold_m => {}
            _ => return Decision::Approve,
        }
        if review.path.frame != Frame::World {
            return Decision::Reject {
                reason: format!("path in {:?}, expected world", review.path.frame),
            };
        }
        let tips: Vec<_> = review
            .path
            .frame_from_tip
            .iter()
            .map(|pose| nalgebra::Point3::from(pose.translation.vector))
            .collect();
        // A tip with no true surface under it counts as infinitely off.
        let worst_m = heights_above_goal_m(self.backend, tips.iter(), self.offset_m)
            .into_iter()
            .map(|h| h.map_or(f64::INFINITY, f64::abs))
            .fold(0.0, f64::max);
        if worst_m <= PATH_TOLERANCE_M {
            self.note(format!(
                "cycle {}: self-supervision RMSE flagged; path within {:.2} mm of the true surface + offset: expert approves",
                review.cycle,
                worst_m * 1e3
            ));
            Decision::Approve
        } else {
            self.note(format!(
                "cycle {}: path {:.2} mm off the true surface + offset: expert asks to re-image",
                review.cycle,
                worst_m * 1e3
            ));
            Decision::Reject {
                reason: format!("path {:.2} mm off the true surface + offset", worst_m * 1e3),
            }
        }
    }
}
