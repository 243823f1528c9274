//! The capture folder shared by the synthetic camera (`carina-camera`) and the real-camera
//! backend (`carina-ur`): one snapshot is a set of files `<dir>/<stem>.*`.
//!
//! | file | content |
//! |---|---|
//! | `<stem>.pcd` | organized cloud, `x y z rgb`, f32, metres, **camera optical frame**, NaN where no point (binary PCD) |
//! | `<stem>.ply` | the same cloud as binary little-endian PLY (`obj_info num_cols/num_rows` grid) |
//! | `<stem>.png` | colour, RGB8 |
//! | `<stem>_depth.png` | depth along the optical axis, 16-bit grey, units of [`DEPTH_PNG_UNIT_M`] (0.1 mm), 0 = no point; ranges ≥ 6.5535 m are written as 0 |
//! | `<stem>_label.png` | optional 8-bit class image (synthetic captures only) |
//! | `<stem>.intrinsics.json` | [`CameraIntrinsics`] as serde JSON |
//! | `<stem>.pose.json` | `world_from_camera` as [`PoseJson`] |
//!
//! [`read_capture`] rebuilds an [`RgbdFrame`]; depth comes from the PCD's `z` when the PCD is
//! there (exact to f32) and from the 16-bit PNG otherwise (quantized to 0.1 mm).
//!
//! **Bounds.** JSON files are read up to [`MAX_JSON_BYTES`] (serde_json also limits nesting to
//! 128 levels); the intrinsics' image size must be within [`MAX_IMAGE_SIDE_PX`] per side and
//! [`MAX_IMAGE_PIXELS`] in all (the Zivid 2+ M60 at full resolution is 2448 × 2048); a PNG's
//! header is checked against the expected size *before* its pixels are allocated or decoded,
//! so a PNG claiming 10⁵ × 10⁵ pixels is an error naming the file and the size, not a 30 GB
//! allocation. The point clouds follow [`crate::io`]'s bounds.

use crate::io::{PcdFormat, PlyFormat, Precision, ReadOptions, WriteOptions, parse_err};
use crate::{CameraIntrinsics, CoreError, Frame, Pose, Result, RgbdFrame};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Largest JSON file (intrinsics, pose) the capture reader accepts (bytes).
pub const MAX_JSON_BYTES: u64 = 1 << 20;
/// Largest image side (px) the capture and dataset readers accept.
pub const MAX_IMAGE_SIDE_PX: u32 = 16_384;
/// Largest image (pixels) the capture and dataset readers accept: 32 Mpx, > 6 × the Zivid 2+
/// M60's 2448 × 2048.
pub const MAX_IMAGE_PIXELS: u64 = 32 << 20;

/// Checks an image size against [`MAX_IMAGE_SIDE_PX`] and [`MAX_IMAGE_PIXELS`]; the error
/// names `path`, `field` and the limit.
pub fn check_image_size(path: &Path, field: &str, width_px: u32, height_px: u32) -> Result<()> {
    if width_px == 0 || height_px == 0 {
        return Err(parse_err(
            path,
            field,
            format!("image size {width_px} x {height_px} px is empty"),
        ));
    }
    if width_px > MAX_IMAGE_SIDE_PX
        || height_px > MAX_IMAGE_SIDE_PX
        || u64::from(width_px) * u64::from(height_px) > MAX_IMAGE_PIXELS
    {
        return Err(parse_err(
            path,
            field,
            format!(
                "image size {width_px} x {height_px} px exceeds the limit ({MAX_IMAGE_SIDE_PX} px a side, {MAX_IMAGE_PIXELS} px in all)"
            ),
        ));
    }
    Ok(())
}

/// Unit of the 16-bit depth PNG (m): 0.1 mm.
pub const DEPTH_PNG_UNIT_M: f64 = 1e-4;

/// `world_from_camera` as written to `<stem>.pose.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseJson {
    /// Always `"world_from_camera"`.
    pub transform: String,
    /// Translation (m).
    pub translation_m: [f64; 3],
    /// Rotation quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
    /// The same transform as a row-major 4 × 4 matrix (for tools that want one).
    pub matrix_row_major: [[f64; 4]; 4],
}

impl PoseJson {
    /// Describes `world_from_camera`.
    pub fn from_pose(world_from_camera: &Pose) -> Self {
        let t = world_from_camera.translation.vector;
        let q = world_from_camera.rotation.quaternion();
        let m = world_from_camera.to_homogeneous();
        let mut rows = [[0.0; 4]; 4];
        for (r, row) in rows.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = m[(r, c)];
            }
        }
        Self {
            transform: "world_from_camera".into(),
            translation_m: [t.x, t.y, t.z],
            rotation_xyzw: [q.i, q.j, q.k, q.w],
            matrix_row_major: rows,
        }
    }

    /// The pose (from translation + quaternion); errors name `path` and the field.
    pub fn to_pose(&self, path: &Path) -> Result<Pose> {
        let [x, y, z, w] = self.rotation_xyzw;
        let n = (x * x + y * y + z * z + w * w).sqrt();
        if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
            return Err(parse_err(
                path,
                "rotation_xyzw",
                format!("not a unit quaternion (norm {n})"),
            ));
        }
        if !self.translation_m.iter().all(|v| v.is_finite()) {
            return Err(parse_err(path, "translation_m", "values must be finite"));
        }
        let [tx, ty, tz] = self.translation_m;
        Ok(Pose::from_parts(
            Translation3::new(tx, ty, tz),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        ))
    }
}

/// The paths of one capture set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CapturePaths {
    /// Folder.
    pub dir: PathBuf,
    /// File stem.
    pub stem: String,
}

impl CapturePaths {
    /// The set `<dir>/<stem>.*`.
    pub fn new(dir: impl Into<PathBuf>, stem: impl Into<String>) -> Self {
        Self {
            dir: dir.into(),
            stem: stem.into(),
        }
    }
    fn with(&self, suffix: &str) -> PathBuf {
        self.dir.join(format!("{}{suffix}", self.stem))
    }
    /// `<stem>.pcd`.
    pub fn pcd(&self) -> PathBuf {
        self.with(".pcd")
    }
    /// `<stem>.ply`.
    pub fn ply(&self) -> PathBuf {
        self.with(".ply")
    }
    /// `<stem>.png` (colour).
    pub fn color_png(&self) -> PathBuf {
        self.with(".png")
    }
    /// `<stem>_depth.png`.
    pub fn depth_png(&self) -> PathBuf {
        self.with("_depth.png")
    }
    /// `<stem>_label.png`.
    pub fn label_png(&self) -> PathBuf {
        self.with("_label.png")
    }
    /// `<stem>.intrinsics.json`.
    pub fn intrinsics_json(&self) -> PathBuf {
        self.with(".intrinsics.json")
    }
    /// `<stem>.pose.json`.
    pub fn pose_json(&self) -> PathBuf {
        self.with(".pose.json")
    }
}

/// Decoded PNG pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PngPixels {
    /// 8-bit RGB.
    Rgb8(Vec<[u8; 3]>),
    /// 8-bit grey.
    Gray8(Vec<u8>),
    /// 16-bit grey.
    Gray16(Vec<u16>),
}

/// Writes the full capture set (PCD, PLY, colour, depth, optional label, intrinsics, pose).
///
/// The five image/cloud files are encoded and written concurrently (scoped threads, one per
/// file); on failure the error of the first failing file in the order PCD, PLY, colour,
/// depth, label is returned, as a sequential write would.
pub fn write_capture(paths: &CapturePaths, frame: &RgbdFrame, label: Option<&[u8]>) -> Result<()> {
    let k = frame.intrinsics;
    k.validate()?;
    std::fs::create_dir_all(&paths.dir).map_err(|source| CoreError::Io {
        path: paths.dir.clone(),
        source,
    })?;
    let (w, h) = (k.width_px, k.height_px);
    let results: Vec<Result<()>> = std::thread::scope(|s| {
        let clouds = s.spawn(|| -> [Result<()>; 2] {
            let cloud = frame.to_organized_cloud();
            let opts = WriteOptions {
                precision: Precision::F32,
                scale: 1.0,
            };
            let ply = std::thread::scope(|s2| {
                let ply = s2.spawn(|| {
                    crate::io::write_ply_with(
                        paths.ply(),
                        &cloud,
                        PlyFormat::BinaryLittleEndian,
                        &opts,
                    )
                });
                let pcd = crate::io::write_pcd_with(paths.pcd(), &cloud, PcdFormat::Binary, &opts);
                (pcd, ply.join())
            });
            match ply {
                (pcd, Ok(ply)) => [pcd, ply],
                (pcd, Err(_)) => [pcd, Err(thread_failed(&paths.ply()))],
            }
        });
        let color = s.spawn(|| {
            write_png(
                &paths.color_png(),
                w,
                h,
                png::ColorType::Rgb,
                png::BitDepth::Eight,
                frame.color.as_flattened(),
            )
        });
        let depth = s.spawn(|| write_depth_png(&paths.depth_png(), w, h, &frame.depth_m));
        let label = label.map(|l| {
            if l.len() != k.pixel_count() {
                return Err(CoreError::SizeMismatch {
                    what: "capture label image",
                    expected: k.pixel_count(),
                    actual: l.len(),
                });
            }
            write_png(
                &paths.label_png(),
                w,
                h,
                png::ColorType::Grayscale,
                png::BitDepth::Eight,
                l,
            )
        });
        let mut out: Vec<Result<()>> = match clouds.join() {
            Ok(r) => r.into(),
            Err(_) => vec![Err(thread_failed(&paths.pcd()))],
        };
        out.push(
            color
                .join()
                .unwrap_or_else(|_| Err(thread_failed(&paths.color_png()))),
        );
        out.push(
            depth
                .join()
                .unwrap_or_else(|_| Err(thread_failed(&paths.depth_png()))),
        );
        out.extend(label);
        out
    });
    for r in results {
        r?;
    }
    write_json(&paths.intrinsics_json(), &k)?;
    write_json(
        &paths.pose_json(),
        &PoseJson::from_pose(&frame.world_from_camera),
    )
}

fn thread_failed(path: &Path) -> CoreError {
    parse_err(path, "<writer>", "the writer thread panicked")
}

/// How [`read_capture_with`] reads a capture set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureReadOptions {
    /// Factor from the cloud file's units to metres (0.001 for a camera SDK's millimetres).
    pub scale: f64,
    /// The camera pose, when it is known otherwise (measured from the arm's joints and the
    /// hand-eye calibration); `None` reads `<stem>.pose.json`, which then must exist.
    pub world_from_camera: Option<Pose>,
    /// The frame's timestamp (s).
    pub timestamp_s: f64,
}

impl Default for CaptureReadOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            world_from_camera: None,
            timestamp_s: 0.0,
        }
    }
}

/// Reads a capture set back into an [`RgbdFrame`] with default [`CaptureReadOptions`]
/// (metres, the pose file, timestamp 0).
pub fn read_capture(paths: &CapturePaths) -> Result<RgbdFrame> {
    read_capture_with(paths, &CaptureReadOptions::default())
}

/// Reads a capture set — the one reader of the synthetic camera's sets and of a real camera's
/// exports: the intrinsics (whose image size every other file must have), the pose (file or
/// `opts`), the colour PNG (8/16-bit RGB, RGBA, grey or palette, reduced to 8-bit RGB) and the
/// depth, from the organized `<stem>.pcd`, else `<stem>.ply`, else the 16-bit depth PNG. A cloud
/// point with any non-finite coordinate or z ≤ 0 is no depth.
pub fn read_capture_with(paths: &CapturePaths, opts: &CaptureReadOptions) -> Result<RgbdFrame> {
    let ipath = paths.intrinsics_json();
    let k: CameraIntrinsics = read_json(&ipath)?;
    k.validate()
        .map_err(|e| parse_err(&ipath, "<root>", e.to_string()))?;
    check_image_size(&ipath, "width_px/height_px", k.width_px, k.height_px)?;
    let pose = match opts.world_from_camera {
        Some(p) => p,
        None => {
            let ppath = paths.pose_json();
            read_json::<PoseJson>(&ppath)?.to_pose(&ppath)?
        }
    };
    let color = read_color_png(&paths.color_png(), k.width_px, k.height_px)?;
    let cloud_path = [paths.pcd(), paths.ply()].into_iter().find(|p| p.exists());
    let depth_m = match cloud_path {
        Some(cpath) => {
            let cloud = crate::io::read_point_cloud_with(
                &cpath,
                &ReadOptions {
                    scale: opts.scale,
                    frame: Frame::Camera,
                },
            )?;
            if cloud.organized != Some((k.width_px, k.height_px)) {
                return Err(parse_err(
                    &cpath,
                    "WIDTH/HEIGHT",
                    format!(
                        "grid {:?} does not match the intrinsics {} x {}",
                        cloud.organized, k.width_px, k.height_px
                    ),
                ));
            }
            cloud
                .points_m
                .iter()
                .map(|p| {
                    let ok = p.x.is_finite() && p.y.is_finite() && p.z.is_finite() && p.z > 0.0;
                    if ok { p.z as f32 } else { f32::NAN }
                })
                .collect()
        }
        None => read_depth_png(&paths.depth_png(), k.width_px, k.height_px)?,
    };
    RgbdFrame::new(color, depth_m, k, pose, opts.timestamp_s)
}

/// Reads a colour PNG of the expected size as 8-bit RGB, whatever its colour type: palette
/// expanded, 16-bit reduced to 8, alpha dropped, grey replicated. The size is checked from the
/// header before any pixel is decoded.
pub fn read_color_png(path: &Path, width_px: u32, height_px: u32) -> Result<Vec<[u8; 3]>> {
    let t = png::Transformations::EXPAND | png::Transformations::STRIP_16;
    let (info, data) = decode_png(path, width_px, height_px, t)?;
    let ch = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        c => return Err(parse_err(path, "color type", format!("unsupported {c:?}"))),
    };
    let n = width_px as usize * height_px as usize;
    if data.len() < n * ch {
        return Err(parse_err(path, "png", "short image data"));
    }
    Ok(data
        .chunks_exact(ch)
        .take(n)
        .map(|p| {
            if ch >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            }
        })
        .collect())
}

/// Writes depth (m, NaN = none) as a 16-bit PNG in [`DEPTH_PNG_UNIT_M`] units.
pub fn write_depth_png(path: &Path, width_px: u32, height_px: u32, depth_m: &[f32]) -> Result<()> {
    let mut bytes = Vec::with_capacity(depth_m.len() * 2);
    for &d in depth_m {
        let units = f64::from(d) / DEPTH_PNG_UNIT_M;
        let v = if units.is_finite() && units > 0.0 && units < 65535.5 {
            units.round() as u16
        } else {
            0
        };
        bytes.extend_from_slice(&v.to_be_bytes());
    }
    write_png(
        path,
        width_px,
        height_px,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

/// Reads a 16-bit depth PNG back to metres (NaN where 0).
pub fn read_depth_png(path: &Path, width_px: u32, height_px: u32) -> Result<Vec<f32>> {
    match read_png(path, width_px, height_px)? {
        PngPixels::Gray16(v) => Ok(v
            .iter()
            .map(|&u| {
                if u == 0 {
                    f32::NAN
                } else {
                    (f64::from(u) * DEPTH_PNG_UNIT_M) as f32
                }
            })
            .collect()),
        _ => Err(parse_err(path, "color type", "expected 16-bit greyscale")),
    }
}

/// Encodes raw pixel bytes (big-endian for 16-bit) as PNG.
pub fn write_png(
    path: &Path,
    width_px: u32,
    height_px: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    bytes: &[u8],
) -> Result<()> {
    let io_err = |source: std::io::Error| CoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io_err)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), width_px, height_px);
    enc.set_color(color);
    enc.set_depth(depth);
    // fdeflate with adaptive row filters: several times faster than zlib level 6
    // (`Balanced`) for files a little larger; the pixels are the same.
    enc.set_compression(png::Compression::Fast);
    let png_err = |e: png::EncodingError| parse_err(path, "png", e.to_string());
    let mut writer = enc.write_header().map_err(png_err)?;
    writer.write_image_data(bytes).map_err(png_err)?;
    writer.finish().map_err(png_err)
}

/// Decodes the PNG `path` of the expected size (checked from the header first, and against the
/// image limits) with the decoder transformations `t`: the frame's info and its bytes.
fn decode_png(
    path: &Path,
    width_px: u32,
    height_px: u32,
    t: png::Transformations,
) -> Result<(png::OutputInfo, Vec<u8>)> {
    check_image_size(path, "expected size", width_px, height_px)?;
    let file = std::fs::File::open(path).map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let dec_err = |e: png::DecodingError| parse_err(path, "png", e.to_string());
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(t);
    let mut reader = decoder.read_info().map_err(dec_err)?;
    let (w, h) = (reader.info().width, reader.info().height);
    if (w, h) != (width_px, height_px) {
        return Err(parse_err(
            path,
            "size",
            format!("{w} x {h} px, expected {width_px} x {height_px}"),
        ));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| parse_err(path, "png", "image too large"))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(dec_err)?;
    if (info.width, info.height) != (width_px, height_px) {
        return Err(parse_err(
            path,
            "size",
            format!(
                "{} x {} px, expected {width_px} x {height_px}",
                info.width, info.height
            ),
        ));
    }
    buf.truncate(info.buffer_size());
    Ok((info, buf))
}

/// Decodes an 8-bit RGB, 8-bit grey or 16-bit grey PNG, checking its size (against the
/// expected size and the [limits](self) — from the header, before any pixel is allocated).
pub fn read_png(path: &Path, width_px: u32, height_px: u32) -> Result<PngPixels> {
    let (info, buf) = decode_png(path, width_px, height_px, png::Transformations::IDENTITY)?;
    let data = &buf[..];
    match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => Ok(PngPixels::Rgb8(
            data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        )),
        (png::ColorType::Grayscale, png::BitDepth::Eight) => Ok(PngPixels::Gray8(data.to_vec())),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen) => Ok(PngPixels::Gray16(
            data.chunks_exact(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .collect(),
        )),
        (c, d) => Err(parse_err(
            path,
            "color type",
            format!("unsupported {c:?} {d:?}"),
        )),
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| parse_err(path, "<root>", e.to_string()))?;
    crate::io::write_bytes(path, text.as_bytes())
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = crate::io::read_bytes_limited(path, MAX_JSON_BYTES)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        parse_err(
            path,
            format!("byte {}", e.utf8_error().valid_up_to()),
            "not UTF-8 text",
        )
    })?;
    serde_json::from_str(&text).map_err(|e| {
        parse_err(
            path,
            format!("line {} column {}", e.line(), e.column()),
            e.to_string(),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::pose_from_xyz_rpy;

    #[test]
    fn capture_set_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let k = CameraIntrinsics::centered(4, 3, 5.0);
        let depth: Vec<f32> = (0..12)
            .map(|i| {
                if i % 5 == 0 {
                    f32::NAN
                } else {
                    0.4 + 0.01 * i as f32
                }
            })
            .collect();
        let color: Vec<[u8; 3]> = (0..12)
            .map(|i| [i as u8, 2 * i as u8, 255 - i as u8])
            .collect();
        let pose = pose_from_xyz_rpy([0.1, -0.2, 0.5], [3.0, 0.1, -0.4]);
        let f = RgbdFrame::new(color, depth, k, pose, 0.0).unwrap();
        let paths = CapturePaths::new(dir.path(), "snap");
        let label: Vec<u8> = (0..12).map(|i| (i % 6) as u8).collect();
        write_capture(&paths, &f, Some(&label)).unwrap();
        let back = read_capture(&paths).unwrap();
        assert_eq!(back.color, f.color);
        assert_eq!(back.valid_depth_count(), f.valid_depth_count());
        for (a, b) in back.depth_m.iter().zip(&f.depth_m) {
            assert!(a.is_nan() == b.is_nan() && (a.is_nan() || (a - b).abs() < 1e-6));
        }
        let (dt, dr) = crate::pose::pose_distance(&back.world_from_camera, &pose);
        assert!(dt < 1e-12 && dr < 1e-9);
        assert_eq!(
            read_png(&paths.label_png(), 4, 3).unwrap(),
            PngPixels::Gray8(label)
        );
        let d16 = read_depth_png(&paths.depth_png(), 4, 3).unwrap();
        assert!((d16[1] - 0.41).abs() < 0.6e-4 && d16[0].is_nan());
        // Without the PCD the depth PNG is used (0.1 mm quantization).
        std::fs::remove_file(paths.pcd()).unwrap();
        let png_only = read_capture(&paths).unwrap();
        assert!((png_only.depth_m[2] - 0.42).abs() < 0.6e-4);
        // A wrong size is a clear error naming the file.
        let err = read_png(&paths.color_png(), 5, 3).unwrap_err().to_string();
        assert!(
            err.contains("snap.png") && err.contains("expected 5 x 3"),
            "{err}"
        );
    }
}
