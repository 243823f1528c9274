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

/// The `r, g, b, height, valid` channels of one model pixel covering frame rows `ys` and columns
/// `xs` (see the module docs); `z(i)` is pixel `i`'s world height. `None` when the range holds
/// no frame pixel.
pub(crate) fn area_channels(
    frame: &RgbdFrame,
    ys: std::ops::Range<usize>,
    xs: std::ops::Range<usize>,
    z: impl Fn(usize) -> Option<f64>,
    norm: HeightNorm,
) -> Option<[f32; 5]> {
    let w = frame.intrinsics.width_px as usize;
    let (mut rgb, mut n) = ([0.0f64; 3], 0.0f64);
    let (mut zsum, mut zn) = (0.0f64, 0usize);
    for y in ys {
        for x in xs.clone() {
            let i = y * w + x;
            for (acc, c) in rgb.iter_mut().zip(frame.color[i]) {
                *acc += f64::from(c);
            }
            n += 1.0;
            if let Some(z) = z(i) {
                zsum += z;
                zn += 1;
            }
        }
    }
    if n == 0.0 {
        return None;
    }
    let mut ch = [0.0f32; 5];
    for (c, acc) in rgb.iter().enumerate() {
        ch[c] = (acc / (n * 255.0)) as f32;
    }
    if zn > 0 {
        let z = zsum / zn as f64;
        ch[3] = ((z - norm.ref_m) / norm.scale_m).clamp(-norm.clip, norm.clip) as f32;
        ch[4] = 1.0;
    }
    Some(ch)
}

/// Writes the channels of model pixel `o` into an NCHW buffer of planes `plane` long.
pub(crate) fn put_channels(out: &mut [f32], plane: usize, o: usize, ch: &[f32]) {
    for (c, v) in ch.iter().enumerate() {
        out[c * plane + o] = *v;
    }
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
    let z = |i: usize| Some(z_world[i]).filter(|z| z.is_finite());
    for (my, &(y0, y1)) in rows.iter().enumerate() {
        for (mx, &(x0, x1)) in cols.iter().enumerate() {
            if let Some(ch) = area_channels(frame, y0..y1, x0..x1, z, norm) {
                put_channels(&mut out, plane, my * model_w + mx, &ch);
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
