//! The electrode's pixels in a capture taken with the tool in view: the pixels whose colour
//! has the electrode's chromaticity, with a valid depth, whose point lies within a sphere
//! around where the tool should be.

use crate::Result;
use crate::geometry::masked_cloud;
use carina_core::nalgebra::Point3;
use carina_core::{Mask, PointCloud, RgbdFrame};

/// Largest distance in linear-RGB chromaticity from the electrode's own for a pixel to count
/// as the electrode: the tool's texture and shading change its brightness, not its hue, and
/// tissue, char, steel and felt all lie more than three times this far away.
pub const TOOL_CHROMA_TOLERANCE: f64 = 0.08;
/// Darkest pixel (linear RGB sum) whose chromaticity is trusted: below it the colour is noise.
pub const MIN_TOOL_BRIGHTNESS: f64 = 0.03;

/// Linear RGB of an sRGB8 pixel (γ 2.2).
fn linear(c: [u8; 3]) -> [f64; 3] {
    c.map(|v| (f64::from(v) / 255.0).powf(2.2))
}

/// The mask of pixels whose colour has chromaticity `chroma` (r, g, b summing to 1) within
/// [`TOOL_CHROMA_TOLERANCE`].
pub fn tool_color_mask(frame: &RgbdFrame, chroma: [f64; 3]) -> Mask {
    let k = &frame.intrinsics;
    let data = frame
        .color
        .iter()
        .map(|&c| {
            let l = linear(c);
            let sum: f64 = l.iter().sum();
            sum >= MIN_TOOL_BRIGHTNESS && {
                let d2: f64 = (0..3).map(|i| (l[i] / sum - chroma[i]).powi(2)).sum();
                d2.sqrt() <= TOOL_CHROMA_TOLERANCE
            }
        })
        .collect();
    Mask {
        width_px: k.width_px,
        height_px: k.height_px,
        data,
    }
}

/// The electrode's points (world frame, as the frame places them) within `radius_m` of
/// `center_in_world`.
pub fn tool_points(
    frame: &RgbdFrame,
    chroma: [f64; 3],
    center_in_world: &Point3<f64>,
    radius_m: f64,
) -> Result<PointCloud> {
    let mut cloud = masked_cloud(frame, &tool_color_mask(frame, chroma))?;
    let inside = |p: &Point3<f64>| (p - center_in_world).norm() <= radius_m;
    if let Some(colors) = cloud.colors.take() {
        let (points, colors) = cloud
            .points_m
            .iter()
            .zip(colors)
            .filter(|(p, _)| inside(p))
            .map(|(p, c)| (*p, c))
            .unzip();
        cloud.points_m = points;
        cloud.colors = Some(colors);
    } else {
        cloud.points_m.retain(inside);
    }
    Ok(cloud)
}
