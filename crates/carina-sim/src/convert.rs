//! Conversions between Carina's nalgebra f64 geometry and rapier's glam f32 types.
//!
//! rapier3d 0.36 / parry3d 0.31 are glam-based and single precision; everything outside this
//! crate's physics core is nalgebra `f64`. All conversions happen here.

use carina_core::Pose;
use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose as RPose, Rotation as RRotation, Vector as RVector};

/// nalgebra point/vector → rapier vector.
pub fn vec_to_rapier(v: &Vector3<f64>) -> RVector {
    RVector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// rapier vector → nalgebra vector.
pub fn vec_from_rapier(v: RVector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// rapier vector → nalgebra point.
pub fn point_from_rapier(v: RVector) -> Point3<f64> {
    Point3::from(vec_from_rapier(v))
}

/// nalgebra isometry → rapier pose.
pub fn pose_to_rapier(p: &Pose) -> RPose {
    let q = p.rotation.quaternion();
    let rot = RRotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    RPose::from_parts(vec_to_rapier(&p.translation.vector), rot)
}

/// rapier pose → nalgebra isometry.
pub fn pose_from_rapier(p: &RPose) -> Pose {
    let r = p.rotation;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ));
    Pose::from_parts(Translation3::from(vec_from_rapier(p.translation)), q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::pose::{pose_distance, pose_from_xyz_rpy};

    #[test]
    fn poses_round_trip_to_f32_precision() {
        let p = pose_from_xyz_rpy([0.3, -0.2, 0.9], [0.4, -1.1, 2.5]);
        let back = pose_from_rapier(&pose_to_rapier(&p));
        let (dt, dr) = pose_distance(&p, &back);
        assert!(dt < 1e-6 && dr < 1e-6, "dt {dt} dr {dr}");
        // Same action on a point.
        let x = Point3::new(0.1, 0.2, -0.3);
        let a = p * x;
        let b = point_from_rapier(pose_to_rapier(&p) * vec_to_rapier(&x.coords));
        assert!((a - b).norm() < 1e-6);
    }
}
