//! The box-prompted segmenter (`training/segmenter.py`): the crop around the prompt box, at the
//! frame's own resolution, and the box go in; the object's mask over the crop and a predicted
//! IoU of that mask (its quality score) come out, for each prompt class.

use super::crop::{CROP_CHANNELS, CropSpec};
use super::preprocess::HeightNorm;
use super::{check_frame, model_file, open_session, require_file};
use crate::{PerceptionError, Result, Segmenter};
use carina_core::{Box2, DetectionClass, LabeledBox, Mask, RgbdFrame};
use ort::session::Session;
use ort::value::Tensor;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

/// A box-prompted segmenter run by ONNX Runtime on one thread.
pub struct OnnxPromptSegmenter {
    model_path: PathBuf,
    spec: CropSpec,
    /// Output channel of each class (the gripper's: `None` when the model has none).
    trachea_channel: usize,
    tumor_channel: usize,
    gripper_channel: Option<usize>,
    classes: usize,
    session: Mutex<Session>,
}

impl std::fmt::Debug for OnnxPromptSegmenter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxPromptSegmenter")
            .field("model_path", &self.model_path)
            .field("spec", &self.spec)
            .finish_non_exhaustive()
    }
}

impl OnnxPromptSegmenter {
    /// Loads a segmenter file (checked by [`model_file::check_segmenter_file`] first) with the
    /// ONNX Runtime library `ort_dylib`.
    pub fn load(model_path: &Path, ort_dylib: &Path) -> Result<Self> {
        let model_err =
            |field: &str, reason: String| model_file::model_err(model_path, field, reason);
        require_file(model_path, "make segmenter")?;
        let info = model_file::check_segmenter_file(model_path)?;
        let channel = |name: &str| {
            info.classes.iter().position(|c| c == name).ok_or_else(|| {
                model_err(
                    "metadata_props[carina.classes]",
                    format!("no `{name}` among {:?}", info.classes),
                )
            })
        };
        let (trachea_channel, tumor_channel) = (channel("trachea")?, channel("tumor")?);
        let gripper_channel = info.classes.iter().position(|c| c == "gripper");
        let session = open_session(model_path, ort_dylib)?;
        let [ref_m, scale_m, clip] = info.height_norm;
        Ok(Self {
            model_path: model_path.to_path_buf(),
            spec: CropSpec {
                size: info.crop_size,
                context: info.crop_context,
                min_box_px: info.min_box_px,
                norm: HeightNorm {
                    ref_m,
                    scale_m,
                    clip,
                },
            },
            trachea_channel,
            tumor_channel,
            gripper_channel,
            classes: info.classes.len(),
            session: Mutex::new(session),
        })
    }

    /// The model file.
    pub fn model_path(&self) -> &Path {
        &self.model_path
    }

    /// How prompt boxes become the model's input.
    pub fn crop_spec(&self) -> CropSpec {
        self.spec
    }

    /// The mask of `prompt.class` (frame resolution) and the model's predicted IoU of it.
    pub fn segment_scored(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> Result<(Mask, f64)> {
        let channel = match prompt.class {
            DetectionClass::Trachea => self.trachea_channel,
            DetectionClass::Tumor => self.tumor_channel,
        };
        self.run(frame, &prompt.bbox, channel)
    }

    /// The mask and predicted IoU of output `channel` prompted by `bbox`.
    fn run(&self, frame: &RgbdFrame, bbox: &Box2, channel: usize) -> Result<(Mask, f64)> {
        check_frame(frame)?;
        crate::geometry::check_prompt_box(bbox)?;
        let infer_err = |reason: String| PerceptionError::Inference {
            path: self.model_path.clone(),
            reason,
        };
        let s = self.spec.size;
        let input = self.spec.features(frame, bbox);
        let tensor = Tensor::from_array(([1usize, CROP_CHANNELS, s, s], input))
            .map_err(|e| infer_err(e.to_string()))?;
        let mut session = self.session.lock().unwrap_or_else(PoisonError::into_inner);
        let outputs = session
            .run(ort::inputs!["crop" => tensor])
            .map_err(|e| infer_err(e.to_string()))?;
        let k = self.classes;
        let (shape, prob) = outputs["mask_prob"]
            .try_extract_tensor::<f32>()
            .map_err(|e| infer_err(e.to_string()))?;
        if **shape != [1, k as i64, s as i64, s as i64] {
            return Err(infer_err(format!(
                "output `mask_prob` has shape {shape:?}, expected [1, {k}, {s}, {s}]"
            )));
        }
        let k_frame = &frame.intrinsics;
        let mask = self.spec.frame_mask(
            &prob[channel * s * s..(channel + 1) * s * s],
            bbox,
            k_frame.width_px,
            k_frame.height_px,
        );
        let (shape, iou) = outputs["iou"]
            .try_extract_tensor::<f32>()
            .map_err(|e| infer_err(e.to_string()))?;
        if **shape != [1, k as i64] {
            return Err(infer_err(format!(
                "output `iou` has shape {shape:?}, expected [1, {k}]"
            )));
        }
        let quality = f64::from(iou[channel]);
        if !quality.is_finite() {
            return Err(infer_err(format!("predicted IoU is {quality}")));
        }
        Ok((mask, quality.clamp(0.0, 1.0)))
    }
}

impl Segmenter for OnnxPromptSegmenter {
    fn segment(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> Result<Mask> {
        Ok(self.segment_scored(frame, prompt)?.0)
    }

    fn segment_with_quality(
        &self,
        frame: &RgbdFrame,
        prompt: &LabeledBox,
    ) -> Result<(Mask, Option<f64>)> {
        let (mask, quality) = self.segment_scored(frame, prompt)?;
        Ok((mask, Some(quality)))
    }

    fn segment_gripper(&self, frame: &RgbdFrame, bbox: &Box2) -> Result<Option<Mask>> {
        match self.gripper_channel {
            Some(c) => Ok(Some(self.run(frame, bbox, c)?.0)),
            None => Ok(None),
        }
    }
}
