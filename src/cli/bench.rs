//! `carina bench trial`: the project's trial benchmark (`carina_trial::study::bench`);
//! `carina bench camera`: the renderer's shaders, interleaved (`carina_camera::bench`).

use super::study::perception_choice;
use super::trial::PerceptionArg;
use anyhow::{Context, Result};
use carina_trial::study::bench::{self, BenchSpec};
use clap::Subcommand;
use std::path::{Path, PathBuf};

/// `carina bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Run a scene end to end R times plain, with the rerun recording and with captures; print
    /// wall time per stage, the ratio to the plain run, the recording's size, simulated/wall,
    /// imaging frames/s and physics steps/s (medians), and write bench_trial.json.
    Trial {
        /// Scene file.
        #[arg(default_value = "scenes/model_1.toml")]
        scene: PathBuf,
        /// Runs per variant.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Cuts (default: the scene's planner.cuts).
        #[arg(long)]
        cuts: Option<u32>,
        /// Perception: the ONNX model or the sim's ground truth.
        #[arg(long, value_enum, default_value_t = PerceptionArg::Model)]
        perception: PerceptionArg,
        /// ONNX perception model (default: the shipped one).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Output folder (default sim_results/bench_trial_<scene>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Render a scene from its UR5 home pose at 1224 × 1024 and at the full 2448 × 2048 with
    /// every shader this CPU runs (the per-pixel reference and the staged shader's copies),
    /// each in turn within every round; print median and fastest time, frames/s and the
    /// speed-up over the reference, and write bench_camera.json.
    Camera {
        /// Scene file.
        #[arg(default_value = "scenes/model_1.toml")]
        scene: PathBuf,
        /// Rounds per shader.
        #[arg(long, default_value_t = 7)]
        rounds: usize,
        /// Render threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Output folder (default sim_results/bench_camera).
        #[arg(long, default_value = "sim_results/bench_camera")]
        out: PathBuf,
    },
}

/// Runs `carina bench`.
pub fn run(c: &BenchCommand) -> Result<()> {
    match c {
        BenchCommand::Trial {
            scene,
            repeats,
            cuts,
            perception,
            model,
            out,
        } => trial(scene, *repeats, *cuts, *perception, model, out),
        BenchCommand::Camera {
            scene,
            rounds,
            threads,
            out,
        } => camera(scene, *rounds, *threads, out),
    }
}

fn trial(
    scene: &Path,
    repeats: usize,
    cuts: Option<u32>,
    perception: PerceptionArg,
    model: &Option<PathBuf>,
    out: &Option<PathBuf>,
) -> Result<()> {
    if repeats == 0 {
        anyhow::bail!("--repeats must be at least 1");
    }
    let spec = BenchSpec {
        scene: scene.to_path_buf(),
        repeats,
        cuts,
        perception: perception_choice(perception, model)?,
        out: out.clone().unwrap_or_else(|| bench::default_out(scene)),
        progress: true,
    };
    let report = bench::run(&spec)?;
    print!("{}", report.table());
    println!("{}", spec.out.join("bench_trial.json").display());
    Ok(())
}

fn camera(scene: &Path, rounds: usize, threads: usize, out: &Path) -> Result<()> {
    use carina_camera::bench::{self, CameraBenchSpec};
    use carina_core::scene::{CameraResolution, Scene};
    if rounds == 0 || threads == 0 {
        anyhow::bail!("--rounds and --threads must be at least 1");
    }
    let spec = CameraBenchSpec {
        scene: Scene::load(scene)?,
        resolutions: vec![CameraResolution::Sub2x2, CameraResolution::Full],
        threads,
        rounds,
    };
    let report = bench::run(&spec, |p| eprintln!("bench camera: {p}"))?;
    print!("{}", report.table());
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating the output folder {}", out.display()))?;
    let path = out.join("bench_camera.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("{}", path.display());
    Ok(())
}
