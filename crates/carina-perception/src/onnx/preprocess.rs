//! Frame → model input, exactly as `training/carina_data.py::features` computes it (change both
//! together): each model pixel averages the frame pixels of its source range (box average when
//! shrinking, nearest when growing), channels `r, g, b` in [0, 1],
//! `height = clip((z_world - ref) / scale, ±clip)` with `z_world` the mean world-frame height of
//! the valid unprojected points in the range (0 where none), and `valid` (1 where any).

use carina_core::RgbdFrame;
use carina_core::nalgebra::Point2;

/// How the world height is normalised (read from the model's metadata).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightNorm {
    /// Reference height (m) mapped to 0.
    pub ref_m: f64,
    /// Metres per unit.
    pub scale_m: f64,
    /// Symmetric clip of the normalised value.
    pub clip: f64,
}

/// Source range `[lo, hi)` of every model index (`lo = i*src/dst`, `hi = max((i+1)*src/dst, lo+1)`).
fn ranges(src: usize, dst: usize) -> Vec<(usize, usize)> {
    (0..dst)
        .map(|i| {
            let lo = i * src / dst;
            (lo, ((i + 1) * src / dst).max(lo + 1))
        })
        .collect()
}

/// World-frame height (m) of pixel `i`'s depth point, `None` where it has no valid depth.
pub(crate) fn world_z(frame: &RgbdFrame, i: usize) -> Option<f64> {
    let d = frame.depth_m[i];
    (d.is_finite() && d > 0.0).then(|| {
        let w = frame.intrinsics.width_px as usize;
        let pixel = Point2::new((i % w) as f64, (i / w) as f64);
        let p = frame.intrinsics.unproject(&pixel, f64::from(d));
        (frame.world_from_camera * p).z
    })
}

/// The 5-channel NCHW input (`[5][model_h][model_w]`, batch of 1) for one frame whose buffers
/// have already been checked against its intrinsics.
pub fn features(frame: &RgbdFrame, model_w: usize, model_h: usize, norm: HeightNorm) -> Vec<f32> {
    let w = frame.intrinsics.width_px as usize;
    let h = frame.intrinsics.height_px as usize;
    let z_world: Vec<f64> = (0..frame.depth_m.len())
        .map(|i| world_z(frame, i).unwrap_or(f64::NAN))
        .collect();
    let plane = model_w * model_h;
    let mut out = vec![0.0f32; 5 * plane];
    let rows = ranges(h, model_h);
    let cols = ranges(w, model_w);
    for (my, &(y0, y1)) in rows.iter().enumerate() {
        for (mx, &(x0, x1)) in cols.iter().enumerate() {
            let (mut rgb, mut n) = ([0.0f64; 3], 0.0f64);
            let (mut zsum, mut zn) = (0.0f64, 0usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = y * w + x;
                    for (acc, c) in rgb.iter_mut().zip(frame.color[i]) {
                        *acc += f64::from(c);
                    }
                    n += 1.0;
                    if z_world[i].is_finite() {
                        zsum += z_world[i];
                        zn += 1;
                    }
                }
            }
            let o = my * model_w + mx;
            for (c, acc) in rgb.iter().enumerate() {
                out[c * plane + o] = (acc / (n * 255.0)) as f32;
            }
            if zn > 0 {
                let z = zsum / zn as f64;
                out[3 * plane + o] =
                    ((z - norm.ref_m) / norm.scale_m).clamp(-norm.clip, norm.clip) as f32;
                out[4 * plane + o] = 1.0;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_partition_when_shrinking_and_cover_when_growing() {
        assert_eq!(ranges(4, 2), vec![(0, 2), (2, 4)]);
        assert_eq!(ranges(2, 4), vec![(0, 1), (0, 1), (1, 2), (1, 2)]);
        assert_eq!(ranges(3, 3), vec![(0, 1), (1, 2), (2, 3)]);
    }
}
