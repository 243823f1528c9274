//! Failure flags of one snapshot's detections, raised to the supervisor with the segmentation
//! review ([`PerceptionFlag`]). Each is a check a careful person makes before trusting a
//! snapshot; the thresholds come from the geometry of the procedure, not from any model.

use crate::{Segmentation, best_box};
use carina_core::{Box2, DetectionClass, LabeledBox, Mask, PerceptionFlag, RgbdFrame};

/// Least share of the trachea box's pixels with a depth point. The structured-light model drops
/// a few per cent of points (shadow, grazing, specular); with half the trachea region missing,
/// the wall fit rests on the other half and extrapolates across the gap.
pub const MIN_VALID_DEPTH_FRACTION: f64 = 0.5;
/// Largest share of the tumor box's area outside the trachea box. The tumor grows inside the
/// airway, so seen from above its box lies within the trachea's; a quarter allows for loose
/// boxes and the tumor's height in perspective near the rim.
pub const MAX_TUMOR_OUTSIDE_FRACTION: f64 = 0.25;
/// Largest factor by which the tumor box's area may grow from one cycle to the next. Resection
/// only takes tumor away, so the tumor seen from above cannot grow between cycles but by noise
/// and by the retracted flap uncovering a little of its underside; half as much again is the
/// paper's char-counted-as-tumor fault, not a cut. (It may shrink by any factor: each cut takes
/// a larger share of what is left, the last one all of it.)
pub const MAX_TUMOR_AREA_GROWTH: f64 = 1.5;

/// Least predicted IoU of a mask that raises no flag: the paper's 0.7 score gate for the
/// detector's boxes (below it a person is asked), applied to the segmenter's rating of its own
/// masks.
pub const MIN_SEGMENTER_QUALITY: f64 = 0.7;
/// Largest share of the gripper's pixels that may lie inside the trachea mask. Where the jaws
/// touch the trachea in view the two masks share a boundary band a pixel or two wide, a
/// minority of a compact object's pixels (a quarter of a 16 px square for a 2 px band all
/// round); more than half of the jaws inside the mask means the segmenter took them for wall,
/// the paper's fault, which would pull the wall fit toward the instrument.
pub const MAX_GRIPPER_IN_TRACHEA_FRACTION: f64 = 0.5;

/// The flags of a segmentation: masks the segmenter itself rates below
/// [`MIN_SEGMENTER_QUALITY`], and gripper pixels (`gripper`, the detector's, when it has a
/// gripper class) inside the trachea mask.
pub fn segmentation_flags(seg: &Segmentation, gripper: Option<&Mask>) -> Vec<PerceptionFlag> {
    let mut flags = Vec::new();
    for (class, quality) in [
        (DetectionClass::Trachea, seg.trachea_quality),
        (DetectionClass::Tumor, seg.tumor_quality),
    ] {
        if let Some(q) = quality.filter(|q| *q < MIN_SEGMENTER_QUALITY) {
            flags.push(PerceptionFlag::LowSegmenterQuality {
                class,
                predicted_iou: q,
                min_iou: MIN_SEGMENTER_QUALITY,
            });
        }
    }
    if let Some(g) = gripper.filter(|g| g.data.len() == seg.trachea_mask.data.len()) {
        let jaws = g.data.iter().filter(|p| **p).count();
        let inside = seg
            .trachea_mask
            .data
            .iter()
            .zip(&g.data)
            .filter(|(t, g)| **t && **g)
            .count();
        if jaws > 0 {
            let fraction = inside as f64 / jaws as f64;
            if fraction > MAX_GRIPPER_IN_TRACHEA_FRACTION {
                flags.push(PerceptionFlag::GripperInTrachea {
                    fraction,
                    max_fraction: MAX_GRIPPER_IN_TRACHEA_FRACTION,
                });
            }
        }
    }
    flags
}

/// The flags of `detections` (the detector's boxes, at most one per class) on `frame`;
/// `last_tumor_box_area_px2` is the area of the tumor box the previous cycle segmented with,
/// if there was one. No flag: nothing to point out.
pub fn perception_flags(
    frame: &RgbdFrame,
    detections: &[LabeledBox],
    last_tumor_box_area_px2: Option<f64>,
) -> Vec<PerceptionFlag> {
    let (trachea, tumor) = (
        best_box(detections, DetectionClass::Trachea),
        best_box(detections, DetectionClass::Tumor),
    );
    let mut flags = Vec::new();
    match trachea {
        None => flags.push(PerceptionFlag::NoTrachea),
        Some(t) => {
            let valid_fraction = valid_depth_fraction(frame, &t.bbox);
            if valid_fraction < MIN_VALID_DEPTH_FRACTION {
                flags.push(PerceptionFlag::LowValidDepth {
                    valid_fraction,
                    min_fraction: MIN_VALID_DEPTH_FRACTION,
                });
            }
        }
    }
    if let (Some(t), Some(u)) = (trachea, tumor) {
        let area = u.bbox.area_px2();
        if area > 0.0 {
            let outside_fraction = 1.0 - t.bbox.intersection(&u.bbox).area_px2() / area;
            if outside_fraction > MAX_TUMOR_OUTSIDE_FRACTION {
                flags.push(PerceptionFlag::TumorOutsideTrachea {
                    outside_fraction,
                    max_fraction: MAX_TUMOR_OUTSIDE_FRACTION,
                });
            }
        }
    }
    if let (Some(u), Some(last)) = (tumor, last_tumor_box_area_px2)
        && last > 0.0
    {
        let ratio = u.bbox.area_px2() / last;
        if ratio > MAX_TUMOR_AREA_GROWTH {
            flags.push(PerceptionFlag::TumorAreaJump {
                ratio,
                max_growth: MAX_TUMOR_AREA_GROWTH,
            });
        }
    }
    flags
}

/// Share of the pixels inside `bbox` (pixel `(u, v)` is inside when `min ≤ u < max`, as for
/// [`crate::mask_box`]) whose depth is a measured point; 0 for a box that holds no pixel.
fn valid_depth_fraction(frame: &RgbdFrame, bbox: &Box2) -> f64 {
    let (w, h) = (frame.intrinsics.width_px, frame.intrinsics.height_px);
    let clamp = |v: f64, n: u32| v.ceil().clamp(0.0, f64::from(n)) as u32;
    let (u0, u1) = (clamp(bbox.min_x_px, w), clamp(bbox.max_x_px, w));
    let (v0, v1) = (clamp(bbox.min_y_px, h), clamp(bbox.max_y_px, h));
    if u0 >= u1 || v0 >= v1 {
        return 0.0;
    }
    let valid = (v0..v1)
        .flat_map(|v| (u0..u1).map(move |u| (u, v)))
        .filter(|&(u, v)| frame.depth_at(u, v).is_some())
        .count();
    valid as f64 / (f64::from(u1 - u0) * f64::from(v1 - v0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::{CameraIntrinsics, PointCloud, Pose};

    const W: u32 = 100;
    const H: u32 = 80;

    /// A frame with depth everywhere but in columns `0..hole_cols`.
    fn frame(hole_cols: usize) -> RgbdFrame {
        let depth = (0..(W * H) as usize)
            .map(|i| {
                if i % W as usize >= hole_cols {
                    0.6
                } else {
                    f32::NAN
                }
            })
            .collect();
        let k = CameraIntrinsics {
            width_px: W,
            height_px: H,
            fx_px: 100.0,
            fy_px: 100.0,
            cx_px: 50.0,
            cy_px: 40.0,
        };
        RgbdFrame::new(
            vec![[0; 3]; (W * H) as usize],
            depth,
            k,
            Pose::identity(),
            0.0,
        )
        .unwrap_or_else(|e| panic!("{e}"))
    }

    fn bx(class: DetectionClass, x0: f64, y0: f64, x1: f64, y1: f64) -> LabeledBox {
        LabeledBox {
            class,
            bbox: Box2 {
                min_x_px: x0,
                min_y_px: y0,
                max_x_px: x1,
                max_y_px: y1,
            },
            score: 0.9,
        }
    }

    fn names(flags: &[PerceptionFlag]) -> Vec<&'static str> {
        flags.iter().map(PerceptionFlag::name).collect()
    }

    #[test]
    fn a_clean_snapshot_raises_nothing_and_each_fault_raises_its_flag() {
        let trachea = bx(DetectionClass::Trachea, 10.0, 10.0, 90.0, 70.0);
        let tumor = bx(DetectionClass::Tumor, 40.0, 30.0, 60.0, 50.0);
        let clean = frame(0);
        assert!(perception_flags(&clean, &[trachea, tumor], Some(400.0)).is_empty());
        // Nothing found (an empty frame): no trachea, and nothing else to judge.
        assert_eq!(names(&perception_flags(&clean, &[], None)), ["no_trachea"]);
        // Depth missing over 60 of the trachea box's 80 columns.
        let f = perception_flags(&frame(70), &[trachea, tumor], None);
        assert_eq!(names(&f), ["low_valid_depth"]);
        let PerceptionFlag::LowValidDepth { valid_fraction, .. } = f[0] else {
            panic!("{f:?}")
        };
        assert!(
            (valid_fraction - 20.0 / 80.0).abs() < 1e-12,
            "{valid_fraction}"
        );
        // Half the tumor box to the right of the trachea box.
        let off = bx(DetectionClass::Tumor, 80.0, 30.0, 100.0, 50.0);
        let f = perception_flags(&clean, &[trachea, off], None);
        assert_eq!(names(&f), ["tumor_outside_trachea"]);
        // The tumor box 1.6 × the area of the last cycle's: flagged; a cut's change (a sixth
        // off, or all but a tenth) and noise (+ 40 %) are not.
        let f = perception_flags(&clean, &[trachea, tumor], Some(250.0));
        assert_eq!(names(&f), ["tumor_area_jump"]);
        for last in [480.0, 4000.0, 400.0 / 1.4] {
            assert!(perception_flags(&clean, &[trachea, tumor], Some(last)).is_empty());
        }
        for flag in perception_flags(&frame(70), &[trachea, off], Some(40.0)) {
            assert!(!flag.describe().is_empty());
        }
    }

    fn segmentation(trachea_cols: std::ops::Range<usize>, quality: Option<f64>) -> Segmentation {
        let trachea = (0..(W * H) as usize)
            .map(|i| trachea_cols.contains(&(i % W as usize)))
            .collect();
        let empty = PointCloud::new(carina_core::Frame::World, Vec::new());
        Segmentation {
            trachea_mask: Mask::from_data(W, H, trachea).unwrap_or_else(|e| panic!("{e}")),
            tumor_mask: Mask::empty(W, H),
            trachea_quality: quality,
            tumor_quality: Some(0.95),
            trachea_cloud_in_world: empty.clone(),
            tumor_cloud_in_world: empty,
        }
    }

    #[test]
    fn low_quality_masks_and_gripper_in_the_trachea_mask_are_flagged() {
        // The gripper in columns 90..100.
        let gripper = Mask::from_data(
            W,
            H,
            (0..(W * H) as usize)
                .map(|i| i % W as usize >= 90)
                .collect(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        // Trachea mask 10..90: no overlap, good quality: nothing.
        assert!(segmentation_flags(&segmentation(10..90, Some(0.9)), Some(&gripper)).is_empty());
        // No quality score and no gripper mask: nothing to judge.
        assert!(segmentation_flags(&segmentation(10..100, None), None).is_empty());
        // Sharing a boundary band with the jaws (2 of their 10 columns): not flagged.
        assert!(segmentation_flags(&segmentation(10..92, Some(0.9)), Some(&gripper)).is_empty());
        // The trachea mask over 6 of the jaws' 10 columns.
        let f = segmentation_flags(&segmentation(10..96, Some(0.9)), Some(&gripper));
        assert_eq!(names(&f), ["gripper_in_trachea"]);
        let PerceptionFlag::GripperInTrachea { fraction, .. } = f[0] else {
            panic!("{f:?}")
        };
        assert!((fraction - 0.6).abs() < 1e-12, "{fraction}");
        // The segmenter rates its trachea mask below the gate.
        let f = segmentation_flags(&segmentation(10..90, Some(0.5)), Some(&gripper));
        assert_eq!(names(&f), ["low_segmenter_quality"]);
        assert!(!f[0].describe().is_empty());
    }

    #[test]
    fn boxes_outside_the_image_count_no_pixels_and_the_best_box_of_a_class_is_judged() {
        let clean = frame(0);
        let outside = bx(DetectionClass::Trachea, 200.0, 10.0, 300.0, 70.0);
        assert_eq!(
            names(&perception_flags(&clean, &[outside], None)),
            ["low_valid_depth"]
        );
        let mut weak = outside;
        weak.score = 0.1;
        let good = bx(DetectionClass::Trachea, 10.0, 10.0, 90.0, 70.0);
        assert!(perception_flags(&clean, &[weak, good], None).is_empty());
    }
}
