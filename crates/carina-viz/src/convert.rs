//! nalgebra → rerun conversions and decimation.

use carina_core::Pose;
use nalgebra::Point3;
use re_sdk_types::archetypes::Transform3D;
use re_sdk_types::datatypes::Quaternion;

/// `a_from_b` as a rerun transform of entity `b` relative to its parent `a` (f32: display only).
pub fn transform(a_from_b: &Pose) -> Transform3D {
    let t = a_from_b.translation.vector;
    let q = a_from_b.rotation.coords; // (x, y, z, w)
    Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

/// A point as rerun's f32 triple.
pub fn p3(p: &Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// The stride that keeps at most `max` of `n` items (1 keeps all).
pub fn stride(n: usize, max: usize) -> usize {
    if max == 0 {
        n.max(1)
    } else {
        n.div_ceil(max).max(1)
    }
}

/// Every `stride(n, max)`-th finite point, at most `max` of them, as f32 triples.
pub fn decimate<'a>(
    points: impl ExactSizeIterator<Item = &'a Point3<f64>>,
    max: usize,
) -> Vec<[f32; 3]> {
    let s = stride(points.len(), max);
    points
        .step_by(s)
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .map(p3)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stride_keeps_at_most_max() {
        assert_eq!(stride(10, 20), 1);
        assert_eq!(stride(100, 10), 10);
        assert_eq!(stride(101, 10), 11);
        let pts: Vec<_> = (0..1001).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        let d = decimate(pts.iter(), 100);
        assert!(d.len() <= 100 && d.len() >= 90, "{}", d.len());
        assert_eq!(d[1][0], stride(1001, 100) as f32);
    }

    #[test]
    fn decimate_drops_non_finite_points() {
        let pts = [Point3::new(f64::NAN, 0.0, 0.0), Point3::new(1.0, 2.0, 3.0)];
        assert_eq!(decimate(pts.iter(), 10), vec![[1.0, 2.0, 3.0]]);
    }
}
