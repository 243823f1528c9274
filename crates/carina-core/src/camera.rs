//! Pinhole camera intrinsics and RGBD frames.

use crate::{CoreError, Frame, PointCloud, Pose, Result};
use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics of an undistorted image (pixel centres at integer + 0.5 are not used:
/// pixel `(u, v)` has its centre at `(u, v)` in these coordinates, as OpenCV does).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Focal length along x (px).
    pub fx_px: f64,
    /// Focal length along y (px).
    pub fy_px: f64,
    /// Principal point x (px).
    pub cx_px: f64,
    /// Principal point y (px).
    pub cy_px: f64,
}

impl CameraIntrinsics {
    /// An ideal pinhole of `width_px × height_px` with focal length `f_px` on both axes and the
    /// principal point at the image centre (`(w − 1) / 2, (h − 1) / 2`: pixel centres at
    /// integer coordinates).
    pub fn centered(width_px: u32, height_px: u32, f_px: f64) -> Self {
        Self {
            width_px,
            height_px,
            fx_px: f_px,
            fy_px: f_px,
            cx_px: (f64::from(width_px) - 1.0) / 2.0,
            cy_px: (f64::from(height_px) - 1.0) / 2.0,
        }
    }

    /// Checks that the intrinsics describe a real camera.
    pub fn validate(&self) -> Result<()> {
        let ctx = "CameraIntrinsics";
        if self.width_px == 0 || self.height_px == 0 {
            return Err(CoreError::invalid(ctx, "width_px/height_px", "must be > 0"));
        }
        for (name, v) in [("fx_px", self.fx_px), ("fy_px", self.fy_px)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CoreError::invalid(
                    ctx,
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        for (name, v) in [("cx_px", self.cx_px), ("cy_px", self.cy_px)] {
            if !v.is_finite() {
                return Err(CoreError::invalid(ctx, name, "must be finite"));
            }
        }
        Ok(())
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width_px as usize * self.height_px as usize
    }

    /// Projects a point in the camera optical frame to pixel coordinates.
    /// Returns `None` for points at or behind the camera (z ≤ 0).
    pub fn project(&self, point_in_camera: &Point3<f64>) -> Option<Point2<f64>> {
        if point_in_camera.z <= 0.0 {
            return None;
        }
        Some(Point2::new(
            self.fx_px * point_in_camera.x / point_in_camera.z + self.cx_px,
            self.fy_px * point_in_camera.y / point_in_camera.z + self.cy_px,
        ))
    }

    /// Unprojects pixel `(u, v)` with depth `depth_m` (along the optical axis) to a point in
    /// the camera optical frame.
    pub fn unproject(&self, pixel: &Point2<f64>, depth_m: f64) -> Point3<f64> {
        Point3::new(
            (pixel.x - self.cx_px) * depth_m / self.fx_px,
            (pixel.y - self.cy_px) * depth_m / self.fy_px,
            depth_m,
        )
    }

    /// True when pixel coordinates fall inside the image.
    pub fn contains(&self, pixel: &Point2<f64>) -> bool {
        pixel.x >= -0.5
            && pixel.y >= -0.5
            && pixel.x < self.width_px as f64 - 0.5
            && pixel.y < self.height_px as f64 - 0.5
    }
}

/// One RGBD capture: row-major colour and depth, NaN depth where no point was measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RgbdFrame {
    /// Row-major RGB8 colour, `width_px * height_px` entries.
    pub color: Vec<[u8; 3]>,
    /// Row-major depth along the optical axis (m); NaN = no measurement.
    pub depth_m: Vec<f32>,
    /// The camera's intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// The camera pose as the workflow believes it (estimated calibration).
    pub world_from_camera: Pose,
    /// Capture time (s) on the backend's clock.
    pub timestamp_s: f64,
}

impl RgbdFrame {
    /// Builds a frame, checking buffer sizes against the intrinsics.
    pub fn new(
        color: Vec<[u8; 3]>,
        depth_m: Vec<f32>,
        intrinsics: CameraIntrinsics,
        world_from_camera: Pose,
        timestamp_s: f64,
    ) -> Result<Self> {
        intrinsics.validate()?;
        let n = intrinsics.pixel_count();
        if color.len() != n {
            return Err(CoreError::SizeMismatch {
                what: "RgbdFrame.color",
                expected: n,
                actual: color.len(),
            });
        }
        if depth_m.len() != n {
            return Err(CoreError::SizeMismatch {
                what: "RgbdFrame.depth_m",
                expected: n,
                actual: depth_m.len(),
            });
        }
        Ok(Self {
            color,
            depth_m,
            intrinsics,
            world_from_camera,
            timestamp_s,
        })
    }

    /// Number of pixels with a valid (finite, positive) depth.
    pub fn valid_depth_count(&self) -> usize {
        self.depth_m
            .iter()
            .filter(|d| d.is_finite() && **d > 0.0)
            .count()
    }

    /// Depth at pixel `(u, v)`, `None` outside the image or where there is no measurement.
    pub fn depth_at(&self, u: u32, v: u32) -> Option<f64> {
        if u >= self.intrinsics.width_px || v >= self.intrinsics.height_px {
            return None;
        }
        let d = self.depth_m[(v * self.intrinsics.width_px + u) as usize];
        (d.is_finite() && d > 0.0).then_some(d as f64)
    }

    /// Converts to an organized point cloud in the camera frame (NaN where there is no depth).
    pub fn to_organized_cloud(&self) -> PointCloud {
        let w = self.intrinsics.width_px;
        let h = self.intrinsics.height_px;
        let mut points = Vec::with_capacity(self.intrinsics.pixel_count());
        for v in 0..h {
            for u in 0..w {
                let d = self.depth_m[(v * w + u) as usize];
                if d.is_finite() && d > 0.0 {
                    points.push(
                        self.intrinsics
                            .unproject(&Point2::new(u as f64, v as f64), d as f64),
                    );
                } else {
                    points.push(Point3::new(f64::NAN, f64::NAN, f64::NAN));
                }
            }
        }
        PointCloud {
            frame: Frame::Camera,
            points_m: points,
            colors: Some(self.color.clone()),
            organized: Some((w, h)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zivid_like() -> CameraIntrinsics {
        CameraIntrinsics::centered(1224, 1024, 1250.0)
    }

    #[test]
    fn project_unproject_round_trip() {
        let k = zivid_like();
        let p = Point3::new(0.031, -0.022, 0.6);
        let px = k.project(&p).unwrap();
        let back = k.unproject(&px, p.z);
        assert!((back - p).norm() < 1e-12);
    }

    #[test]
    fn behind_camera_is_not_projected() {
        assert!(zivid_like().project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn frame_rejects_wrong_buffer_sizes() {
        let k = CameraIntrinsics {
            width_px: 2,
            height_px: 2,
            ..zivid_like()
        };
        let err =
            RgbdFrame::new(vec![[0; 3]; 3], vec![0.0; 4], k, Pose::identity(), 0.0).unwrap_err();
        assert!(err.to_string().contains("RgbdFrame.color"), "{err}");
    }

    #[test]
    fn organized_cloud_keeps_nan_holes() {
        let k = CameraIntrinsics {
            width_px: 2,
            height_px: 1,
            fx_px: 1.0,
            fy_px: 1.0,
            cx_px: 0.0,
            cy_px: 0.0,
        };
        let f = RgbdFrame::new(
            vec![[1; 3]; 2],
            vec![0.5, f32::NAN],
            k,
            Pose::identity(),
            0.0,
        )
        .unwrap();
        let c = f.to_organized_cloud();
        assert_eq!(c.len(), 2);
        assert_eq!(c.valid_count(), 1);
        assert_eq!(c.organized, Some((2, 1)));
    }
}
