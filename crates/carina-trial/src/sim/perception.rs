//! Ground-truth perception for the simulated cell (`--perception truth`): the detector's boxes
//! and the segmenter's masks come from the label image of the same render, so a run exercises
//! the whole chain — surface fit, planner, supervisor, execution, tissue — except perception.
//! This is what `carina scripted` (the open-loop variant) now is.

use super::truth::LabeledCamera;
use carina_core::{LabeledBox, Mask, RgbdFrame};
use carina_perception::{Detector, PerceptionError, Result, Segmenter};

/// Perception that reads the sim's labels of the latest capture.
pub struct TruthPerception<'a> {
    camera: &'a LabeledCamera,
}

impl<'a> TruthPerception<'a> {
    /// Reads the labels `camera` kept of its latest capture.
    pub fn new(camera: &'a LabeledCamera) -> Self {
        Self { camera }
    }

    fn truth_for(&self, frame: &RgbdFrame) -> Result<super::truth::Truth> {
        let truth = self
            .camera
            .latest()
            .ok_or_else(|| PerceptionError::Inference {
                path: "<ground-truth labels>".into(),
                reason: "no capture with labels yet".into(),
            })?;
        let (w, h) = (frame.intrinsics.width_px, frame.intrinsics.height_px);
        if (truth.width_px, truth.height_px) != (w, h) {
            return Err(PerceptionError::SizeMismatch {
                what: "ground-truth label image",
                expected_w: w,
                expected_h: h,
                actual_w: truth.width_px,
                actual_h: truth.height_px,
            });
        }
        Ok(truth)
    }
}

impl Detector for TruthPerception<'_> {
    fn detect(&self, frame: &RgbdFrame) -> Result<Vec<LabeledBox>> {
        Ok(self.truth_for(frame)?.boxes())
    }
}

impl Segmenter for TruthPerception<'_> {
    fn segment(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> Result<Mask> {
        let truth = self.truth_for(frame)?;
        let mut mask = truth.mask(prompt.class);
        let b = &prompt.bbox;
        let w = truth.width_px as usize;
        for (i, v) in mask.data.iter_mut().enumerate() {
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            if x < b.min_x_px || x > b.max_x_px || y < b.min_y_px || y > b.max_y_px {
                *v = false;
            }
        }
        Ok(mask)
    }
}
