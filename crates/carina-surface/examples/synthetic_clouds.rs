//! Writes analytic trachea-like clouds (NOT camera renderings) for the fit study, one per shipped
//! scene, using each scene's trachea length, radius and hole:
//!
//! `cargo run -p carina-surface --example synthetic_clouds -- OUT_DIR [scenes/model_*.toml …]`
#![allow(missing_docs)]

use carina_core::io::{PcdFormat, write_pcd};
use carina_core::scene::Scene;
use carina_surface::synthetic::SyntheticTrachea;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: synthetic_clouds OUT_DIR [SCENE.toml …]")?,
    );
    let mut scenes: Vec<PathBuf> = args.map(PathBuf::from).collect();
    if scenes.is_empty() {
        let root = carina_core::fixtures::workspace_root().join("scenes");
        scenes = (1..=5)
            .map(|k| root.join(format!("model_{k}.toml")))
            .collect();
    }
    std::fs::create_dir_all(&out)?;
    for path in &scenes {
        let scene = Scene::load(path)?;
        let params = SyntheticTrachea {
            spacing_m: 0.00025,
            ..SyntheticTrachea::from_config(&scene.tissue.trachea, scene.seed)
        };
        let cloud = params.generate();
        let file = out.join(format!("analytic_{}.pcd", scene.name));
        write_pcd(&file, &cloud, PcdFormat::BinaryCompressed)?;
        println!(
            "{}: {} points (analytic half-pipe, hole {:.1} mm, noise {:.2} mm)",
            file.display(),
            cloud.len(),
            params.hole_radius_m * 1e3,
            params.noise_sigma_m * 1e3
        );
    }
    Ok(())
}
