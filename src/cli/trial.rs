//! `carina trial`: the full resection workflow on the simulated cell (a scene) or on the real
//! UR cell (`--backend ur --config cell.toml`); `carina scripted` is the same with the sim's
//! ground-truth perception.

use anyhow::{Result, bail};
use carina_core::scene::SupervisorPolicy;
use carina_trial::{PerceptionChoice, TrialOptions, TrialOutcome, sim, ur};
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
    /// A person at the browser console: its URL (with the run's token) is printed at start.
    Web,
}

/// Perception choice on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PerceptionArg {
    /// The ONNX model (`--model`, default the shipped one).
    Model,
    /// The simulated camera's ground-truth labels (sim only; no ONNX Runtime needed).
    Truth,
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
    #[command(flatten)]
    pub common: CommonArgs,
    /// Perception: the ONNX model or the sim's ground truth.
    #[arg(long, value_enum, default_value_t = PerceptionArg::Model)]
    pub perception: PerceptionArg,
    /// ONNX perception model (default: the shipped `models/` one).
    #[arg(long)]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub segmenter: super::study::SegmenterArgs,
}

/// Arguments shared by `carina trial` and `carina scripted`.
#[derive(Debug, Args)]
pub struct CommonArgs {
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
    /// Write no rerun recording (by default `recording.rrd` in the output folder).
    #[arg(long)]
    pub no_record: bool,
    /// Also stream the recording live to a running rerun viewer (`rerun`, from
    /// `pip install rerun-sdk==0.36.3`), e.g. `127.0.0.1:9876`; with `--no-record`, only
    /// stream.
    #[arg(long, value_name = "ADDR")]
    pub rerun_connect: Option<String>,
    /// Where the web console listens (`--supervisor web`; port 0: any free port).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:0")]
    pub console_bind: std::net::SocketAddr,
    /// Let the web console bind an address other machines can reach (anyone there with the
    /// printed URL can act).
    #[arg(long)]
    pub console_allow_remote: bool,
}

/// Arguments of `carina scripted`: `carina trial --perception truth` on a scene.
#[derive(Debug, Args)]
pub struct ScriptedArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

fn options(
    common: &CommonArgs,
    perception: PerceptionChoice,
    segmenter: carina_trial::SegmenterChoice,
) -> Result<TrialOptions> {
    let interrupt = super::interrupt();
    let console = match common.supervisor {
        Some(SupervisorArg::Web) => Some(start_console(common, &interrupt)?),
        _ => None,
    };
    Ok(TrialOptions {
        out: common.out.clone(),
        cuts: common.cuts,
        supervisor: common.supervisor.map(|s| match s {
            SupervisorArg::Auto => SupervisorPolicy::Auto,
            SupervisorArg::Interactive | SupervisorArg::Web => SupervisorPolicy::Interactive,
        }),
        captures: common.captures,
        record: !common.no_record,
        rerun_connect: common.rerun_connect.clone(),
        perception,
        segmenter,
        quiet: false,
        interrupt,
        console,
    })
}

/// Starts the web console and prints its URL (the only place the token is shown).
fn start_console(
    common: &CommonArgs,
    interrupt: &carina_hal::Interrupt,
) -> Result<carina_console::Console> {
    if common.console_allow_remote && common.console_bind.ip().is_loopback() {
        eprintln!("note: --console-allow-remote has no effect on a loopback address");
    }
    let c = carina_console::Console::start(
        carina_console::ConsoleOptions {
            bind: common.console_bind,
            allow_remote: common.console_allow_remote,
        },
        interrupt.clone(),
    )?;
    if !c.addr().ip().is_loopback() {
        eprintln!(
            "warning: the console listens on {}, which other machines may reach; anyone with the URL below can act on this run",
            c.addr()
        );
    }
    println!("console: {}", c.url());
    use std::io::Write;
    let _ = std::io::stdout().flush();
    Ok(c)
}

/// Prints a run's result; an incomplete run or a lost capture is an error after the results
/// were written.
fn report(outcome: TrialOutcome) -> Result<()> {
    println!("{}", outcome.headline);
    println!("results in {}", outcome.out.display());
    if let Some(e) = outcome.observer_error {
        bail!("{e} (results in {})", outcome.out.display());
    }
    if !outcome.completed {
        bail!(
            "the trial did not complete: {:?} (partial results in {})",
            outcome.ended,
            outcome.out.display()
        );
    }
    Ok(())
}

/// Runs `carina trial`.
pub fn run(args: &TrialArgs) -> Result<()> {
    let perception = super::study::perception_choice(args.perception, &args.model)?;
    let opts = options(&args.common, perception, args.segmenter.choice()?)?;
    let outcome = match (args.backend, &args.scene, &args.config) {
        (Backend::Sim, Some(scene), None) => sim::run(scene, &opts)?,
        (Backend::Sim, None, _) => {
            bail!("the sim backend needs a scene file: carina trial scenes/model_1.toml")
        }
        (Backend::Sim, Some(_), Some(_)) => {
            bail!("--config is for --backend ur; the sim backend reads the scene file")
        }
        (Backend::Ur, None, Some(config)) => ur::run(config, &opts)?,
        (Backend::Ur, _, None) => bail!("--backend ur needs --config cell.toml"),
        (Backend::Ur, Some(_), Some(_)) => {
            bail!("--backend ur reads the cell from --config; drop the scene argument")
        }
    };
    report(outcome)
}

/// Runs `carina scripted`.
pub fn run_scripted(args: &ScriptedArgs) -> Result<()> {
    let mut opts = options(
        &args.common,
        PerceptionChoice::Truth,
        carina_trial::SegmenterChoice::ClassMap,
    )?;
    if opts.out.is_none() {
        // Its own default folder, so it never overwrites the perception trial's.
        let name = carina_core::scene::Scene::load(&args.scene)?.name;
        opts.out = Some(PathBuf::from("sim_results").join(format!("scripted_{name}")));
    }
    report(sim::run(&args.scene, &opts)?)
}
