//! `carina bench trial`: the project's trial benchmark (`carina_trial::study::bench`).

use super::study::perception_choice;
use super::trial::PerceptionArg;
use anyhow::Result;
use carina_trial::study::bench::{self, BenchSpec};
use clap::Subcommand;
use std::path::PathBuf;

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
}

/// Runs `carina bench`.
pub fn run(c: &BenchCommand) -> Result<()> {
    let BenchCommand::Trial {
        scene,
        repeats,
        cuts,
        perception,
        model,
        out,
    } = c;
    if *repeats == 0 {
        anyhow::bail!("--repeats must be at least 1");
    }
    let spec = BenchSpec {
        scene: scene.clone(),
        repeats: *repeats,
        cuts: *cuts,
        perception: perception_choice(*perception, model)?,
        out: out.clone().unwrap_or_else(|| bench::default_out(scene)),
        progress: true,
    };
    let report = bench::run(&spec)?;
    print!("{}", report.table());
    println!("{}", spec.out.join("bench_trial.json").display());
    Ok(())
}
