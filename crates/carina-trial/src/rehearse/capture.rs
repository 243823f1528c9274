//! Writing a rendered frame as a camera SDK's export would: PCD, PLY, colour and depth PNG,
//! then the intrinsics that mark it complete; no pose file (the trial takes the pose from the
//! UR5's joints and the hand-eye calibration).

use crate::{Result, TrialError};
use carina_camera::SyntheticFrame;
use carina_core::io::capture::{CapturePaths, write_capture};
use std::path::Path;

/// Writes `frame` as capture `stem` in `dir`: each file is written in a staging folder and
/// moved in, the intrinsics last, so a reader never sees a half-written capture.
pub fn write_rehearsal_capture(dir: &Path, stem: &str, frame: &SyntheticFrame) -> Result<()> {
    let staging = dir.join(".rehearse-staging");
    let io = |what: &Path, e: std::io::Error| {
        TrialError::Refused(format!("rehearsal capture {}: {e}", what.display()))
    };
    std::fs::create_dir_all(&staging).map_err(|e| io(&staging, e))?;
    let paths = CapturePaths::new(&staging, stem);
    let rgbd = frame
        .to_rgbd(frame.world_from_camera, 0.0)
        .map_err(|e| TrialError::Refused(format!("rehearsal capture {stem}: {e}")))?;
    write_capture(&paths, &rgbd, None)?;
    let _ = std::fs::remove_file(paths.pose_json());
    let files = [
        paths.pcd(),
        paths.ply(),
        paths.color_png(),
        paths.depth_png(),
        paths.intrinsics_json(),
    ];
    for f in files {
        let Some(name) = f.file_name() else { continue };
        let to = dir.join(name);
        std::fs::rename(&f, &to).map_err(|e| io(&to, e))?;
    }
    Ok(())
}
