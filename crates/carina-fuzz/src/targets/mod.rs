//! The fuzz targets: one per reader of outside data.
//!
//! | target | reader (public API) | input |
//! |---|---|---|
//! | `scene` | `carina_core::scene::Scene::load` | scene TOML |
//! | `urdf` | `carina_kinematics::read_robot` + `chain_from_robot` (the cell's chains) | URDF XML |
//! | `pcd` | `carina_core::io::read_point_cloud_bytes` | PCD: ascii, binary, binary_compressed |
//! | `ply` | `carina_core::io::read_point_cloud_bytes` | PLY: ascii, binary little/big endian |
//! | `capture_json` | `carina_core::io::capture::read_capture` | intrinsics JSON `\0` pose JSON |
//! | `capture_png` | `carina_core::io::capture::read_capture` | the colour PNG of a capture |
//! | `coco` | `carina_camera::dataset::coco::read_coco` | COCO annotations JSON |
//! | `onnx` | `carina_perception::onnx::check_model_bytes`, `check_segmenter_bytes` | ONNX model file |
//! | `ur_cell` | `carina_ur::CellConfig::load` | the UR backend's `cell.toml` |
//!
//! Each harness returns [`Verdict::Accepted`] (after checking invariants of the result) or
//! [`Verdict::Rejected`] after checking that the error names the file and a field/line; any
//! other outcome is a property violation.

mod capture;
mod clouds;
mod files;

use crate::engine::{Target, Verdict};
use std::path::PathBuf;

/// The workspace root (for the shipped seed files).
pub fn workspace_root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

/// Every target, in a fixed order.
pub fn all() -> Vec<Target> {
    vec![
        files::scene(),
        files::urdf(),
        clouds::pcd(),
        clouds::ply(),
        capture::capture_json(),
        capture::capture_png(),
        files::coco(),
        files::onnx(),
        files::ur_cell(),
    ]
}

/// The names of [`all`], without building the targets' seeds.
pub const NAMES: [&str; 9] = [
    "scene",
    "urdf",
    "pcd",
    "ply",
    "capture_json",
    "capture_png",
    "coco",
    "onnx",
    "ur_cell",
];

/// The target called `name`.
pub fn by_name(name: &str) -> Option<Target> {
    all().into_iter().find(|t| t.name == name)
}

/// Reads a shipped file as a seed (`None` if it is missing).
pub(crate) fn seed_file(rel: &str) -> Option<(String, Vec<u8>)> {
    let p = workspace_root().join(rel);
    std::fs::read(&p).ok().map(|b| (rel.to_string(), b))
}

/// Tokens as byte strings.
/// Binary dictionary tokens (bytes that are not UTF-8).
pub(crate) fn bytes_dict(tokens: &[&[u8]]) -> Vec<Vec<u8>> {
    tokens.iter().map(|t| t.to_vec()).collect()
}

/// Text dictionary tokens.
pub(crate) fn dict(tokens: &[&str]) -> Vec<Vec<u8>> {
    tokens.iter().map(|t| t.as_bytes().to_vec()).collect()
}

/// A clean rejection: the error must name the file (`file` is its name) and carry a field,
/// element or line (`field_marker` strings; one of them must appear).
pub(crate) fn rejected(err: String, file: &str, field_markers: &[&str]) -> Result<Verdict, String> {
    if !err.contains(file) {
        return Err(format!("error does not name the file `{file}`: {err}"));
    }
    if !field_markers.iter().any(|m| err.contains(m)) {
        return Err(format!(
            "error names no field/line (expected one of {field_markers:?}): {err}"
        ));
    }
    Ok(Verdict::Rejected(err))
}

/// Memory limits: a fixed allowance plus a multiple of the input size.
pub(crate) fn limit(base: usize, per_byte: usize, len: usize) -> usize {
    base + per_byte * len
}
