//! Per-pixel class maps (argmax + confidence at frame resolution) and what the detector and the
//! box-prompted segmenter derive from them.

use crate::{PerceptionError, Result};
use carina_core::{Box2, DetectionClass, LabeledBox, Mask};

/// Class ids of the model output (and of the synthetic datasets' label PNGs): the ids of
/// [`carina_core::LabelClass`].
pub mod class_id {
    use carina_core::LabelClass;
    /// Background (plate, felt, chicken base).
    pub const BACKGROUND: u8 = LabelClass::Background.id();
    /// Trachea.
    pub const TRACHEA: u8 = LabelClass::Trachea.id();
    /// Tumor (not charred).
    pub const TUMOR: u8 = LabelClass::Tumor.id();
    /// Char from electrocautery (neither trachea nor tumor).
    pub const CHAR: u8 = LabelClass::Char.id();
    /// Gripper jaws.
    pub const GRIPPER: u8 = LabelClass::Gripper.id();
    /// Cautery tool.
    pub const TOOL: u8 = LabelClass::Tool.id();
    /// Number of classes.
    pub const COUNT: usize = carina_core::label::LABEL_CLASS_COUNT;
}

/// A component smaller than this fraction of the image is never a detection.
pub const MIN_AREA_FRACTION: f64 = 5e-5;
/// Components of at least this fraction of the class's largest component join its box.
pub const KEEP_FRACTION: f64 = 0.2;

/// Model class id of a detection class.
pub fn class_of(class: DetectionClass) -> u8 {
    match class {
        DetectionClass::Trachea => class_id::TRACHEA,
        DetectionClass::Tumor => class_id::TUMOR,
    }
}

/// Argmax class and its probability for every frame pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassMap {
    /// Width (px).
    pub width_px: u32,
    /// Height (px).
    pub height_px: u32,
    /// Row-major argmax class id ([`class_id`]).
    pub label: Vec<u8>,
    /// Row-major probability of the argmax class, in [0, 1].
    pub confidence: Vec<f32>,
}

/// Bilinear sample positions: for each output index, (lower index, upper index, weight of upper).
fn taps(out_len: u32, in_len: usize) -> Vec<(usize, usize, f32)> {
    let scale = in_len as f64 / f64::from(out_len);
    (0..out_len)
        .map(|o| {
            let x = ((f64::from(o) + 0.5) * scale - 0.5).clamp(0.0, (in_len - 1) as f64);
            let lo = x.floor() as usize;
            ((lo), (lo + 1).min(in_len - 1), (x - lo as f64) as f32)
        })
        .collect()
}

impl ClassMap {
    /// Builds the map from class probabilities `probs` laid out `[class][row][col]` at model
    /// resolution `model_w x model_h`, upsampled bilinearly (pixel centres aligned) to
    /// `width_px x height_px` before the argmax.
    pub fn from_probs(
        probs: &[f32],
        model_w: usize,
        model_h: usize,
        width_px: u32,
        height_px: u32,
    ) -> Result<Self> {
        let plane = model_w * model_h;
        if plane == 0 || probs.len() != plane * class_id::COUNT {
            return Err(PerceptionError::SizeMismatch {
                what: "model output probs",
                expected_w: (model_w * class_id::COUNT) as u32,
                expected_h: model_h as u32,
                actual_w: probs.len() as u32,
                actual_h: 1,
            });
        }
        let tx = taps(width_px, model_w);
        let ty = taps(height_px, model_h);
        let n = width_px as usize * height_px as usize;
        let mut label = Vec::with_capacity(n);
        let mut confidence = Vec::with_capacity(n);
        for &(y0, y1, fy) in &ty {
            for &(x0, x1, fx) in &tx {
                let (mut best, mut best_p) = (0u8, f32::NEG_INFINITY);
                for c in 0..class_id::COUNT {
                    let p = &probs[c * plane..(c + 1) * plane];
                    let top = p[y0 * model_w + x0] * (1.0 - fx) + p[y0 * model_w + x1] * fx;
                    let bot = p[y1 * model_w + x0] * (1.0 - fx) + p[y1 * model_w + x1] * fx;
                    let v = top * (1.0 - fy) + bot * fy;
                    if v > best_p {
                        (best, best_p) = (c as u8, v);
                    }
                }
                label.push(best);
                confidence.push(best_p.clamp(0.0, 1.0));
            }
        }
        Ok(Self {
            width_px,
            height_px,
            label,
            confidence,
        })
    }

    /// Mask of the pixels whose argmax is `class`.
    pub fn class_mask(&self, class: u8) -> Mask {
        Mask {
            width_px: self.width_px,
            height_px: self.height_px,
            data: self.label.iter().map(|l| *l == class).collect(),
        }
    }

    /// 4-connected components of `class`: (pixel count, summed confidence, tight box).
    fn components(&self, class: u8) -> Vec<(usize, f64, Box2)> {
        let (w, h) = (self.width_px as usize, self.height_px as usize);
        let mut seen = vec![false; w * h];
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for start in 0..w * h {
            if seen[start] || self.label[start] != class {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let (mut area, mut conf) = (0usize, 0.0f64);
            let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
            while let Some(i) = stack.pop() {
                let (u, v) = (i % w, i / w);
                area += 1;
                conf += f64::from(self.confidence[i]);
                (x0, y0, x1, y1) = (x0.min(u), y0.min(v), x1.max(u), y1.max(v));
                let mut visit = |j: usize| {
                    if !seen[j] && self.label[j] == class {
                        seen[j] = true;
                        stack.push(j);
                    }
                };
                if u > 0 {
                    visit(i - 1);
                }
                if u + 1 < w {
                    visit(i + 1);
                }
                if v > 0 {
                    visit(i - w);
                }
                if v + 1 < h {
                    visit(i + w);
                }
            }
            let bbox = Box2 {
                min_x_px: x0 as f64,
                min_y_px: y0 as f64,
                max_x_px: (x1 + 1) as f64,
                max_y_px: (y1 + 1) as f64,
            };
            out.push((area, conf, bbox));
        }
        out
    }

    /// The detection of one class, or `None` when it is absent. The box encloses every
    /// 4-connected component of argmax == class whose area is at least [`KEEP_FRACTION`] of the
    /// largest one and at least [`MIN_AREA_FRACTION`] of the image; the score is the mean
    /// class probability over the pixels of those components.
    pub fn detect(&self, class: DetectionClass) -> Option<LabeledBox> {
        let (bbox, score) = self.detect_label(class_of(class))?;
        Some(LabeledBox { class, bbox, score })
    }

    /// [`ClassMap::detect`] for any label id (the gripper's, say): the box and the score.
    pub fn detect_label(&self, id: u8) -> Option<(Box2, f64)> {
        let comps = self.components(id);
        let largest = comps.iter().map(|c| c.0).max()?;
        let min_area = (MIN_AREA_FRACTION * self.label.len() as f64).ceil() as usize;
        let keep_area = ((KEEP_FRACTION * largest as f64).ceil() as usize).max(min_area.max(1));
        let kept: Vec<_> = comps.into_iter().filter(|c| c.0 >= keep_area).collect();
        let first = kept.first()?.2;
        let (mut area, mut conf, mut bbox) = (0usize, 0.0, first);
        for (a, c, b) in kept {
            area += a;
            conf += c;
            bbox = Box2 {
                min_x_px: bbox.min_x_px.min(b.min_x_px),
                min_y_px: bbox.min_y_px.min(b.min_y_px),
                max_x_px: bbox.max_x_px.max(b.max_x_px),
                max_y_px: bbox.max_y_px.max(b.max_y_px),
            };
        }
        Some((bbox, (conf / area as f64).clamp(0.0, 1.0)))
    }

    /// Pixels of `prompt.class` whose centre `(u, v)` lies in the prompt box
    /// (`min ≤ u < max`). Errors on a non-finite or empty box.
    pub fn segment_in_box(&self, prompt: &LabeledBox) -> Result<Mask> {
        self.label_in_box(class_of(prompt.class), &prompt.bbox)
    }

    /// Pixels of label `id` whose centre lies in `b` ([`ClassMap::segment_in_box`] for any
    /// label id).
    pub fn label_in_box(&self, id: u8, b: &Box2) -> Result<Mask> {
        crate::geometry::check_prompt_box(b)?;
        let w = self.width_px as usize;
        let data = (0..self.label.len())
            .map(|i| {
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                self.label[i] == id
                    && u >= b.min_x_px
                    && u < b.max_x_px
                    && v >= b.min_y_px
                    && v < b.max_y_px
            })
            .collect();
        Ok(Mask::from_data(self.width_px, self.height_px, data)?)
    }
}

#[cfg(test)]
mod tests;
