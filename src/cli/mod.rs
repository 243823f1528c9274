//! Command-line parsing and dispatch. Each subcommand lives in its own module.

pub mod bench;
pub mod capture;
pub mod dataset;
pub mod fit_study;
pub mod hw;
pub mod rehearse;
pub mod robot;
pub mod scene;
pub mod study;
pub mod trial;

use carina_hal::Interrupt;
use clap::{Parser, Subcommand};
use std::process::ExitCode;
use std::sync::OnceLock;

/// The stop request of this process, raised by SIGINT / SIGTERM / SIGHUP (installed on first
/// use). The first signal asks the running procedure to stop safely — cautery off, arm stopped,
/// the completed cycles written and marked interrupted; a second one exits at once.
pub fn interrupt() -> Interrupt {
    static STOP: OnceLock<Interrupt> = OnceLock::new();
    STOP.get_or_init(|| {
        let stop = Interrupt::new();
        let flag = stop.clone();
        let installed = ctrlc::set_handler(move || {
            if flag.raise() {
                eprintln!("\nsecond stop request: exiting now");
                std::process::exit(130);
            }
            eprintln!(
                "\nstop requested: switching the cautery off, stopping the arm and writing the record (again to exit at once)"
            );
        });
        if let Err(e) = installed {
            eprintln!("warning: cannot handle stop signals ({e}); Ctrl-C ends the run at once");
        }
        stop
    })
    .clone()
}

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
    /// Rehearse the real cell on the twin: two fake UR controllers on loopback whose motion,
    /// cautery output and captures are the simulated cell's; `carina trial --backend ur`
    /// runs against the cell file it serves, and it writes the ground-truth outcome.
    Rehearse(rehearse::RehearseArgs),
    /// Many trials in parallel: N seeded random tissue models (or given scenes), one CSV row
    /// each, a summary with percentiles and worst cases, SVG plots; `--shard K/M` and `merge`.
    Study(study::StudyArgs),
    /// Benchmarks: `bench trial` times a scene end to end (stages, sim/wall, frames/s, steps/s).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

/// Parses the command line, runs it, and turns errors into a message and exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = std::panic::catch_unwind(|| dispatch(&cli)).unwrap_or_else(|p| {
        Err(anyhow::anyhow!(
            "internal error (panic): {}",
            carina_workflow::panic_message(&*p)
        ))
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Scene(c) => scene::run(c),
        Command::Robot(c) => robot::run(c),
        Command::FitStudy(a) => fit_study::run(a),
        Command::Capture(a) => capture::run(a),
        Command::Dataset(a) => dataset::run(a),
        Command::Hw(a) => hw::run(a),
        Command::Scripted(a) => trial::run_scripted(a),
        Command::Trial(a) => trial::run(a),
        Command::Rehearse(a) => rehearse::run(a),
        Command::Study(a) => study::run(a),
        Command::Bench(c) => bench::run(c),
    }
}
