//! Trachea point clouds for surface fitting: the trachea-labelled pixels' measured 3D points
//! (sensor noise on) in the world frame; the hole under the tumor stays empty because tumor
//! pixels are not trachea.

use crate::Result;
use crate::capture::{SyntheticCamera, scene_world};
use crate::material::LabelClass;
use crate::render::RenderOptions;
use carina_core::io::{PcdFormat, Precision, WriteOptions, write_pcd_with};
use carina_core::scene::Scene;
use carina_core::{Frame, PointCloud};
use nalgebra::Point2;
use std::path::Path;

/// Captures `scene` at its home pose (sensor model forced on) and returns the trachea points in
/// the world frame (unorganized, with colour).
pub fn trachea_cloud(scene: &Scene, seed: u64, threads: usize) -> Result<PointCloud> {
    let world = scene_world(scene)?;
    let mut cam = SyntheticCamera::from_scene(scene, None)?;
    cam.sensor.enabled = true;
    let f = cam.capture(&world, &RenderOptions { threads, seed })?;
    let k = f.intrinsics;
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for v in 0..k.height_px {
        for u in 0..k.width_px {
            let i = (v * k.width_px + u) as usize;
            let d = f.depth_m[i];
            if f.label[i] == LabelClass::Trachea as u8 && d.is_finite() {
                let p = k.unproject(&Point2::new(f64::from(u), f64::from(v)), f64::from(d));
                points.push(f.world_from_camera * p);
                colors.push(f.color[i]);
            }
        }
    }
    Ok(PointCloud {
        frame: Frame::World,
        points_m: points,
        colors: Some(colors),
        organized: None,
    })
}

/// Writes `cloud` as binary PCD (`x y z rgb`, f32, metres).
pub fn write_cloud(path: &Path, cloud: &PointCloud) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| crate::CameraError::io(dir, e))?;
    }
    write_pcd_with(
        path,
        cloud,
        PcdFormat::Binary,
        &WriteOptions {
            precision: Precision::F32,
            scale: 1.0,
        },
    )?;
    Ok(())
}
