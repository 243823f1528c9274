//! Renders a scene's home snapshot and prints timing (development aid).
//!
//! `cargo run --release -p carina-camera --example render_scene -- scenes/model_1.toml OUT_DIR [threads]`

use anyhow::Context;
use carina_camera::{RenderOptions, SyntheticCamera, scene_world, write_frame};
use carina_core::scene::Scene;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = Scene::load(
        args.first()
            .context("usage: render_scene SCENE OUT [threads]")?,
    )?;
    let out = std::path::PathBuf::from(args.get(1).context("OUT")?);
    let threads: usize = args.get(2).map_or(Ok(2), |s| s.parse())?;
    let t0 = Instant::now();
    let world = scene_world(&scene)?;
    let t1 = Instant::now();
    let cam = SyntheticCamera::from_scene(&scene, None)?;
    let opts = RenderOptions {
        threads,
        seed: scene.seed,
    };
    let frame = cam.capture(&world, &opts)?;
    let t2 = Instant::now();
    let cpu0 = cpu_seconds();
    for _ in 0..4 {
        cam.capture(&world, &opts)?;
    }
    let t3 = Instant::now();
    let cpu = (cpu_seconds() - cpu0) / 4.0;
    write_frame(&frame, &out, &scene.name, scene.seed, &cam.sensor)?;
    println!(
        "CPU time per frame (all threads): {cpu:.3} s = {:.2} M rays per CPU-second",
        frame.stats.rays as f64 / cpu / 1e6
    );
    println!(
        "build {:.3} s, render {:.3} s, mean of 4 more {:.3} s, stats {:?}",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2).as_secs_f64() / 4.0,
        frame.stats
    );
    Ok(())
}

/// User + system CPU time of this process (s), from `/proc/self/stat` (Linux; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 of the stat line (utime, stime) are at 11 and 12 after the ')'.
    (ticks(11) + ticks(12)) / 100.0
}
