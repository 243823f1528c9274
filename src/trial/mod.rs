//! `carina trial`: the resection workflow (perception → surface fit → planner → supervisor →
//! Reach-in / Resect / Retract → tension) on the simulated cell or on the real UR cell.
//!
//! Both backends run the same `carina_workflow::run`; only the devices, the supervisor and
//! what is checked against ground truth differ.

pub mod expert;
pub mod output;
pub mod sim;
pub mod truth;
pub mod ur;

use anyhow::{Context, Result};
use carina_core::scene::{CauteryConfig, PlannerConfig, SupervisorConfig, SupervisorPolicy};
use carina_perception::DEFAULT_MODEL;
use carina_perception::onnx::{OnnxPerception, find_onnxruntime};
use carina_workflow::ProcedureConfig;
use std::path::{Path, PathBuf};

/// Options shared by both backends.
#[derive(Debug, Clone, Default)]
pub struct TrialOptions {
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Number of cuts overriding the scene's / cell's.
    pub cuts: Option<u32>,
    /// Supervisor policy overriding the scene's.
    pub supervisor: Option<SupervisorPolicy>,
    /// Write every capture.
    pub captures: bool,
    /// ONNX model overriding the shipped one.
    pub model: Option<PathBuf>,
}

/// The workspace root this binary was built from (for the shipped model and the project venv).
fn build_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Loads the perception model and ONNX Runtime. The model is `model`, else the shipped one
/// under the current folder, else under the build's workspace; the runtime is found by
/// `find_onnxruntime` from the current folder, then from the build's workspace.
pub fn load_perception(model: Option<&Path>) -> Result<(OnnxPerception, PathBuf)> {
    let model_path = match model {
        Some(m) => m.to_path_buf(),
        None => {
            let here = PathBuf::from(DEFAULT_MODEL);
            if here.is_file() {
                here
            } else {
                build_root().join(DEFAULT_MODEL)
            }
        }
    };
    let cwd = std::env::current_dir().context("reading the current folder")?;
    let dylib = match find_onnxruntime(&cwd) {
        Ok(p) => p,
        Err(first) => find_onnxruntime(&build_root()).map_err(|_| first)?,
    };
    let perception = OnnxPerception::load(&model_path, &dylib)
        .with_context(|| format!("loading the perception model {}", model_path.display()))?;
    Ok((perception, model_path))
}

/// The workflow's parameters from the scene's (or cell's) sections.
pub fn procedure_config(
    planner: &PlannerConfig,
    supervisor: &SupervisorConfig,
    cautery: &CauteryConfig,
) -> ProcedureConfig {
    let mut cfg = ProcedureConfig::new(planner.clone(), *supervisor);
    cfg.power_w = cautery.power_w;
    cfg.speed_m_per_s = cautery.speed_m_per_s;
    cfg
}
