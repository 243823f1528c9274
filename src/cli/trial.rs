//! `carina trial`: the full resection workflow on the simulated cell (a scene) or on the real
//! UR cell (`--backend ur --config cell.toml`).

use crate::trial::{TrialOptions, sim, ur};
use anyhow::{Result, bail};
use carina_core::scene::SupervisorPolicy;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Which cell runs the workflow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The rapier cell with the voxel tissue and the synthetic camera.
    Sim,
    /// The real UR10e + UR5 over RTDE/URScript, camera captures from a folder.
    Ur,
}

/// Supervisor choice on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SupervisorArg {
    /// The simulated expert (ground truth; sim only).
    Auto,
    /// A person at this terminal.
    Interactive,
}

/// Arguments of `carina trial`.
#[derive(Debug, Args)]
pub struct TrialArgs {
    /// Scene file (TOML) for the sim backend.
    pub scene: Option<PathBuf>,
    /// The backend.
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    pub backend: Backend,
    /// The hardware cell (`--backend ur`); see crates/carina-ur/examples/cell.example.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder (default `sim_results/trial_<scene>` or `sim_results/trial_ur`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Number of cuts (default: the scene's / cell's `planner.cuts`).
    #[arg(long)]
    pub cuts: Option<u32>,
    /// Supervisor (default: the scene's policy; always interactive on hardware).
    #[arg(long, value_enum)]
    pub supervisor: Option<SupervisorArg>,
    /// Write every capture (always on for `--backend ur`).
    #[arg(long)]
    pub captures: bool,
    /// ONNX perception model (default: the shipped `models/` one).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

/// Runs `carina trial`.
pub fn run(args: &TrialArgs) -> Result<()> {
    let opts = TrialOptions {
        out: args.out.clone(),
        cuts: args.cuts,
        supervisor: args.supervisor.map(|s| match s {
            SupervisorArg::Auto => SupervisorPolicy::Auto,
            SupervisorArg::Interactive => SupervisorPolicy::Interactive,
        }),
        captures: args.captures,
        model: args.model.clone(),
    };
    match (args.backend, &args.scene, &args.config) {
        (Backend::Sim, Some(scene), None) => sim::run(scene, &opts),
        (Backend::Sim, None, _) => {
            bail!("the sim backend needs a scene file: carina trial scenes/model_1.toml")
        }
        (Backend::Sim, Some(_), Some(_)) => {
            bail!("--config is for --backend ur; the sim backend reads the scene file")
        }
        (Backend::Ur, None, Some(config)) => ur::run(config, &opts),
        (Backend::Ur, _, None) => bail!("--backend ur needs --config cell.toml"),
        (Backend::Ur, Some(_), Some(_)) => {
            bail!("--backend ur reads the cell from --config; drop the scene argument")
        }
    }
}
