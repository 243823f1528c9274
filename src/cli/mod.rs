//! Command-line parsing and dispatch. Each subcommand lives in its own module.

pub mod fit_study;
pub mod robot;
pub mod scene;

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
}

/// Parses the command line, runs it, and turns errors into a message and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Scene(c) => scene::run(c),
        Command::Robot(c) => robot::run(c),
        Command::FitStudy(a) => fit_study::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
