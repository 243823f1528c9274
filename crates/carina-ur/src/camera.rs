//! An [`RgbdCamera`] over capture files (layout in the crate docs): a folder watcher, with an
//! optional command that triggers each capture.

use crate::command::CommandFailure;
use crate::{Result, UrError};
pub use carina_core::io::capture::{CapturePaths, PoseJson};
use carina_core::io::capture::{CaptureReadOptions, read_capture_with};
use carina_core::{Pose, RgbdFrame};
use carina_hal::{HalError, RgbdCamera};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

fn cap_err(path: &Path, message: impl Into<String>) -> UrError {
    UrError::Capture {
        path: path.to_path_buf(),
        message: message.into(),
    }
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

/// Reads capture `stem` from `dir` (core's one capture reader,
/// [`carina_core::io::capture::read_capture_with`]). `scale` converts cloud units to metres.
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
    Ok(read_capture_with(
        &CapturePaths::new(dir, stem),
        &CaptureReadOptions {
            scale,
            world_from_camera,
            timestamp_s,
        },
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
        let d = self.dir.to_string_lossy();
        crate::command::run(&self.command, &[("dir", &d)], self.timeout).map_err(|f| {
            let prog = self.command.first().map_or("", String::as_str);
            match f {
                CommandFailure::TimedOut => UrError::Timeout(format!(
                    "capture command `{prog}` ran past {:?}",
                    self.timeout
                )),
                f => cap_err(Path::new(prog), format!("capture command {f}")),
            }
        })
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
