//! Command-line parsing and dispatch. Each subcommand lives in its own module.

pub mod capture;
pub mod dataset;
pub mod fit_study;
pub mod hw;
pub mod robot;
pub mod scene;
pub mod trial;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Carina: simulation-first digital twin for autonomous central-airway tumor resection.
#[derive(Debug, Parser)]
#[command(name = "carina", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Scene files: validate and summarize.
    #[command(subcommand)]
    Scene(scene::SceneCommand),
    /// Kinematics queries: forward and inverse kinematics of the UR10e and UR5.
    #[command(subcommand)]
    Robot(robot::RobotCommand),
    /// Surface-model study: fit every polyMN model to trachea clouds, Pareto front of
    /// (fit time, RMSE), CSV + SVG plot, and the chosen model.
    FitStudy(fit_study::FitStudyArgs),
    /// Render one synthetic RGBD snapshot of a scene (PNG, 16-bit depth, PCD, PLY, JSON).
    Capture(capture::CaptureArgs),
    /// Labeled synthetic datasets (COCO boxes + PNG masks) of random tissue models.
    Dataset(dataset::DatasetArgs),
    /// Real hardware: connect to the UR10e and UR5 and report, without moving anything.
    Hw(hw::HwArgs),
    /// The workflow on the simulated cell with the sim's ground-truth perception instead of the
    /// ONNX model (`carina trial SCENE --perception truth`): everything but perception is tested.
    Scripted(trial::ScriptedArgs),
    /// The resection workflow: perception, surface fit, planner, supervisor and the
    /// Reach-in / Resect / Retract cycle, on the simulated cell (a scene) or the real UR cell
    /// (`--backend ur --config cell.toml`); writes summary.json and cycles.csv.
    Trial(trial::TrialArgs),
}

/// Parses the command line, runs it, and turns errors into a message and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Scene(c) => scene::run(c),
        Command::Robot(c) => robot::run(c),
        Command::FitStudy(a) => fit_study::run(a),
        Command::Capture(a) => capture::run(a),
        Command::Dataset(a) => dataset::run(a),
        Command::Hw(a) => hw::run(a),
        Command::Scripted(a) => trial::run_scripted(a),
        Command::Trial(a) => trial::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
