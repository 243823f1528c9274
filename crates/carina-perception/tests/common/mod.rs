//! Loading `datasets/synthetic_small` (shared by the integration test and the bench).
#![allow(dead_code)]

use anyhow::{Context, Result, bail};
use carina_core::io::capture::{PngPixels, read_depth_png, read_png};
use carina_core::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use carina_core::{CameraIntrinsics, Pose, RgbdFrame};
use std::path::Path;

/// One labeled frame.
pub struct Sample {
    pub stem: String,
    pub frame: RgbdFrame,
    pub label: Vec<u8>,
}

/// Every frame of the dataset folder `dir`, sorted by stem.
pub fn load(dir: &Path) -> Result<Vec<Sample>> {
    let mut stems: Vec<String> = std::fs::read_dir(dir.join("meta"))?
        .map(|e| {
            Ok(e?
                .path()
                .file_stem()
                .context("stem")?
                .to_string_lossy()
                .into_owned())
        })
        .collect::<Result<_>>()?;
    stems.sort();
    stems
        .into_iter()
        .map(|stem| {
            let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
                dir.join(format!("meta/{stem}.json")),
            )?)?;
            let k: CameraIntrinsics = serde_json::from_value(meta["intrinsics"].clone())?;
            let pose = &meta["world_from_camera"];
            let t: [f64; 3] = serde_json::from_value(pose["translation_m"].clone())?;
            let [x, y, z, w]: [f64; 4] = serde_json::from_value(pose["rotation_xyzw"].clone())?;
            let world_from_camera = Pose::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
            );
            let (w_px, h_px) = (k.width_px, k.height_px);
            let PngPixels::Rgb8(color) =
                read_png(&dir.join(format!("images/{stem}.png")), w_px, h_px)?
            else {
                bail!("{stem}: colour is not RGB8");
            };
            let depth = read_depth_png(&dir.join(format!("depth/{stem}_depth.png")), w_px, h_px)?;
            let PngPixels::Gray8(label) =
                read_png(&dir.join(format!("labels/{stem}_label.png")), w_px, h_px)?
            else {
                bail!("{stem}: label is not 8-bit grey");
            };
            let frame = RgbdFrame::new(color, depth, k, world_from_camera, 0.0)?;
            Ok(Sample { stem, frame, label })
        })
        .collect()
}

/// The frame's pixels carrying label `id`.
pub fn class_mask(s: &Sample, id: u8) -> Result<carina_core::Mask> {
    let k = &s.frame.intrinsics;
    Ok(carina_core::Mask::from_data(
        k.width_px,
        k.height_px,
        s.label.iter().map(|l| *l == id).collect(),
    )?)
}

/// The same frame at twice the resolution (each pixel repeated 2 x 2, intrinsics scaled).
pub fn upsample2(f: &RgbdFrame) -> Result<RgbdFrame> {
    let k = f.intrinsics;
    let (w, h) = (k.width_px as usize, k.height_px as usize);
    let big = CameraIntrinsics {
        width_px: k.width_px * 2,
        height_px: k.height_px * 2,
        fx_px: 2.0 * k.fx_px,
        fy_px: 2.0 * k.fy_px,
        cx_px: 2.0 * k.cx_px + 0.5,
        cy_px: 2.0 * k.cy_px + 0.5,
    };
    let idx = |i: usize| (i / (2 * w) / 2) * w + (i % (2 * w)) / 2;
    let n = 4 * w * h;
    Ok(RgbdFrame::new(
        (0..n).map(|i| f.color[idx(i)]).collect(),
        (0..n).map(|i| f.depth_m[idx(i)]).collect(),
        big,
        f.world_from_camera,
        0.0,
    )?)
}
