//! Scene tables for the robots, the camera and the physics.

use super::{at_most, finite, positive};
use crate::pose::pose_from_xyz_rpy;
use crate::{CoreError, Pose, Result};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A pose written as translation (m) + roll/pitch/yaw (rad, URDF convention).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    /// Translation (m).
    pub xyz_m: [f64; 3],
    /// Roll, pitch, yaw (rad).
    #[serde(default)]
    pub rpy_rad: [f64; 3],
}

impl PoseConfig {
    /// The isometry this describes.
    pub fn to_pose(&self) -> Pose {
        pose_from_xyz_rpy(self.xyz_m, self.rpy_rad)
    }

    fn validate(&self, ctx: &str, field: &str) -> Result<()> {
        finite(ctx, &format!("{field}.xyz_m"), &self.xyz_m)?;
        finite(ctx, &format!("{field}.rpy_rad"), &self.rpy_rad)
    }
}

/// Both arms of the cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotsConfig {
    /// The UR10e carrying the electrocautery.
    pub ur10e: ArmConfig,
    /// The UR5 carrying the camera.
    pub ur5: ArmConfig,
    /// Directories searched for `package://pkg/…` mesh references of the URDFs (relative to
    /// the scene file), before those of `ROS_PACKAGE_PATH`: a directory holding `pkg/`, or the
    /// package directory `pkg` itself (see `carina_kinematics::mesh`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mesh_search_path: Vec<PathBuf>,
}

impl RobotsConfig {
    pub(crate) fn validate(&self, ctx: &str) -> Result<()> {
        self.ur10e.validate(ctx, "robots.ur10e")?;
        self.ur5.validate(ctx, "robots.ur5")?;
        for (i, d) in self.mesh_search_path.iter().enumerate() {
            if d.as_os_str().is_empty() {
                return Err(CoreError::invalid(
                    ctx,
                    format!("robots.mesh_search_path[{i}]"),
                    "must name a directory",
                ));
            }
        }
        Ok(())
    }
}

/// One arm: its URDF, where its base stands and its home configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// The arm's URDF (relative to the scene file).
    pub urdf: PathBuf,
    /// `world_from_base`.
    pub base: PoseConfig,
    /// Home joint configuration (rad).
    pub home_q_rad: [f64; 6],
    /// Links of the arm's URDF that may go without collision geometry: when one of their
    /// collision meshes cannot be loaded the link gets none, and the run warns; the mesh of an
    /// unlisted link that cannot be loaded is an error.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub collision_free_links: Vec<String>,
}

impl ArmConfig {
    fn validate(&self, ctx: &str, field: &str) -> Result<()> {
        if self.urdf.as_os_str().is_empty() {
            return Err(CoreError::invalid(
                ctx,
                format!("{field}.urdf"),
                "must name a URDF file",
            ));
        }
        if let Some(i) = self.collision_free_links.iter().position(|l| l.is_empty()) {
            return Err(CoreError::invalid(
                ctx,
                format!("{field}.collision_free_links[{i}]"),
                "must name a link",
            ));
        }
        self.base.validate(ctx, &format!("{field}.base"))?;
        finite(ctx, &format!("{field}.home_q_rad"), &self.home_q_rad)
    }
}

/// Camera resolution modes of the Zivid 2+ M60.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum CameraResolution {
    /// 2448 × 2048.
    #[serde(rename = "full")]
    Full,
    /// 2 × 2 subsampled, 1224 × 1024.
    #[default]
    #[serde(rename = "2x2")]
    Sub2x2,
    /// 4 × 4 subsampled, 612 × 512.
    #[serde(rename = "4x4")]
    Sub4x4,
}

impl CameraResolution {
    /// `(width, height)` in pixels.
    pub fn size_px(&self) -> (u32, u32) {
        match self {
            CameraResolution::Full => (2448, 2048),
            CameraResolution::Sub2x2 => (1224, 1024),
            CameraResolution::Sub4x4 => (612, 512),
        }
    }
}

/// Which depth-noise model the synthetic camera applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraNoiseKind {
    /// Exact depth.
    None,
    /// Structured-light model: range-dependent noise, shadows, grazing and specular dropouts.
    #[default]
    StructuredLight,
}

/// The camera on the UR5 flange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// The camera-mount URDF (flange → optical frame), relative to the scene file.
    pub mount_urdf: PathBuf,
    /// Resolution mode.
    pub resolution: CameraResolution,
    /// Depth noise model.
    pub noise: CameraNoiseKind,
    /// Depth noise standard deviation at 1 m range (m); it scales with range squared.
    pub depth_noise_std_at_1m_m: f64,
    /// The rest of the structured-light sensor model (dropouts, projector, misregistration).
    pub sensor: CameraSensorConfig,
}

/// Structured-light sensor parameters of the synthetic camera (see `carina-camera` for the
/// formulas). Ignored when `camera.noise = "none"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSensorConfig {
    /// Projector position along the camera's +x axis (m; negative = −x side).
    pub projector_baseline_m: f64,
    /// A point is missing when the cosine between its normal and the camera or projector
    /// direction is below this (grazing incidence).
    pub grazing_min_cos: f64,
    /// Half-angle of the cone around the mirror direction of the projector light in which wet
    /// tissue saturates (rad).
    pub specular_cone_rad: f64,
    /// Probability that a wet point inside that cone is missing.
    pub specular_dropout_prob: f64,
    /// Probability that any wet point is missing (speckle).
    pub speckle_dropout_prob: f64,
    /// Largest colour-to-depth misregistration (px); 0 = aligned.
    pub misregistration_max_px: u32,
}

impl Default for CameraSensorConfig {
    fn default() -> Self {
        Self {
            projector_baseline_m: 0.12,
            grazing_min_cos: 0.17,
            specular_cone_rad: 0.08,
            specular_dropout_prob: 0.8,
            speckle_dropout_prob: 0.01,
            misregistration_max_px: 0,
        }
    }
}

impl CameraSensorConfig {
    /// Checks value ranges; `ctx` and the dotted field name are in the error.
    pub fn validate(&self, ctx: &str) -> Result<()> {
        finite(
            ctx,
            "camera.sensor.projector_baseline_m",
            &[self.projector_baseline_m],
        )?;
        if self.projector_baseline_m.abs() > 0.5 {
            return Err(CoreError::invalid(
                ctx,
                "camera.sensor.projector_baseline_m",
                "must be within ±0.5 m",
            ));
        }
        for (name, v) in [
            ("camera.sensor.grazing_min_cos", self.grazing_min_cos),
            (
                "camera.sensor.specular_dropout_prob",
                self.specular_dropout_prob,
            ),
            (
                "camera.sensor.speckle_dropout_prob",
                self.speckle_dropout_prob,
            ),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(CoreError::invalid(
                    ctx,
                    name,
                    format!("must be in [0, 1], got {v}"),
                ));
            }
        }
        let c = self.specular_cone_rad;
        if !(c.is_finite() && (0.0..=std::f64::consts::FRAC_PI_2).contains(&c)) {
            return Err(CoreError::invalid(
                ctx,
                "camera.sensor.specular_cone_rad",
                format!("must be in [0, π/2], got {c}"),
            ));
        }
        at_most(
            ctx,
            "camera.sensor.misregistration_max_px",
            self.misregistration_max_px,
            16,
            "16",
        )?;
        Ok(())
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            mount_urdf: PathBuf::from("../urdf/camera_mount.urdf"),
            resolution: CameraResolution::default(),
            noise: CameraNoiseKind::default(),
            depth_noise_std_at_1m_m: 0.0005,
            sensor: CameraSensorConfig::default(),
        }
    }
}

impl CameraConfig {
    pub(crate) fn validate(&self, ctx: &str) -> Result<()> {
        super::non_negative(
            ctx,
            "camera.depth_noise_std_at_1m_m",
            self.depth_noise_std_at_1m_m,
        )?;
        self.sensor.validate(ctx)
    }
}

/// Physics stepping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physics time step (s).
    pub dt_s: f64,
    /// Solver substeps per step (the `dynamic` joint model only).
    pub substeps: u32,
    /// How the arms' and the gripper's joints follow their servo set-points.
    pub joints: JointModel,
}

/// How the simulated joints follow their servo set-points.
///
/// A UR arm under `servoj` is a stiff position servo: its joints track the interpolated
/// set-point to microns, and nothing in the cell pushes back on them (any contact of an arm is
/// a fault that stops it). Both models keep every link's collider in the rapier world and run
/// rapier's collision detection each step; they differ in what moves the links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointModel {
    /// Each step the joints take the velocity-clamped set-point (a servo whose bandwidth is
    /// far above the 1/`dt_s` step rate), the links are placed by forward kinematics of the
    /// URDF chain, and only collision detection runs: no dynamics are integrated.
    #[default]
    Kinematic,
    /// The links are a rapier multibody driven by acceleration-based joint motors
    /// (stiffness 1e8 /s², damping 2e4 /s, the URDF effort as force cap), integrated with
    /// gravity in `substeps` solver substeps.
    Dynamic,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt_s: 1.0 / 240.0,
            substeps: 4,
            joints: JointModel::default(),
        }
    }
}

impl SimConfig {
    pub(crate) fn validate(&self, ctx: &str) -> Result<()> {
        positive(ctx, "sim.dt_s", self.dt_s)?;
        at_most(ctx, "sim.dt_s", self.dt_s, 0.05, "0.05 s")?;
        if self.substeps == 0 {
            return Err(CoreError::invalid(ctx, "sim.substeps", "must be ≥ 1"));
        }
        Ok(())
    }
}
