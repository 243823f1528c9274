//! An [`RgbdCamera`] over capture files (layout in the crate docs): a folder watcher, with an
//! optional command that triggers each capture.

use crate::{Result, UrError};
pub use carina_core::io::capture::{CapturePaths, PoseJson};
use carina_core::io::{ReadOptions, read_point_cloud_with};
use carina_core::{CameraIntrinsics, Frame, Pose, RgbdFrame};
use carina_hal::{HalError, RgbdCamera};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The files of capture `stem` in `dir`: cloud (`.pcd`), colour (`.png`), intrinsics, pose.
pub fn capture_paths(dir: &Path, stem: &str) -> [PathBuf; 4] {
    let p = CapturePaths::new(dir, stem);
    [p.pcd(), p.color_png(), p.intrinsics_json(), p.pose_json()]
}

fn cap_err(path: &Path, message: impl Into<String>) -> UrError {
    UrError::Capture {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).map_err(|e| cap_err(path, format!("cannot read: {e}")))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(&mut de)
        .map_err(|e| cap_err(path, format!("field `{}`: {}", e.path(), e.inner())))
}

/// Reads a PNG as RGB8 (RGB or RGBA, 8-bit); returns (width, height, pixels).
pub fn read_png_rgb(path: &Path) -> Result<(u32, u32, Vec<[u8; 3]>)> {
    let file = std::fs::File::open(path).map_err(|e| cap_err(path, format!("cannot read: {e}")))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec
        .read_info()
        .map_err(|e| cap_err(path, format!("png: {e}")))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| cap_err(path, "png: image too large"))?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| cap_err(path, format!("png: {e}")))?;
    let (w, h) = (info.width, info.height);
    let n = w as usize * h as usize;
    let ch = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        other => {
            return Err(cap_err(
                path,
                format!("png: unsupported colour type {other:?}"),
            ));
        }
    };
    let data = &buf[..info.buffer_size()];
    if data.len() < n * ch {
        return Err(cap_err(path, "png: short image data"));
    }
    let px = (0..n)
        .map(|i| {
            let p = &data[i * ch..i * ch + ch];
            if ch >= 3 {
                [p[0], p[1], p[2]]
            } else {
                [p[0]; 3]
            }
        })
        .collect();
    Ok((w, h, px))
}

/// Writes an RGB8 PNG.
pub fn write_png_rgb(path: &Path, width: u32, height: u32, px: &[[u8; 3]]) -> Result<()> {
    let file =
        std::fs::File::create(path).map_err(|e| cap_err(path, format!("cannot write: {e}")))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let data: Vec<u8> = px.iter().flatten().copied().collect();
    enc.write_header()
        .and_then(|mut w| w.write_image_data(&data))
        .map_err(|e| cap_err(path, format!("png: {e}")))
}

/// Writes `frame` as capture `stem` in `dir` with the synthetic camera's writer
/// ([`carina_core::io::capture::write_capture`]: PCD, PLY, colour and depth PNG, intrinsics,
/// then the pose file that marks it complete).
pub fn write_capture(dir: &Path, stem: &str, frame: &RgbdFrame) -> Result<()> {
    Ok(carina_core::io::capture::write_capture(
        &CapturePaths::new(dir, stem),
        frame,
        None,
    )?)
}

/// Reads capture `stem` from `dir`. `scale` converts cloud units to metres.
pub fn read_capture(dir: &Path, stem: &str, scale: f64, timestamp_s: f64) -> Result<RgbdFrame> {
    read_capture_posed(dir, stem, scale, timestamp_s, None)
}

/// As [`read_capture`]; with `world_from_camera` given, the capture's `.pose.json` is not read
/// (it need not exist).
pub fn read_capture_posed(
    dir: &Path,
    stem: &str,
    scale: f64,
    timestamp_s: f64,
    world_from_camera: Option<Pose>,
) -> Result<RgbdFrame> {
    let [mut cloud_p, png_p, k_p, pose_p] = capture_paths(dir, stem);
    if !cloud_p.exists() {
        cloud_p = dir.join(format!("{stem}.ply"));
    }
    let k: CameraIntrinsics = read_json(&k_p)?;
    k.validate().map_err(|e| cap_err(&k_p, e.to_string()))?;
    let world_from_camera = match world_from_camera {
        Some(p) => p,
        None => {
            let pose: PoseJson = read_json(&pose_p)?;
            pose.to_pose(&pose_p)?
        }
    };
    let cloud = read_point_cloud_with(
        &cloud_p,
        &ReadOptions {
            scale,
            frame: Frame::Camera,
        },
    )?;
    if cloud.organized != Some((k.width_px, k.height_px)) {
        return Err(cap_err(
            &cloud_p,
            format!(
                "cloud must be organized {} x {} like the intrinsics, is {:?}",
                k.width_px, k.height_px, cloud.organized
            ),
        ));
    }
    let (w, h, color) = read_png_rgb(&png_p)?;
    if (w, h) != (k.width_px, k.height_px) {
        return Err(cap_err(
            &png_p,
            format!(
                "image is {w} x {h}, intrinsics say {} x {}",
                k.width_px, k.height_px
            ),
        ));
    }
    let depth_m: Vec<f32> = cloud
        .points_m
        .iter()
        .map(|p| {
            let ok = p.x.is_finite() && p.y.is_finite() && p.z.is_finite() && p.z > 0.0;
            if ok { p.z as f32 } else { f32::NAN }
        })
        .collect();
    Ok(RgbdFrame::new(
        color,
        depth_m,
        k,
        world_from_camera,
        timestamp_s,
    )?)
}

/// A camera that takes each capture from a folder, optionally running a trigger command first.
pub struct CaptureCamera {
    dir: PathBuf,
    command: Vec<String>,
    timeout: Duration,
    scale: f64,
    seen: Mutex<BTreeSet<String>>,
    started: Instant,
    pose_source: Option<PoseSource>,
    skip_existing: bool,
}

/// Measures `world_from_camera` at capture time (the camera arm's joints and the hand-eye
/// calibration) instead of reading it from the capture.
pub type PoseSource = Box<dyn Fn() -> Result<Pose> + Send + Sync>;

impl CaptureCamera {
    /// Watches `dir`. Captures already there are used first unless `skip_existing`.
    pub fn new(
        dir: impl Into<PathBuf>,
        command: Vec<String>,
        timeout: Duration,
        scale: f64,
        skip_existing: bool,
    ) -> Result<Self> {
        let dir = dir.into();
        if !dir.is_dir() {
            return Err(cap_err(&dir, "capture folder does not exist"));
        }
        let cam = Self {
            dir,
            command,
            timeout,
            scale,
            seen: Mutex::new(BTreeSet::new()),
            started: Instant::now(),
            pose_source: None,
            skip_existing,
        };
        if skip_existing {
            let stems = cam.complete_stems()?;
            cam.seen
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .extend(stems);
        }
        Ok(cam)
    }

    fn complete_stems(&self) -> Result<BTreeSet<String>> {
        let rd = std::fs::read_dir(&self.dir)
            .map_err(|e| cap_err(&self.dir, format!("cannot list: {e}")))?;
        Ok(rd
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                e.file_name()
                    .to_str()
                    .and_then(|n| n.strip_suffix(self.marker()))
                    .map(String::from)
            })
            .collect())
    }

    fn trigger(&self) -> Result<()> {
        let Some((prog, args)) = self.command.split_first() else {
            return Ok(());
        };
        let d = self.dir.to_string_lossy();
        let mut child = std::process::Command::new(prog)
            .args(args.iter().map(|a| a.replace("{dir}", &d)))
            .spawn()
            .map_err(|e| cap_err(Path::new(prog), format!("cannot run capture command: {e}")))?;
        let deadline = Instant::now() + self.timeout;
        loop {
            match child.try_wait() {
                Ok(Some(st)) if st.success() => return Ok(()),
                Ok(Some(st)) => {
                    return Err(cap_err(
                        Path::new(prog),
                        format!("capture command failed: {st}"),
                    ));
                }
                Ok(None) if Instant::now() > deadline => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(UrError::Timeout(format!(
                        "capture command `{prog}` ran past {:?}",
                        self.timeout
                    )));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => return Err(cap_err(Path::new(prog), format!("capture command: {e}"))),
            }
        }
    }

    /// The file whose arrival marks a capture complete (written last by the exporter): the
    /// pose, or the intrinsics when the pose is measured instead.
    fn marker(&self) -> &'static str {
        if self.pose_source.is_some() {
            ".intrinsics.json"
        } else {
            ".pose.json"
        }
    }

    /// Takes `world_from_camera` from `source`, measured just before each capture is
    /// triggered, instead of from the capture's `.pose.json`; a capture is then complete once
    /// its `.intrinsics.json` exists (the exporter writes it last).
    pub fn with_pose_source(mut self, source: PoseSource) -> Result<Self> {
        self.pose_source = Some(source);
        if self.skip_existing {
            // Captures already there, recognised by the new marker, stay skipped.
            let stems = self.complete_stems()?;
            self.seen
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .extend(stems);
        }
        Ok(self)
    }

    /// Takes the next capture.
    pub fn next_capture(&self) -> Result<RgbdFrame> {
        let measured = self.pose_source.as_ref().map(|f| f()).transpose()?;
        self.trigger()?;
        let deadline = Instant::now() + self.timeout;
        loop {
            let stems = self.complete_stems()?;
            let next = {
                let seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
                stems.into_iter().find(|s| !seen.contains(s))
            };
            if let Some(stem) = next {
                self.seen
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .insert(stem.clone());
                return read_capture_posed(
                    &self.dir,
                    &stem,
                    self.scale,
                    self.started.elapsed().as_secs_f64(),
                    measured,
                );
            }
            if Instant::now() > deadline {
                return Err(UrError::Timeout(format!(
                    "no new capture in {} within {:?}",
                    self.dir.display(),
                    self.timeout
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl RgbdCamera for CaptureCamera {
    fn capture(&self) -> carina_hal::Result<RgbdFrame> {
        self.next_capture().map_err(|e| match e {
            UrError::Timeout(m) => HalError::Timeout(m),
            other => HalError::Backend(other.to_string()),
        })
    }
}
