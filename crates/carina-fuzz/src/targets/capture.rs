//! Capture-set targets through `read_capture`: the intrinsics and pose JSON, and the PNGs.

use super::files::Scratch;
use super::{bytes_dict, dict, rejected};
use crate::engine::{Target, Verdict};
use carina_core::io::capture::{CapturePaths, read_capture, write_capture};
use carina_core::pose::pose_from_xyz_rpy;
use carina_core::{CameraIntrinsics, RgbdFrame};
use std::time::Duration;

/// Writes a valid 4 × 3 capture set `snap.*` into the scratch folder.
fn valid_capture(scratch: &Scratch) -> Option<CapturePaths> {
    let dir = scratch.path.parent()?.to_path_buf();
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
    let f = RgbdFrame::new(color, depth, k, pose, 0.0).ok()?;
    let paths = CapturePaths::new(dir, "snap");
    write_capture(&paths, &f, None).ok()?;
    Some(paths)
}

fn check_frame(f: &RgbdFrame) -> Result<Verdict, String> {
    let n = f.intrinsics.width_px as usize * f.intrinsics.height_px as usize;
    if f.color.len() != n || f.depth_m.len() != n {
        return Err(format!(
            "{} colours, {} depths for {} pixels",
            f.color.len(),
            f.depth_m.len(),
            n
        ));
    }
    Ok(Verdict::Accepted)
}

const MARKERS: [&str; 2] = ["field `", "cannot read file"];

/// Intrinsics and pose JSON: the input is `<intrinsics JSON>\0<pose JSON>`.
pub fn capture_json() -> Target {
    let scratch = Scratch::new("unused");
    let paths = valid_capture(&scratch);
    let mut seeds = Vec::new();
    if let Some(p) = &paths
        && let (Ok(k), Ok(pose)) = (
            std::fs::read(p.intrinsics_json()),
            std::fs::read(p.pose_json()),
        )
    {
        let mut s = k.clone();
        s.push(0);
        s.extend_from_slice(&pose);
        seeds.push(("valid 4 x 3 capture".into(), s));
        let huge = String::from_utf8_lossy(&k).replace("\"width_px\": 4", "\"width_px\": 100000");
        let mut s = huge.into_bytes();
        s.push(0);
        s.extend_from_slice(&pose);
        seeds.push(("intrinsics claiming 100000 px".into(), s));
    }
    Target {
        name: "capture_json",
        seeds,
        dict: dict(&[
            "{",
            "}",
            "[",
            "]",
            ",",
            ":",
            "\0",
            "\"width_px\":",
            "\"height_px\":",
            "\"fx_px\":",
            "\"rotation_xyzw\":",
            "\"translation_m\":",
            "4294967295",
            "1e999",
            "-0",
            "null",
            "NaN",
            "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
        ]),
        max_len: 16 << 10,
        mem_limit: |len| super::limit(1 << 20, 64, len),
        time_limit: Duration::from_millis(100),
        harness: Box::new(move |b| {
            // The capture set lives in the scratch folder: the closure owns it.
            let _folder = &scratch;
            let Some(paths) = &paths else {
                return Err("the harness could not write its capture set".into());
            };
            let (k, pose) = match b.iter().position(|&x| x == 0) {
                Some(i) => (&b[..i], &b[i + 1..]),
                None => (b, &b[..0]),
            };
            std::fs::write(paths.intrinsics_json(), k).map_err(|e| e.to_string())?;
            std::fs::write(paths.pose_json(), pose).map_err(|e| e.to_string())?;
            match read_capture(paths) {
                Ok(f) => check_frame(&f),
                Err(e) => {
                    let e = e.to_string();
                    // The error must name one of the two files.
                    let file = if e.contains("snap.pose.json") {
                        "snap.pose.json"
                    } else {
                        "snap.intrinsics.json"
                    };
                    rejected(e, file, &MARKERS)
                }
            }
        }),
    }
}

/// The colour PNG of a capture (the depth PNG goes through the same decoder).
pub fn capture_png() -> Target {
    let scratch = Scratch::new("unused");
    let paths = valid_capture(&scratch);
    let mut seeds = Vec::new();
    if let Some(p) = &paths {
        // Without the PCD the depth PNG is read too.
        let _ = std::fs::remove_file(p.pcd());
        if let Ok(png) = std::fs::read(p.color_png()) {
            seeds.push(("valid 4 x 3 colour PNG".into(), png));
        }
        if let Ok(png) = std::fs::read(p.depth_png()) {
            seeds.push(("a 16-bit depth PNG where colour is expected".into(), png));
        }
    }
    Target {
        name: "capture_png",
        seeds,
        dict: bytes_dict(&[
            b"IHDR",
            b"IDAT",
            b"IEND",
            b"PLTE",
            b"tRNS",
            b"\x00\x01\x86\xa0",
            b"\x7f\xff\xff\xff",
        ]),
        max_len: 16 << 10,
        mem_limit: |len| super::limit(1 << 20, 64, len),
        time_limit: Duration::from_millis(100),
        harness: Box::new(move |b| {
            // The capture set lives in the scratch folder: the closure owns it.
            let _folder = &scratch;
            let Some(paths) = &paths else {
                return Err("the harness could not write its capture set".into());
            };
            std::fs::write(paths.color_png(), b).map_err(|e| e.to_string())?;
            match read_capture(paths) {
                Ok(f) => check_frame(&f),
                Err(e) => rejected(e.to_string(), "snap.png", &MARKERS),
            }
        }),
    }
}
