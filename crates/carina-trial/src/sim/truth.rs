//! Ground truth of the simulated cell, for the simulated expert and the run's metrics: the label
//! image of the latest capture, and boxes and masks derived from it. The workflow never sees it.

use carina_core::{Box2, DetectionClass, LabelClass, LabeledBox, Mask, RgbdFrame};
use carina_hal::{Result, RgbdCamera};
use carina_perception::mask_box;
use carina_sim::{SimBackend, SimCamera};
use nalgebra::Point3;
use std::sync::Mutex;

const LABEL_TRACHEA: u8 = LabelClass::Trachea.id();
const LABEL_TUMOR: u8 = LabelClass::Tumor.id();

/// The label image of one capture.
#[derive(Debug, Clone)]
pub struct Truth {
    /// Width (px).
    pub width_px: u32,
    /// Height (px).
    pub height_px: u32,
    /// Row-major class ids.
    pub label: Vec<u8>,
}

/// Which label ids make up a class, under `carina-perception`'s char policy: char is its own
/// class, so the tumor is the uncharred tumor only.
fn labels_of(class: DetectionClass) -> &'static [u8] {
    match class {
        DetectionClass::Trachea => &[LABEL_TRACHEA],
        DetectionClass::Tumor => &[LABEL_TUMOR],
    }
}

impl Truth {
    /// The true mask of `class`.
    pub fn mask(&self, class: DetectionClass) -> Mask {
        let ids = labels_of(class);
        Mask {
            width_px: self.width_px,
            height_px: self.height_px,
            data: self.label.iter().map(|l| ids.contains(l)).collect(),
        }
    }

    /// The true box of `class` (tight around its pixels), if any pixel has it.
    pub fn bbox(&self, class: DetectionClass) -> Option<Box2> {
        mask_box(&self.mask(class))
    }

    /// The boxes an expert would draw: one per class present, score 1.
    pub fn boxes(&self) -> Vec<LabeledBox> {
        [DetectionClass::Trachea, DetectionClass::Tumor]
            .into_iter()
            .filter_map(|class| {
                self.bbox(class).map(|bbox| LabeledBox {
                    class,
                    bbox,
                    score: 1.0,
                })
            })
            .collect()
    }
}

/// Signed height (m) of each point (world frame) above the true trachea surface + `offset_m`:
/// the cut's goal. `None` where the tissue has no trachea surface under the point.
pub fn heights_above_goal_m<'p>(
    backend: &SimBackend,
    points_in_world: impl Iterator<Item = &'p Point3<f64>>,
    offset_m: f64,
) -> Vec<Option<f64>> {
    backend.with_cell(|c| {
        let trachea_from_world = c.tissue().world_from_trachea().inverse();
        points_in_world
            .map(|p| {
                let q = trachea_from_world * p;
                c.tissue()
                    .trachea_surface_z(q.x, q.y)
                    .map(|z| q.z - (z + offset_m))
            })
            .collect()
    })
}

/// The simulated camera, keeping the label image of its latest capture.
pub struct LabeledCamera {
    camera: SimCamera,
    latest: Mutex<Option<Truth>>,
}

impl LabeledCamera {
    /// Wraps the backend's camera.
    pub fn new(camera: SimCamera) -> Self {
        Self {
            camera,
            latest: Mutex::new(None),
        }
    }

    /// The truth of the latest capture.
    pub fn latest(&self) -> Option<Truth> {
        self.latest
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }
}

impl RgbdCamera for LabeledCamera {
    fn capture(&self) -> Result<RgbdFrame> {
        let (frame, label) = self.camera.capture_with_labels()?;
        *self.latest.lock().unwrap_or_else(|p| p.into_inner()) = Some(Truth {
            width_px: frame.intrinsics.width_px,
            height_px: frame.intrinsics.height_px,
            label,
        });
        Ok(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_masks_follow_the_labels_and_char_is_not_tumor() {
        // 4 × 3: trachea in column 0, tumor at (2, 1), char at (3, 2).
        let t = Truth {
            width_px: 4,
            height_px: 3,
            label: vec![1, 0, 0, 0, 1, 0, 2, 0, 1, 0, 0, 3],
        };
        let b = t
            .bbox(DetectionClass::Tumor)
            .unwrap_or_else(|| panic!("tumor"));
        assert_eq!(
            (b.min_x_px, b.min_y_px, b.max_x_px, b.max_y_px),
            (2.0, 1.0, 3.0, 2.0),
            "the char pixel at (3, 2) stays out of the tumor box"
        );
        let tumor_px: Vec<bool> = t.label.iter().map(|&l| l == 2).collect();
        assert_eq!(t.mask(DetectionClass::Tumor).data, tumor_px);
        assert_eq!(
            t.mask(DetectionClass::Trachea)
                .data
                .iter()
                .filter(|v| **v)
                .count(),
            3
        );
        assert_eq!(t.boxes().len(), 2);
        // Char left where the tumor was: no tumor box (the tumor is gone).
        let charred = Truth {
            label: vec![1, 0, 0, 0, 1, 0, 3, 0, 1, 0, 0, 3],
            ..t.clone()
        };
        assert!(charred.bbox(DetectionClass::Tumor).is_none());
        assert_eq!(charred.boxes().len(), 1);
        let empty = Truth {
            label: vec![0; 12],
            ..t
        };
        assert!(empty.boxes().is_empty());
    }
}
