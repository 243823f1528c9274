//! `carina study`: many trials in parallel (random tissue models or given scenes), one CSV
//! row each, a summary, plots; `carina study merge` joins shards. The logic is
//! `carina_trial::study`.

use super::trial::PerceptionArg;
use anyhow::{Result, bail};
use carina_trial::PerceptionChoice;
use carina_trial::study::{self, Shard, Source, StudySpec};
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Arguments of `carina study`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct StudyArgs {
    /// `merge`, or nothing to run a study.
    #[command(subcommand)]
    pub command: Option<StudyCommand>,
    /// Number of seeded random tissue models (indices 0..N).
    #[arg(long)]
    pub models: Option<usize>,
    /// The study's seed; model i's seed derives from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only model I of the seed (re-runs one row of a study; --models not needed).
    #[arg(long, value_name = "I", conflicts_with_all = ["scenes", "shard"])]
    pub index: Option<usize>,
    /// Run these scene files instead of random models (also writes paper_table.md).
    #[arg(long, num_args = 1.., conflicts_with_all = ["models", "index"])]
    pub scenes: Vec<PathBuf>,
    /// The scene whose cell (robots, camera, cautery, planner, supervisor) random models use.
    #[arg(long, default_value = "scenes/model_1.toml")]
    pub template: PathBuf,
    /// Parallel trials (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard K of M: the models with index % M == K-1.
    #[arg(long, value_name = "K/M")]
    pub shard: Option<Shard>,
    /// Output folder (default sim_results/study_<seed>[_shard_K_of_M] or sim_results/study_scenes).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cuts per trial (default: the scene's planner.cuts).
    #[arg(long)]
    pub cuts: Option<u32>,
    /// Perception: the ONNX model or the sim's ground truth.
    #[arg(long, value_enum, default_value_t = PerceptionArg::Model)]
    pub perception: PerceptionArg,
    /// ONNX perception model (default: the shipped one).
    #[arg(long)]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub segmenter: SegmenterArgs,
    /// Hand-eye translation error drawn into each random model: σ per axis (m).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub hand_eye_sigma_m: f64,
    /// Hand-eye rotation error drawn into each random model: σ per axis (rad).
    #[arg(long, default_value_t = 0.0, value_name = "RAD")]
    pub hand_eye_rotation_sigma_rad: f64,
    /// UR5↔UR10e registration error drawn into each random model: σ per axis (m).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub registration_sigma_m: f64,
    /// Tool bend drawn into each random model: σ (m).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub tool_bend_sigma_m: f64,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// `carina study` subcommands.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Join the folders of a study's shards into the outputs the unsplit study writes.
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged study's folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Runs `carina study`.
pub fn run(args: &StudyArgs) -> Result<()> {
    if let Some(StudyCommand::Merge { dirs, out }) = &args.command {
        return report(study::merge(dirs, out)?);
    }
    let perception = perception_choice(args.perception, &args.model)?;
    let source = match (args.scenes.is_empty(), args.models, args.index) {
        (false, _, _) => Source::Scenes(args.scenes.clone()),
        (true, None, None) => {
            bail!("say how many models (--models N), or give scenes (--scenes FILE…)")
        }
        (true, models, index) => Source::Random {
            models: models.unwrap_or(1),
            seed: args.seed,
            template: args.template.clone(),
            index,
        },
    };
    let out = args.out.clone().unwrap_or_else(|| {
        let name = match (&source, args.shard) {
            (Source::Scenes(_), _) => "study_scenes".to_string(),
            (_, Some(s)) => format!("study_{}_shard_{}_of_{}", args.seed, s.k, s.m),
            (_, None) => match args.index {
                Some(i) => format!("study_{}_index_{i}", args.seed),
                None => format!("study_{}", args.seed),
            },
        };
        PathBuf::from("sim_results").join(name)
    });
    let spec = StudySpec {
        source,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        shard: args.shard,
        out,
        cuts: args.cuts,
        perception,
        segmenter: args.segmenter.choice()?,
        progress: !args.quiet,
        errors: study::ErrorSpread {
            hand_eye_sigma_m: args.hand_eye_sigma_m,
            hand_eye_rotation_sigma_rad: args.hand_eye_rotation_sigma_rad,
            registration_sigma_m: args.registration_sigma_m,
            tool_bend_sigma_m: args.tool_bend_sigma_m,
        },
    };
    if spec.jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let e = &spec.errors;
    for (flag, v) in [
        ("--hand-eye-sigma-m", e.hand_eye_sigma_m),
        (
            "--hand-eye-rotation-sigma-rad",
            e.hand_eye_rotation_sigma_rad,
        ),
        ("--registration-sigma-m", e.registration_sigma_m),
        ("--tool-bend-sigma-m", e.tool_bend_sigma_m),
    ] {
        if !(v.is_finite() && (0.0..=0.01).contains(&v)) {
            bail!("{flag} must be in [0, 0.01] (got {v})");
        }
    }
    if !e.is_zero() && !matches!(spec.source, Source::Random { .. }) {
        bail!(
            "the error spreads are drawn into random models; given scenes keep their own [errors]"
        );
    }
    report(study::run(&spec)?)
}

/// Segmenter choice on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SegmenterArg {
    /// The box-prompted segmenter (`--segmenter-model`, default the shipped one).
    Prompt,
    /// The detector's class map cut to the box (the first stand-in, for comparison).
    ClassMap,
}

/// `--segmenter` and `--segmenter-model` (shared by `carina trial`, `study` and `bench`).
#[derive(Debug, Clone, clap::Args)]
pub struct SegmenterArgs {
    /// The segmenter the detector's boxes prompt (`--perception model` only).
    #[arg(long, value_enum, default_value_t = SegmenterArg::Prompt)]
    pub segmenter: SegmenterArg,
    /// Box-prompted segmenter file (default: the shipped `models/carina_prompt_seg.onnx`).
    #[arg(long)]
    pub segmenter_model: Option<PathBuf>,
}

impl SegmenterArgs {
    /// The segmenter these arguments ask for.
    pub fn choice(&self) -> Result<carina_trial::SegmenterChoice> {
        use carina_trial::SegmenterChoice;
        Ok(match (self.segmenter, &self.segmenter_model) {
            (SegmenterArg::Prompt, None) => SegmenterChoice::Prompt,
            (SegmenterArg::Prompt, Some(m)) => SegmenterChoice::PromptFile(m.clone()),
            (SegmenterArg::ClassMap, None) => SegmenterChoice::ClassMap,
            (SegmenterArg::ClassMap, Some(_)) => {
                bail!(
                    "--segmenter-model is for --segmenter prompt; --segmenter class-map uses the detector's model"
                )
            }
        })
    }
}

/// The perception of `--perception` and `--model` (shared with `carina bench`).
pub fn perception_choice(p: PerceptionArg, model: &Option<PathBuf>) -> Result<PerceptionChoice> {
    Ok(match (p, model) {
        (PerceptionArg::Model, None) => PerceptionChoice::Model,
        (PerceptionArg::Model, Some(m)) => PerceptionChoice::ModelFile(m.clone()),
        (PerceptionArg::Truth, None) => PerceptionChoice::Truth,
        (PerceptionArg::Truth, Some(_)) => {
            bail!("--model is for --perception model; --perception truth uses no model")
        }
    })
}

fn report(r: study::StudyReport) -> Result<()> {
    let s = &r.summary;
    println!(
        "{} models: {} completed, {} faulted, {} failed to run, {} perforated; success {:.1} %",
        s.models, s.completed, s.faulted, s.failed_to_run, s.perforated, s.success_rate_pct
    );
    for m in s.metrics.iter().filter(|m| {
        matches!(
            m.metric.as_str(),
            "tumor_volume_removed_pct" | "tumor_only_removed_pct" | "min_wall_thickness_mm"
        )
    }) {
        println!(
            "  {}: p5 {:.2}, p50 {:.2}, p95 {:.2}",
            m.metric, m.p5, m.p50, m.p95
        );
    }
    println!("{}", r.timing_line);
    println!("results in {}", r.out.display());
    Ok(())
}
