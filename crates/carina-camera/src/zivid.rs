//! The Zivid 2+ M60 camera geometry: resolution modes and pinhole intrinsics.
//!
//! Datasheet figures (see `shared/reference/facts.md`): 2448 × 2048 px sensor, 6.75 mm lens,
//! focus distance 600 mm, field of view ≈ 579 mm wide at 600 mm. The pinhole focal length in
//! pixels follows from the field of view at the focus distance:
//!
//! `fx = fy = W · d_focus / FOV_width = 2448 · 0.600 / 0.579 ≈ 2536.8 px` (full resolution),
//!
//! which corresponds to an effective pixel pitch of `6.75 mm / 2536.8 ≈ 2.66 µm` (square pixels,
//! so `fy = fx`). The principal point is the image centre. Subsampled modes (2 × 2, 4 × 4) bin
//! `s × s` pixels: `f_s = f / s` and, with pixel centres at integer coordinates (OpenCV),
//! `c_s = (c + 0.5) / s − 0.5`. The images are undistorted (the real camera's point cloud is).

use carina_core::CameraIntrinsics;
use carina_core::scene::CameraResolution;

/// Full-resolution width (px).
pub const FULL_WIDTH_PX: u32 = 2448;
/// Full-resolution height (px).
pub const FULL_HEIGHT_PX: u32 = 2048;
/// Lens focal length (m).
pub const LENS_FOCAL_LENGTH_M: f64 = 0.00675;
/// Focus distance (m).
pub const FOCUS_DISTANCE_M: f64 = 0.600;
/// Field-of-view width at the focus distance (m).
pub const FOV_WIDTH_AT_FOCUS_M: f64 = 0.579;
/// Optimal working range (m).
pub const OPTIMAL_RANGE_M: (f64, f64) = (0.35, 0.90);

/// Full-resolution focal length (px), from the field of view at the focus distance.
pub fn full_focal_length_px() -> f64 {
    f64::from(FULL_WIDTH_PX) * FOCUS_DISTANCE_M / FOV_WIDTH_AT_FOCUS_M
}

/// Binning factor of a resolution mode (1, 2 or 4).
pub fn binning(resolution: CameraResolution) -> u32 {
    match resolution {
        CameraResolution::Full => 1,
        CameraResolution::Sub2x2 => 2,
        CameraResolution::Sub4x4 => 4,
    }
}

/// The pinhole intrinsics of the Zivid 2+ M60 in a resolution mode.
pub fn intrinsics(resolution: CameraResolution) -> CameraIntrinsics {
    let s = f64::from(binning(resolution));
    let f = full_focal_length_px() / s;
    let cx_full = (f64::from(FULL_WIDTH_PX) - 1.0) / 2.0;
    let cy_full = (f64::from(FULL_HEIGHT_PX) - 1.0) / 2.0;
    CameraIntrinsics {
        width_px: FULL_WIDTH_PX / binning(resolution),
        height_px: FULL_HEIGHT_PX / binning(resolution),
        fx_px: f,
        fy_px: f,
        cx_px: (cx_full + 0.5) / s - 0.5,
        cy_px: (cy_full + 0.5) / s - 0.5,
    }
}

/// Parses a resolution-mode name as scenes write it (`full`, `2x2`, `4x4`); the error names
/// the accepted values.
pub fn parse_resolution(name: &str) -> crate::Result<CameraResolution> {
    match name.trim().to_ascii_lowercase().as_str() {
        "full" => Ok(CameraResolution::Full),
        "2x2" => Ok(CameraResolution::Sub2x2),
        "4x4" => Ok(CameraResolution::Sub4x4),
        other => Err(crate::CameraError::invalid(
            "camera",
            "resolution",
            format!("unknown resolution mode `{other}` (expected `full`, `2x2` or `4x4`)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_have_datasheet_sizes_and_consistent_optics() {
        let full = intrinsics(CameraResolution::Full);
        assert_eq!((full.width_px, full.height_px), (2448, 2048));
        assert!((full.fx_px - 2536.8).abs() < 0.1);
        // FOV width at 600 mm comes back.
        let fov = f64::from(full.width_px) * FOCUS_DISTANCE_M / full.fx_px;
        assert!((fov - 0.579).abs() < 1e-9);
        let sub = intrinsics(CameraResolution::Sub2x2);
        assert_eq!((sub.width_px, sub.height_px), (1224, 1024));
        assert!((sub.cx_px - 611.5).abs() < 1e-12 && (sub.cy_px - 511.5).abs() < 1e-12);
        let q = intrinsics(CameraResolution::Sub4x4);
        assert_eq!((q.width_px, q.height_px), (612, 512));
        assert!((q.fx_px * 4.0 - full.fx_px).abs() < 1e-9);
        // Effective pixel pitch is a plausible CMOS pitch (2–4 µm).
        let pitch = LENS_FOCAL_LENGTH_M / full.fx_px;
        assert!((2.0e-6..4.0e-6).contains(&pitch), "{pitch}");
    }

    #[test]
    fn unknown_mode_is_a_clear_error() {
        let err = parse_resolution("8x8").unwrap_err().to_string();
        assert!(err.contains("resolution") && err.contains("8x8"), "{err}");
        assert_eq!(parse_resolution("4X4").unwrap(), CameraResolution::Sub4x4);
    }
}
