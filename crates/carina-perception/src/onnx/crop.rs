//! The box-prompted segmenter's crop, exactly as `training/prompt_crop.py` defines it (change
//! both together):
//!
//! - **crop rectangle** of a prompt box: centred on the box, [`CropSpec::context`] times its
//!   size (each side at least [`CropSpec::min_box_px`]), rounded outwards to whole pixels
//!   (`x0 = floor(cx - sx/2)`, `x1 = max(ceil(cx + sx/2), x0 + 1)`); it may leave the frame;
//! - **resampling** to `size × size`: crop pixel `i` covers the source columns
//!   `[x0 + i·cw/S, max(x0 + (i+1)·cw/S, lo + 1))` (integer division), of which only those
//!   inside the frame count;
//! - **channels** `r, g, b` (mean over the in-frame pixels, 0 where none), `height` and
//!   `valid` as for the class-map model ([`super::features`]), and `box` = 1 where the crop
//!   pixel's centre lies inside the prompt box;
//! - **back to the frame**: a frame pixel inside the rectangle takes the crop probability
//!   bilinearly interpolated at `g = (u + 0.5 - x0)·S/cw - 0.5` (clamped to the edge pixels)
//!   and is in the mask when it is > 0.5.

use super::preprocess::{HeightNorm, area_channels, put_channels, world_z};
use carina_core::{Box2, Mask, RgbdFrame};

/// Input channels of the crop: r, g, b, height, valid, box.
pub const CROP_CHANNELS: usize = 6;

/// How a prompt box becomes the segmenter's input (read from the model's metadata).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropSpec {
    /// Side of the square crop input (px).
    pub size: usize,
    /// Crop side over box side.
    pub context: f64,
    /// Least box side used to size the crop (px).
    pub min_box_px: f64,
    /// Height normalisation.
    pub norm: HeightNorm,
}

/// A crop rectangle in frame pixels, `[x0, x1) × [y0, y1)`; it may extend past the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CropRect {
    /// Left column.
    pub x0: i64,
    /// Top row.
    pub y0: i64,
    /// One past the right column.
    pub x1: i64,
    /// One past the bottom row.
    pub y1: i64,
}

impl CropSpec {
    /// The crop rectangle of a prompt box.
    pub fn rect(&self, b: &Box2) -> CropRect {
        let (cx, cy) = (
            0.5 * (b.min_x_px + b.max_x_px),
            0.5 * (b.min_y_px + b.max_y_px),
        );
        let sx = self.context * (b.max_x_px - b.min_x_px).max(self.min_box_px);
        let sy = self.context * (b.max_y_px - b.min_y_px).max(self.min_box_px);
        let x0 = (cx - 0.5 * sx).floor() as i64;
        let y0 = (cy - 0.5 * sy).floor() as i64;
        CropRect {
            x0,
            y0,
            x1: ((cx + 0.5 * sx).ceil() as i64).max(x0 + 1),
            y1: ((cy + 0.5 * sy).ceil() as i64).max(y0 + 1),
        }
    }

    /// The `[CROP_CHANNELS][size][size]` input for a prompt box on a frame whose buffers have
    /// been checked against its intrinsics.
    pub fn features(&self, frame: &RgbdFrame, b: &Box2) -> Vec<f32> {
        let r = self.rect(b);
        let s = self.size;
        let w = frame.intrinsics.width_px as i64;
        let h = frame.intrinsics.height_px as i64;
        let cols = ranges(r.x0, r.x1 - r.x0, s, w);
        let rows = ranges(r.y0, r.y1 - r.y0, s, h);
        let plane = s * s;
        let mut out = vec![0.0f32; CROP_CHANNELS * plane];
        let z = |i| world_z(frame, i);
        let centre = |lo: i64, n: i64, i: usize| lo as f64 + (i as f64 + 0.5) * n as f64 / s as f64;
        for (cy, &(y0, y1)) in rows.iter().enumerate() {
            let gy = centre(r.y0, r.y1 - r.y0, cy);
            let in_y = gy >= b.min_y_px && gy < b.max_y_px;
            for (cx, &(x0, x1)) in cols.iter().enumerate() {
                let o = cy * s + cx;
                let gx = centre(r.x0, r.x1 - r.x0, cx);
                if in_y && gx >= b.min_x_px && gx < b.max_x_px {
                    out[5 * plane + o] = 1.0;
                }
                if let Some(ch) = area_channels(frame, y0..y1, x0..x1, z, self.norm) {
                    put_channels(&mut out, plane, o, &ch);
                }
            }
        }
        out
    }

    /// The frame-resolution mask of one class from its `size × size` crop probability.
    pub fn frame_mask(&self, prob: &[f32], b: &Box2, width_px: u32, height_px: u32) -> Mask {
        let s = self.size;
        let r = self.rect(b);
        let mut mask = Mask::empty(width_px, height_px);
        let (w, h) = (i64::from(width_px), i64::from(height_px));
        let (u0, u1) = (r.x0.max(0), r.x1.min(w));
        let (v0, v1) = (r.y0.max(0), r.y1.min(h));
        if u0 >= u1 || v0 >= v1 || prob.len() != s * s {
            return mask;
        }
        let xs: Vec<(usize, f64)> = (u0..u1).map(|u| lerp_at(u, r.x0, r.x1 - r.x0, s)).collect();
        for v in v0..v1 {
            let (iy, ty) = lerp_at(v, r.y0, r.y1 - r.y0, s);
            let (top, bottom) = (&prob[iy * s..], &prob[(iy + 1).min(s - 1) * s..]);
            let row = v as usize * width_px as usize;
            for (u, &(ix, tx)) in (u0..u1).zip(&xs) {
                let ix1 = (ix + 1).min(s - 1);
                let at =
                    |line: &[f32]| f64::from(line[ix]) * (1.0 - tx) + f64::from(line[ix1]) * tx;
                let p = at(top) * (1.0 - ty) + at(bottom) * ty;
                mask.data[row + u as usize] = p > 0.5;
            }
        }
        mask
    }
}

/// In-frame source range `[lo, hi)` of every crop index (empty where the crop leaves the frame).
fn ranges(lo0: i64, n: i64, size: usize, frame: i64) -> Vec<(usize, usize)> {
    let size_i = size as i64;
    (0..size_i)
        .map(|i| {
            let lo = lo0 + i * n / size_i;
            let hi = (lo0 + (i + 1) * n / size_i).max(lo + 1);
            let (lo, hi) = (lo.clamp(0, frame), hi.clamp(0, frame));
            (lo as usize, hi as usize)
        })
        .collect()
}

/// Lower crop index and weight of the bilinear sample for frame coordinate `a` of a crop
/// starting at `lo` and `n` pixels wide.
fn lerp_at(a: i64, lo: i64, n: i64, size: usize) -> (usize, f64) {
    let g = ((a - lo) as f64 + 0.5) * size as f64 / n as f64 - 0.5;
    let g = g.clamp(0.0, size as f64 - 1.0);
    let i = (g.floor() as usize).min(size.saturating_sub(2));
    (i, g - i as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_clip_to_the_frame_and_cover_when_growing() {
        assert_eq!(ranges(-2, 4, 2, 10), vec![(0, 0), (0, 2)]);
        assert_eq!(
            ranges(8, 4, 4, 10),
            vec![(8, 9), (9, 10), (10, 10), (10, 10)]
        );
        assert_eq!(ranges(0, 2, 4, 10), vec![(0, 1), (0, 1), (1, 2), (1, 2)]);
    }

    #[test]
    fn rect_is_the_box_grown_by_the_context_about_its_centre() {
        let spec = CropSpec {
            size: 64,
            context: 1.6,
            min_box_px: 4.0,
            norm: HeightNorm {
                ref_m: 0.0,
                scale_m: 1.0,
                clip: 1.0,
            },
        };
        let b = Box2 {
            min_x_px: 10.0,
            min_y_px: 20.0,
            max_x_px: 20.0,
            max_y_px: 21.0,
        };
        // 10 px wide → 16 px; 1 px tall → the 4 px floor → 6.4 px.
        assert_eq!(
            spec.rect(&b),
            CropRect {
                x0: 7,
                y0: 17,
                x1: 23,
                y1: 24
            }
        );
    }
}
