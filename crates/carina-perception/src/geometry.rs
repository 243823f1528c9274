//! Mask → depth → pinhole projection, mask algebra and IoU.

use crate::{PerceptionError, Result};
use carina_core::nalgebra::Point2;
use carina_core::{Box2, Frame, Mask, PointCloud, RgbdFrame};

/// Checks that `mask` has the frame's resolution.
pub(crate) fn check_mask_size(frame: &RgbdFrame, mask: &Mask, what: &'static str) -> Result<()> {
    let k = &frame.intrinsics;
    if (mask.width_px, mask.height_px) != (k.width_px, k.height_px)
        || mask.data.len() != k.pixel_count()
    {
        return Err(PerceptionError::SizeMismatch {
            what,
            expected_w: k.width_px,
            expected_h: k.height_px,
            actual_w: mask.width_px,
            actual_h: mask.height_px,
        });
    }
    Ok(())
}

/// Masked depth → pinhole projection (`frame.intrinsics.unproject`) → world frame
/// (`frame.world_from_camera`). Pixels without a valid depth (NaN, ≤ 0) are skipped, so the
/// cloud is unorganized; colours are kept per point. Errors when the mask is not frame-sized.
pub fn masked_cloud(frame: &RgbdFrame, mask: &Mask) -> Result<PointCloud> {
    check_mask_size(frame, mask, "masked_cloud mask")?;
    let w = frame.intrinsics.width_px as usize;
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for (i, _) in mask.data.iter().enumerate().filter(|(_, m)| **m) {
        let d = frame.depth_m[i];
        if !(d.is_finite() && d > 0.0) {
            continue;
        }
        let pixel = Point2::new((i % w) as f64, (i / w) as f64);
        let point_in_camera = frame.intrinsics.unproject(&pixel, f64::from(d));
        points.push(frame.world_from_camera * point_in_camera);
        colors.push(frame.color[i]);
    }
    Ok(PointCloud {
        frame: Frame::World,
        points_m: points,
        colors: Some(colors),
        organized: None,
    })
}

/// Pixels of `a` that are not in `b` (`a ∧ ¬b`). Errors when the sizes differ.
pub fn mask_minus(a: &Mask, b: &Mask) -> Result<Mask> {
    if (a.width_px, a.height_px) != (b.width_px, b.height_px) || a.data.len() != b.data.len() {
        return Err(PerceptionError::SizeMismatch {
            what: "mask_minus subtrahend",
            expected_w: a.width_px,
            expected_h: a.height_px,
            actual_w: b.width_px,
            actual_h: b.height_px,
        });
    }
    let data = a.data.iter().zip(&b.data).map(|(x, y)| *x && !*y).collect();
    Ok(Mask::from_data(a.width_px, a.height_px, data)?)
}

/// Intersection over union of two masks. `None` when both are empty (IoU undefined) and also
/// when their sizes differ (they do not describe the same image; no IoU exists).
pub fn mask_iou(a: &Mask, b: &Mask) -> Option<f64> {
    if (a.width_px, a.height_px) != (b.width_px, b.height_px) || a.data.len() != b.data.len() {
        return None;
    }
    let (mut inter, mut union) = (0usize, 0usize);
    for (x, y) in a.data.iter().zip(&b.data) {
        inter += usize::from(*x && *y);
        union += usize::from(*x || *y);
    }
    (union > 0).then(|| inter as f64 / union as f64)
}

/// Intersection over union of two boxes (0 when they do not overlap or both are empty).
pub fn box_iou(a: &Box2, b: &Box2) -> f64 {
    a.iou(b)
}

/// Tight box (`min` inclusive, `max` exclusive, pixel centres at integers) around the set
/// pixels of a mask; `None` for an empty mask.
pub fn mask_box(mask: &Mask) -> Option<Box2> {
    let w = mask.width_px as usize;
    let mut b: Option<(usize, usize, usize, usize)> = None;
    for (i, _) in mask.data.iter().enumerate().filter(|(_, m)| **m) {
        let (u, v) = (i % w, i / w);
        b = Some(match b {
            None => (u, v, u, v),
            Some((x0, y0, x1, y1)) => (x0.min(u), y0.min(v), x1.max(u), y1.max(v)),
        });
    }
    b.map(|(x0, y0, x1, y1)| Box2 {
        min_x_px: x0 as f64,
        min_y_px: y0 as f64,
        max_x_px: (x1 + 1) as f64,
        max_y_px: (y1 + 1) as f64,
    })
}

/// A prompt box must be finite and hold some area.
pub(crate) fn check_prompt_box(b: &Box2) -> Result<()> {
    for (field, v) in [
        ("min_x_px", b.min_x_px),
        ("min_y_px", b.min_y_px),
        ("max_x_px", b.max_x_px),
        ("max_y_px", b.max_y_px),
    ] {
        if !v.is_finite() {
            return Err(PerceptionError::InvalidBox {
                field,
                reason: format!("must be finite, got {v}"),
            });
        }
    }
    if b.area_px2() <= 0.0 {
        return Err(PerceptionError::InvalidBox {
            field: "max_x_px/max_y_px",
            reason: format!("box is empty: {b:?}"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;
