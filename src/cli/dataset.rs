//! `carina dataset …`: labeled synthetic datasets and trachea point clouds.

use anyhow::{Context, Result};
use carina_camera::dataset::{DatasetSpec, clouds, generate};
use carina_core::scene::Scene;
use clap::Subcommand;
use std::path::PathBuf;

/// Arguments of `carina dataset`.
#[derive(Debug, clap::Args)]
pub struct DatasetArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DatasetCommand,
}

/// Dataset subcommands.
#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Render labeled snapshots of seeded random tissue models at random mid-procedure states
    /// (0–5 cuts with char, retraction, gripper and tool in view): colour, depth, label and
    /// mask PNGs and a COCO `coco.json`.
    Generate {
        /// Number of snapshots.
        #[arg(long)]
        scenes: usize,
        /// Master seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Resolution mode (`full`, `2x2`, `4x4`).
        #[arg(long, default_value = "4x4")]
        resolution: String,
        /// Scene whose cell (UR5, camera mount, sensor model, cautery) is used.
        #[arg(long, default_value = "scenes/model_1.toml")]
        template: PathBuf,
        /// Camera height range above the target, `NEAR:FAR` in metres (`trial`: 0.45:0.70,
        /// around the trial's 0.60 m home capture).
        #[arg(long, default_value = "0.38:0.55")]
        distance_m: String,
    },
    /// Capture each scene at home (sensor noise on) and write its trachea-labelled points in
    /// the world frame as `<out>/<scene name>_trachea.pcd`.
    TracheaClouds {
        /// Scene files.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Capture seed (default: each scene's seed).
        #[arg(long)]
        seed: Option<u64>,
    },
}

/// Runs a dataset subcommand.
pub fn run(args: &DatasetArgs) -> Result<()> {
    match &args.command {
        DatasetCommand::Generate {
            scenes,
            seed,
            out,
            resolution,
            template,
            distance_m,
        } => {
            let template = Scene::load(template).context("loading the template scene")?;
            let spec = DatasetSpec {
                scenes: *scenes,
                seed: *seed,
                resolution: carina_camera::zivid::parse_resolution(resolution)?,
                out: out.clone(),
                threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
                distance_m: parse_distance(distance_m)?,
            };
            let summary = generate(&spec, &template, &mut |done, total| {
                eprint!("\rrendered {done}/{total}")
            })?;
            eprintln!();
            eprintln!(
                "{} images, annotations per class (trachea, tumor, char, gripper, tool): {:?}, {} camera poses fell back to home",
                summary.images,
                &summary.annotations_per_class[1..],
                summary.ik_fallbacks
            );
            println!("{}", out.join("coco.json").display());
            Ok(())
        }
        DatasetCommand::TracheaClouds { scenes, out, seed } => {
            for path in scenes {
                let scene = Scene::load(path)?;
                let cloud = clouds::trachea_cloud(&scene, seed.unwrap_or(scene.seed), 2)?;
                let file = out.join(format!("{}_trachea.pcd", scene.name));
                clouds::write_cloud(&file, &cloud)?;
                eprintln!("{}: {} trachea points", file.display(), cloud.len());
            }
            Ok(())
        }
    }
}

/// `NEAR:FAR` (metres) or `trial` ([`carina_camera::dataset::TRIAL_DISTANCE_M`]).
fn parse_distance(text: &str) -> Result<(f64, f64)> {
    if text == "trial" {
        return Ok(carina_camera::dataset::TRIAL_DISTANCE_M);
    }
    let parse = |part: &str| {
        part.trim()
            .parse::<f64>()
            .with_context(|| format!("--distance-m {text:?}: {part:?} is not a number"))
    };
    match text.split_once(':') {
        Some((near, far)) => Ok((parse(near)?, parse(far)?)),
        None => anyhow::bail!("--distance-m {text:?}: expected NEAR:FAR in metres, or `trial`"),
    }
}
