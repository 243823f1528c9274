//! Captures: colour (JPEG) and depth (16-bit PNG) under a pinhole at the capture pose, the boxes,
//! the predicted segmentation, the ground-truth labels and the segmentation clouds.

use crate::convert::{decimate, transform};
use crate::error::{Result, VizError};
use crate::paths;
use crate::recorder::Recorder;
use carina_core::{CameraIntrinsics, DetectionClass, LabeledBox, RgbdFrame};
use carina_perception::Segmentation;
use re_sdk_types::archetypes::{
    AnnotationContext, Boxes2D, EncodedDepthImage, EncodedImage, Pinhole, Points3D,
    SegmentationImage,
};
use re_sdk_types::components::MediaType;
use re_sdk_types::datatypes::{ChannelDatatype, ImageFormat, Rgba32};

/// Class ids of the segmentation and label images and of the boxes — the ids of
/// [`carina_core::LabelClass`], so the simulator's labels log as they are.
pub mod classes {
    use carina_core::LabelClass;
    /// Background (also plate, felt, base block).
    pub const BACKGROUND: u16 = LabelClass::Background.id() as u16;
    /// Trachea.
    pub const TRACHEA: u16 = LabelClass::Trachea.id() as u16;
    /// Tumor.
    pub const TUMOR: u16 = LabelClass::Tumor.id() as u16;
    /// Char.
    pub const CHAR: u16 = LabelClass::Char.id() as u16;
    /// Gripper.
    pub const GRIPPER: u16 = LabelClass::Gripper.id() as u16;
    /// Cautery tool.
    pub const TOOL: u16 = LabelClass::Tool.id() as u16;
}

/// Depth PNG unit (m): 0.1 mm, as the project's `_depth.png` captures (max 6.5535 m).
pub const DEPTH_UNIT_M: f64 = 1e-4;

/// The class names and colours every image and box of the recording uses.
pub(crate) fn annotation_context() -> AnnotationContext {
    AnnotationContext::new([
        (classes::BACKGROUND, "background", Rgba32::from_rgb(0, 0, 0)),
        (classes::TRACHEA, "trachea", Rgba32::from_rgb(80, 160, 255)),
        (classes::TUMOR, "tumor", Rgba32::from_rgb(255, 60, 60)),
        (classes::CHAR, "char", Rgba32::from_rgb(60, 40, 20)),
        (classes::GRIPPER, "gripper", Rgba32::from_rgb(200, 200, 60)),
        (classes::TOOL, "tool", Rgba32::from_rgb(220, 220, 220)),
    ])
}

/// The class id of a detection class.
pub fn class_id(class: DetectionClass) -> u16 {
    match class {
        DetectionClass::Trachea => classes::TRACHEA,
        DetectionClass::Tumor => classes::TUMOR,
    }
}

fn class_name(class: DetectionClass) -> &'static str {
    match class {
        DetectionClass::Trachea => "trachea",
        DetectionClass::Tumor => "tumor",
    }
}

/// The rerun pinhole of Carina intrinsics. Carina puts pixel `(u, v)`'s centre at `(u, v)`
/// (OpenCV); rerun at `(u + 0.5, v + 0.5)`, so the principal point moves by half a pixel.
pub fn pinhole(k: &CameraIntrinsics) -> Pinhole {
    Pinhole::from_focal_length_and_resolution(
        [k.fx_px as f32, k.fy_px as f32],
        [k.width_px as f32, k.height_px as f32],
    )
    .with_principal_point([(k.cx_px + 0.5) as f32, (k.cy_px + 0.5) as f32])
    .with_image_plane_distance(0.05_f32)
}

/// JPEG-encodes row-major RGB8.
pub fn encode_jpeg(color: &[[u8; 3]], k: &CameraIntrinsics, quality: u8) -> Result<Vec<u8>> {
    let err = |message: String| VizError::Encode {
        what: "colour",
        message,
    };
    let (w, h) = (
        u16::try_from(k.width_px).map_err(|e| err(e.to_string()))?,
        u16::try_from(k.height_px).map_err(|e| err(e.to_string()))?,
    );
    let mut out = Vec::new();
    let enc = jpeg_encoder::Encoder::new(&mut out, quality.clamp(1, 100));
    enc.encode(color.as_flattened(), w, h, jpeg_encoder::ColorType::Rgb)
        .map_err(|e| err(e.to_string()))?;
    Ok(out)
}

/// Encodes depth (m, NaN = none) as a 16-bit greyscale PNG in [`DEPTH_UNIT_M`] units (0 = none).
pub fn encode_depth_png(depth_m: &[f32], k: &CameraIntrinsics) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| VizError::Encode {
        what: "depth",
        message: e.to_string(),
    };
    let mut bytes = Vec::with_capacity(depth_m.len() * 2);
    for &d in depth_m {
        let units = f64::from(d) / DEPTH_UNIT_M;
        let v = if (0.5..65535.5).contains(&units) {
            units.round() as u16
        } else {
            0
        };
        bytes.extend_from_slice(&v.to_be_bytes());
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, k.width_px, k.height_px);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header().map_err(err)?;
    w.write_image_data(&bytes).map_err(err)?;
    w.finish().map_err(err)?;
    Ok(out)
}

fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<()> {
    if expected == actual {
        Ok(())
    } else {
        Err(VizError::SizeMismatch {
            what,
            expected,
            actual,
        })
    }
}

impl Recorder {
    /// Logs one capture: `world/camera` at the capture pose (`frame.world_from_camera`) with its
    /// pinhole, and the colour (JPEG) and depth (16-bit PNG) images below it.
    pub fn log_capture(&self, frame: &RgbdFrame) -> Result<()> {
        self.log_capture_at(paths::CAMERA, frame)
    }

    /// Logs one capture under the camera entity `camera` (its pose and pinhole there, the
    /// colour and depth images at `<camera>/image/{color,depth}`).
    pub fn log_capture_at(&self, camera: &str, frame: &RgbdFrame) -> Result<()> {
        let k = &frame.intrinsics;
        check_len("RgbdFrame.color", k.pixel_count(), frame.color.len())?;
        check_len("RgbdFrame.depth_m", k.pixel_count(), frame.depth_m.len())?;
        let quality = self.with(|st, _| st.options.jpeg_quality);
        let jpeg = encode_jpeg(&frame.color, k, quality)?;
        let depth = encode_depth_png(&frame.depth_m, k)?;
        let color = EncodedImage::new(jpeg).with_media_type(MediaType::jpeg());
        let depth = EncodedDepthImage::new(depth)
            .with_media_type(MediaType::png())
            .with_meter((1.0 / DEPTH_UNIT_M) as f32);
        self.with(|st, rec| {
            st.log(rec, camera, &transform(&frame.world_from_camera));
            st.log(rec, camera, &pinhole(k));
            st.log(rec, &format!("{camera}/image/color"), &color);
            st.log(rec, &format!("{camera}/image/depth"), &depth);
        });
        Ok(())
    }

    /// Logs the boxes segmentation used (class colours, `"<class> <score>"` labels).
    pub fn log_boxes(&self, boxes: &[LabeledBox]) {
        let b = Boxes2D::from_mins_and_sizes(
            boxes
                .iter()
                .map(|b| [b.bbox.min_x_px as f32, b.bbox.min_y_px as f32]),
            boxes.iter().map(|b| {
                [
                    (b.bbox.max_x_px - b.bbox.min_x_px) as f32,
                    (b.bbox.max_y_px - b.bbox.min_y_px) as f32,
                ]
            }),
        )
        .with_class_ids(boxes.iter().map(|b| class_id(b.class)))
        .with_labels(
            boxes
                .iter()
                .map(|b| format!("{} {:.2}", class_name(b.class), b.score)),
        );
        self.with(|st, rec| st.log(rec, paths::CAMERA_BOXES, &b));
    }

    /// Logs the predicted masks as one class-id image (tumor over trachea) and the trachea and
    /// tumor clouds (world frame, decimated).
    pub fn log_segmentation(&self, seg: &Segmentation) -> Result<()> {
        let (t, u) = (&seg.trachea_mask, &seg.tumor_mask);
        check_len("Segmentation.tumor_mask", t.data.len(), u.data.len())?;
        let ids: Vec<u8> = t
            .data
            .iter()
            .zip(&u.data)
            .map(|(&tr, &tu)| {
                if tu {
                    classes::TUMOR as u8
                } else if tr {
                    classes::TRACHEA as u8
                } else {
                    classes::BACKGROUND as u8
                }
            })
            .collect();
        let image = SegmentationImage::new(
            ids,
            ImageFormat::segmentation([t.width_px, t.height_px], ChannelDatatype::U8),
        )
        .with_opacity(0.5_f32);
        let max = self.with(|st, _| st.options.max_cloud_points);
        let cloud = |c: &carina_core::PointCloud, class: u16| {
            let pts = decimate(c.points_m.iter(), max);
            let n = pts.len();
            Points3D::new(pts)
                .with_radii([0.0004_f32])
                .with_class_ids(std::iter::repeat_n(class, n))
        };
        let trachea = cloud(&seg.trachea_cloud_in_world, classes::TRACHEA);
        let tumor = cloud(&seg.tumor_cloud_in_world, classes::TUMOR);
        self.with(|st, rec| {
            st.log(rec, paths::CAMERA_SEGMENTATION, &image);
            st.log(rec, paths::CLOUD_TRACHEA, &trachea);
            st.log(rec, paths::CLOUD_TUMOR, &tumor);
        });
        Ok(())
    }

    /// Logs the ground-truth label image of the last capture (row-major class ids, see
    /// [`classes`]; simulation only).
    pub fn log_truth_labels(&self, labels: &[u8], width_px: u32, height_px: u32) -> Result<()> {
        check_len(
            "truth labels",
            width_px as usize * height_px as usize,
            labels.len(),
        )?;
        let image = SegmentationImage::new(
            labels.to_vec(),
            ImageFormat::segmentation([width_px, height_px], ChannelDatatype::U8),
        )
        .with_opacity(0.5_f32);
        self.with(|st, rec| st.log(rec, paths::CAMERA_TRUTH, &image));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(w: u32, h: u32) -> CameraIntrinsics {
        CameraIntrinsics::centered(w, h, 100.0)
    }

    #[test]
    fn depth_png_round_trips_at_tenth_mm() {
        let k = k(3, 2);
        let d = [0.5f32, f32::NAN, 0.0, 0.123_45, 7.0, 1.0];
        let png = encode_depth_png(&d, &k).unwrap();
        let mut r = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        r.next_frame(&mut buf).unwrap();
        let v: Vec<u16> = buf
            .chunks(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect();
        assert_eq!(v, vec![5000, 0, 0, 1235, 0, 10000]);
    }

    #[test]
    fn jpeg_is_a_jpeg_and_small() {
        let k = k(64, 48);
        let color: Vec<[u8; 3]> = (0..64 * 48).map(|i| [(i % 256) as u8, 80, 160]).collect();
        let j = encode_jpeg(&color, &k, 85).unwrap();
        assert_eq!(&j[..2], &[0xFF, 0xD8]);
        assert!(j.len() < color.len() * 3);
    }

    #[test]
    fn capture_with_wrong_buffer_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let r = Recorder::to_file(dir.path().join("c.rrd")).unwrap();
        let mut f = RgbdFrame::new(
            vec![[0; 3]; 4],
            vec![0.5; 4],
            k(2, 2),
            carina_core::Pose::identity(),
            0.0,
        )
        .unwrap();
        f.depth_m.pop();
        let e = r.log_capture(&f).unwrap_err().to_string();
        assert!(e.contains("RgbdFrame.depth_m"), "{e}");
        assert!(r.log_truth_labels(&[0; 3], 2, 2).is_err());
    }
}
