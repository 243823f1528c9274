//! Point clouds tagged with the frame they are expressed in.

use crate::{Frame, Pose};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// A point cloud in metres. Organized clouds (from a camera) keep one entry per pixel, with
/// NaN coordinates where no point was measured; unorganized clouds hold only valid points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointCloud {
    /// The frame every point is expressed in.
    pub frame: Frame,
    /// The points (m). NaN marks a missing point in an organized cloud.
    pub points_m: Vec<Point3<f64>>,
    /// Optional per-point RGB8 colour (same length as `points_m`).
    pub colors: Option<Vec<[u8; 3]>>,
    /// `(width, height)` for an organized cloud; `None` for an unorganized one.
    pub organized: Option<(u32, u32)>,
}

impl PointCloud {
    /// An unorganized cloud without colour.
    pub fn new(frame: Frame, points_m: Vec<Point3<f64>>) -> Self {
        Self {
            frame,
            points_m,
            colors: None,
            organized: None,
        }
    }

    /// Number of entries (valid or not).
    pub fn len(&self) -> usize {
        self.points_m.len()
    }

    /// True when the cloud has no entries.
    pub fn is_empty(&self) -> bool {
        self.points_m.is_empty()
    }

    /// Number of points with all-finite coordinates.
    pub fn valid_count(&self) -> usize {
        self.points_m.iter().filter(|p| is_valid(p)).count()
    }

    /// Iterates the valid (finite) points.
    pub fn valid_points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.points_m.iter().filter(|p| is_valid(p))
    }

    /// Returns an unorganized copy holding only the valid points (colours kept in step).
    pub fn to_unorganized(&self) -> PointCloud {
        let keep: Vec<usize> = (0..self.len())
            .filter(|&i| is_valid(&self.points_m[i]))
            .collect();
        PointCloud {
            frame: self.frame,
            points_m: keep.iter().map(|&i| self.points_m[i]).collect(),
            colors: self
                .colors
                .as_ref()
                .map(|c| keep.iter().map(|&i| c[i]).collect()),
            organized: None,
        }
    }

    /// Re-expresses the cloud in another frame: `new_from_old` maps the current frame to `frame`.
    pub fn transformed(&self, new_from_old: &Pose, frame: Frame) -> PointCloud {
        PointCloud {
            frame,
            points_m: self
                .points_m
                .iter()
                .map(|p| if is_valid(p) { new_from_old * p } else { *p })
                .collect(),
            colors: self.colors.clone(),
            organized: self.organized,
        }
    }
}

fn is_valid(p: &Point3<f64>) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn transform_moves_valid_points_and_keeps_frame_tag() {
        let c = PointCloud::new(
            Frame::Camera,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(f64::NAN, 0.0, 0.0)],
        );
        let t = Pose::from_parts(Translation3::new(0.0, 0.0, 1.0), Default::default());
        let w = c.transformed(&t, Frame::World);
        assert_eq!(w.frame, Frame::World);
        assert_eq!(w.points_m[0], Point3::new(1.0, 2.0, 4.0));
        assert!(w.points_m[1].x.is_nan());
        assert_eq!(w.to_unorganized().len(), 1);
    }
}
