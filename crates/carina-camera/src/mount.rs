//! Where the camera is: the UR5 carries it on its flange through the camera-mount URDF.
//!
//! `world_from_camera = world_from_ur5_base · ur5_base_from_flange(q) · flange_from_camera_optical`
//! (UR5 chain from the controller's base to its flange, as [`carina_kinematics::ArmFrames`]
//! names them in the scene's UR5 URDF; the mount's `flange → camera_optical` from
//! `camera.mount_urdf`).

use crate::{CameraError, Result};
use carina_core::Pose;
use carina_core::scene::Scene;
use carina_kinematics::ArmModel;
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

/// The UR5 with the camera mount, placed in the world.
#[derive(Debug, Clone)]
pub struct CameraMount {
    arm: ArmModel,
    world_from_ur5_base: Pose,
}

impl CameraMount {
    /// Loads the UR5 URDF and the camera mount named by the scene (paths resolve against the
    /// scene's folder); errors name the file.
    pub fn from_scene(scene: &Scene) -> Result<Self> {
        let urdf = scene.resolve(&scene.robots.ur5.urdf);
        let mount = scene.resolve(&scene.camera.mount_urdf);
        let arm = ArmModel::ur5_from_urdf(&urdf, Some(mount.as_path()))?;
        Ok(Self {
            arm,
            world_from_ur5_base: scene.robots.ur5.base.to_pose(),
        })
    }

    /// `world_from_camera` (optical frame) at UR5 joints `q_rad`.
    pub fn world_from_camera(&self, q_rad: &[f64; 6]) -> Pose {
        self.world_from_ur5_base * self.arm.fk(q_rad)
    }

    /// `world_from_ur5_base`.
    pub fn world_from_ur5_base(&self) -> Pose {
        self.world_from_ur5_base
    }

    /// The arm model (chain, IK, mount).
    pub fn arm(&self) -> &ArmModel {
        &self.arm
    }

    /// UR5 joints (nearest to `current_q_rad`) that put the camera at `world_from_camera`.
    pub fn ik_for_camera(
        &self,
        world_from_camera: &Pose,
        current_q_rad: &[f64; 6],
    ) -> Result<[f64; 6]> {
        let base_from_camera = self.world_from_ur5_base.inverse() * world_from_camera;
        Ok(self.arm.ik_nearest(&base_from_camera, current_q_rad)?)
    }
}

/// A camera pose looking straight down (optical +z = world −z) at `target_m` from
/// `distance_m` above it, image +x along the world direction at `yaw_rad` from +x.
pub fn looking_down(target_m: Point3<f64>, distance_m: f64, yaw_rad: f64) -> Result<Pose> {
    if !(distance_m.is_finite()
        && distance_m > 0.0
        && yaw_rad.is_finite()
        && target_m.iter().all(|v| v.is_finite()))
    {
        return Err(CameraError::invalid(
            "looking_down",
            "distance_m/yaw_rad/target_m",
            "must be finite, distance > 0",
        ));
    }
    let x = Vector3::new(yaw_rad.cos(), yaw_rad.sin(), 0.0);
    let z = Vector3::new(0.0, 0.0, -1.0);
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Ok(Pose::from_parts(
        (target_m.coords + Vector3::new(0.0, 0.0, distance_m)).into(),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}
