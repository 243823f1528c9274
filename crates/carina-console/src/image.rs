//! The pictures the page shows: the capture as PNG, the masks as a translucent overlay, the
//! planned path projected into the capture.

use carina_core::{CameraIntrinsics, CutPath, Frame, Mask, Pose, RgbdFrame};

/// Trachea overlay colour (RGBA).
const TRACHEA_RGBA: [u8; 4] = [40, 140, 255, 90];
/// Tumor overlay colour (RGBA).
const TUMOR_RGBA: [u8; 4] = [255, 60, 40, 120];

fn encode(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().ok()?;
        w.write_image_data(data).ok()?;
    }
    Some(out)
}

/// The frame's colour image as PNG (`None` if encoding failed).
pub(crate) fn capture_png(frame: &RgbdFrame) -> Option<Vec<u8>> {
    let k = &frame.intrinsics;
    let data: Vec<u8> = frame.color.iter().flatten().copied().collect();
    encode(k.width_px, k.height_px, png::ColorType::Rgb, &data)
}

/// The trachea and tumor masks as one RGBA overlay (tumor over trachea).
pub(crate) fn overlay_png(trachea: &Mask, tumor: &Mask) -> Option<Vec<u8>> {
    let (w, h) = (trachea.width_px, trachea.height_px);
    if (tumor.width_px, tumor.height_px) != (w, h) {
        return None;
    }
    let mut data = vec![0u8; w as usize * h as usize * 4];
    for (n, px) in data.chunks_exact_mut(4).enumerate() {
        if tumor.data[n] {
            px.copy_from_slice(&TUMOR_RGBA);
        } else if trachea.data[n] {
            px.copy_from_slice(&TRACHEA_RGBA);
        }
    }
    encode(w, h, png::ColorType::Rgba, &data)
}

/// The path's tip positions in the pixels of a camera at `world_from_camera` (those in front
/// of it); empty for a path not in the world frame.
pub(crate) fn project_path(
    path: &CutPath,
    world_from_camera: &Pose,
    intrinsics: &CameraIntrinsics,
) -> Vec<[f64; 2]> {
    if path.frame != Frame::World {
        return Vec::new();
    }
    let camera_from_world = world_from_camera.inverse();
    path.frame_from_tip
        .iter()
        .filter_map(|p| {
            let c = camera_from_world * nalgebra::Point3::from(p.translation.vector);
            intrinsics.project(&c).map(|q| [q.x, q.y])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn a_point_ahead_of_the_camera_lands_where_the_pinhole_puts_it() {
        let k = CameraIntrinsics {
            width_px: 40,
            height_px: 30,
            fx_px: 100.0,
            fy_px: 100.0,
            cx_px: 20.0,
            cy_px: 15.0,
        };
        let frame = RgbdFrame::new(
            vec![[0; 3]; 1200],
            vec![f32::NAN; 1200],
            k,
            Pose::identity(),
            0.0,
        )
        .unwrap();
        let tip = |x: f64, y: f64, z: f64| {
            Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
        };
        let path = CutPath {
            frame: Frame::World,
            frame_from_tip: vec![tip(0.01, -0.02, 0.5), tip(0.0, 0.0, -0.5)],
            speed_m_per_s: 0.002,
            power_w: 24.0,
        };
        let px = project_path(&path, &frame.world_from_camera, &k);
        assert_eq!(px.len(), 1, "the point behind the camera is dropped");
        assert!((px[0][0] - 22.0).abs() < 1e-9 && (px[0][1] - 11.0).abs() < 1e-9);
        let png = capture_png(&frame).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
