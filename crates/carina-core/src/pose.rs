//! Rigid poses and the UR controller's pose convention.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid transform `a_from_b` (maps points in `b` to `a`).
pub type Pose = Isometry3<f64>;

/// A pose as the UR controller writes it: position in metres and a rotation vector
/// (axis × angle, radians), `[x, y, z, rx, ry, rz]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UrPose(pub [f64; 6]);

impl UrPose {
    /// Converts an isometry to the UR `[x, y, z, rx, ry, rz]` convention.
    pub fn from_isometry(pose: &Pose) -> Self {
        let t = pose.translation.vector;
        let r = pose.rotation.scaled_axis();
        Self([t.x, t.y, t.z, r.x, r.y, r.z])
    }

    /// Converts the UR convention to an isometry.
    pub fn to_isometry(&self) -> Pose {
        let [x, y, z, rx, ry, rz] = self.0;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_scaled_axis(Vector3::new(rx, ry, rz)),
        )
    }
}

/// Builds a pose from a translation (m) and roll-pitch-yaw angles (rad, applied as
/// `Rz(yaw) * Ry(pitch) * Rx(roll)`, the URDF convention).
pub fn pose_from_xyz_rpy(xyz_m: [f64; 3], rpy_rad: [f64; 3]) -> Pose {
    let rotation = Rotation3::from_euler_angles(rpy_rad[0], rpy_rad[1], rpy_rad[2]);
    Isometry3::from_parts(
        Translation3::new(xyz_m[0], xyz_m[1], xyz_m[2]),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

/// Translation distance (m) and rotation angle (rad) between two poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> (f64, f64) {
    let dt = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dt, dr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ur_pose_round_trips() {
        let p = pose_from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 2.9]);
        let back = UrPose::from_isometry(&p).to_isometry();
        let (dt, dr) = pose_distance(&p, &back);
        assert!(dt < 1e-12 && dr < 1e-9, "dt={dt} dr={dr}");
    }

    #[test]
    fn rpy_matches_urdf_convention() {
        // Pure yaw of 90° maps +x to +y.
        let p = pose_from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = p * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((v.y - 1.0).abs() < 1e-12 && v.x.abs() < 1e-12);
    }
}
