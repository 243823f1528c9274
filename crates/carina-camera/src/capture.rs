//! One snapshot of a scene: build the render scene, place the camera, render, write files.

use crate::material::CLASS_NAMES;
use crate::mount::CameraMount;
use crate::render::{CameraView, RenderOptions, RenderStats, SyntheticFrame, render};
use crate::sensor::SensorModel;
use crate::world::{CellFixtures, RenderScene};
use crate::{CameraError, Result, zivid};
use carina_core::io::capture::{CapturePaths, write_capture};
use carina_core::scene::Scene;
use serde::Serialize;
use std::path::Path;

/// The synthetic camera of a scene: intrinsics from its resolution mode, pose from the UR5 at
/// its home joints, sensor model from its camera table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticCamera {
    /// Intrinsics and pose.
    pub view: CameraView,
    /// Sensor model.
    pub sensor: SensorModel,
}

impl SyntheticCamera {
    /// The scene's camera with the UR5 at `q_rad` (its home joints when `None`).
    pub fn from_scene(scene: &Scene, q_rad: Option<[f64; 6]>) -> Result<Self> {
        let mount = CameraMount::from_scene(scene)?;
        let q = q_rad.unwrap_or(scene.robots.ur5.home_q_rad);
        let ctx = scene.source.display().to_string();
        let sensor = SensorModel::from_config(&scene.camera);
        sensor.validate(&ctx)?;
        Ok(Self {
            view: CameraView {
                intrinsics: zivid::intrinsics(scene.camera.resolution),
                world_from_camera: mount.world_from_camera(&q),
            },
            sensor,
        })
    }

    /// Renders `world`.
    pub fn capture(&self, world: &RenderScene, opts: &RenderOptions) -> Result<SyntheticFrame> {
        render(world, &self.view, &self.sensor, opts)
    }
}

/// The render scene of a scene file's tissue model at the start of the procedure.
pub fn scene_world(scene: &Scene) -> Result<RenderScene> {
    let model = carina_tissue::TissueModel::from_scene(scene)?;
    RenderScene::from_tissue(&model, &CellFixtures::default())
}

/// `<stem>.meta.json`: what made the capture and what it holds.
#[derive(Debug, Clone, Serialize)]
pub struct CaptureMeta {
    /// Always `"carina-camera synthetic Zivid 2+ M60"`.
    pub source: String,
    /// Capture seed.
    pub seed: u64,
    /// Sensor model on (`structured_light`) or exact depth.
    pub noise: String,
    /// Depth PNG unit (m).
    pub depth_png_unit_m: f64,
    /// Frame of the PCD/PLY points.
    pub cloud_frame: String,
    /// Label id → class name.
    pub label_classes: Vec<String>,
    /// True when the camera saw nothing (no valid point).
    pub empty: bool,
    /// Render counters.
    pub stats: RenderStats,
}

/// Writes the capture set `<dir>/<stem>.*` (see [`carina_core::io::capture`]) plus
/// `<stem>.meta.json`. An empty frame is written too, marked `"empty": true`.
pub fn write_frame(
    frame: &SyntheticFrame,
    dir: &Path,
    stem: &str,
    seed: u64,
    sensor: &SensorModel,
) -> Result<CapturePaths> {
    let paths = CapturePaths::new(dir, stem);
    let rgbd = frame.to_rgbd(frame.world_from_camera, 0.0)?;
    write_capture(&paths, &rgbd, Some(&frame.label))?;
    let meta = CaptureMeta {
        source: "carina-camera synthetic Zivid 2+ M60".into(),
        seed,
        noise: if sensor.enabled {
            "structured_light"
        } else {
            "none"
        }
        .into(),
        depth_png_unit_m: carina_core::io::capture::DEPTH_PNG_UNIT_M,
        cloud_frame: "camera".into(),
        label_classes: CLASS_NAMES.iter().map(|s| s.to_string()).collect(),
        empty: frame.is_empty(),
        stats: frame.stats,
    };
    let path = dir.join(format!("{stem}.meta.json"));
    let text = serde_json::to_string_pretty(&meta)
        .map_err(|e| CameraError::invalid(path.display().to_string(), "<root>", e.to_string()))?;
    std::fs::write(&path, text).map_err(|e| CameraError::io(&path, e))?;
    Ok(paths)
}
