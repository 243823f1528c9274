//! `carina capture <scene>`: one synthetic snapshot of a scene (UR5 at home).

use anyhow::{Context, Result};
use carina_camera::{RenderOptions, SyntheticCamera, scene_world, write_frame};
use carina_core::scene::Scene;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `carina capture`.
#[derive(Debug, clap::Args)]
pub struct CaptureArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Output folder (default `sim_results/capture/<scene name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Capture seed for the sensor noise (default: the scene seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Resolution mode overriding the scene's (`full`, `2x2`, `4x4`).
    #[arg(long)]
    pub resolution: Option<String>,
}

/// Renders the scene's home snapshot and writes the capture set (PCD, PLY, colour/depth/label
/// PNG, intrinsics and pose JSON, meta JSON).
pub fn run(args: &CaptureArgs) -> Result<()> {
    let mut scene = Scene::load(&args.scene)?;
    if let Some(r) = &args.resolution {
        scene.camera.resolution = carina_camera::zivid::parse_resolution(r)?;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results/capture").join(&scene.name));
    let seed = args.seed.unwrap_or(scene.seed);
    let t0 = Instant::now();
    let world = scene_world(&scene).context("building the tissue model")?;
    let cam = SyntheticCamera::from_scene(&scene, None)?;
    let frame = cam.capture(
        &world,
        &RenderOptions {
            seed,
            ..RenderOptions::default()
        },
    )?;
    let paths = write_frame(&frame, &out, &scene.name, seed, &cam.sensor)?;
    let k = frame.intrinsics;
    eprintln!(
        "{}: {} x {} px, {} valid points of {} hits ({} shadow, {} grazing, {} specular, {} speckle dropouts) in {:.2} s",
        scene.name,
        k.width_px,
        k.height_px,
        frame.stats.valid_points,
        frame.stats.hit_pixels,
        frame.stats.dropped_shadow,
        frame.stats.dropped_grazing,
        frame.stats.dropped_specular,
        frame.stats.dropped_speckle,
        t0.elapsed().as_secs_f64()
    );
    if frame.is_empty() {
        eprintln!("warning: the camera sees nothing; wrote an empty frame (meta: \"empty\": true)");
    }
    println!("{}", paths.pcd().display());
    Ok(())
}
