//! `carina trial --backend ur --config cell.toml`: the workflow on the real cell (UR10e with
//! the cautery, UR5 with the camera, captures from the camera's export folder), with a person
//! at the terminal approving every segmentation and every cut.

use crate::scripted::report::write_json;
use crate::trial::output::{WorkflowSummary, write_cycles_csv};
use crate::trial::{TrialOptions, load_perception};
use anyhow::{Context, Result, bail};
use carina_core::RgbdFrame;
use carina_core::io::capture::{CapturePaths, write_capture};
use carina_core::scene::SupervisorPolicy;
use carina_hal::{Arm, Cautery, TerminalSupervisor};
use carina_kinematics::Arm as KinArm;
use carina_planner::CellModel;
use carina_ur::WallClock;
use carina_ur::cell::UrCell;
use carina_ur::config::CellConfig;
use carina_workflow::{Devices, Observer, Perception, ProcedureConfig, Progress, Stage};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest joint distance from home at which the trial starts (rad).
const HOME_TOLERANCE_RAD: f64 = 0.01;

/// The hardware run's `summary.json`.
#[derive(Debug, Serialize)]
struct UrSummary {
    backend: &'static str,
    config_file: String,
    supervisor: &'static str,
    perception_model: String,
    cuts_planned: u32,
    workflow: WorkflowSummary,
    wall_time_s: f64,
}

/// Keeps every capture the workflow saw (nothing lost) and prints progress.
struct UrObserver {
    out: PathBuf,
    progress: Progress,
    error: Option<String>,
}

impl Observer for UrObserver {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.progress.stage(cycle, stage);
    }
    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        let paths = CapturePaths::new(&self.out, format!("cycle_{cycle}_{image}"));
        match write_capture(&paths, frame, None) {
            Ok(()) => eprintln!("      capture saved: {}", paths.color_png().display()),
            Err(e) => {
                self.error.get_or_insert(format!("writing a capture: {e}"));
            }
        }
    }
    fn cycle_done(&mut self, record: &carina_workflow::CycleRecord) {
        self.progress.cycle_done(record);
    }
}

/// Runs the trial on the cell of `config`.
pub fn run(config: &Path, opts: &TrialOptions) -> Result<()> {
    let wall = std::time::Instant::now();
    let cfg = CellConfig::load(config)?;
    let Some(proc) = cfg.procedure.clone() else {
        bail!(
            "{}: no [procedure] section (field `procedure`): the trial needs the tissue pose, the URDFs and the planner settings; see crates/carina-ur/examples/cell.example.toml",
            config.display()
        );
    };
    if opts.supervisor == Some(SupervisorPolicy::Auto) {
        bail!(
            "--supervisor auto is refused on the UR backend: real hardware needs a person to approve every segmentation and cut"
        );
    }
    let mut planner = proc.planner.clone();
    if let Some(c) = opts.cuts {
        planner.cuts = c;
        planner.validate(&config.display().to_string())?;
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results").join("trial_ur"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let (perception, model_path) = load_perception(opts.model.as_deref())?;
    let mut arm = KinArm::ur10e_from_urdf(&proc.ur10e_urdf, Some(&proc.tool_urdf))
        .with_context(|| format!("loading {}", proc.ur10e_urdf.display()))?;
    // Plan within the cell's joint-speed cap, so the host guards accept every motion.
    let capped =
        carina_ur::cell::capped(arm.limits().clone(), cfg.safety.max_joint_speed_rad_per_s);
    let v: [f64; 6] = capped
        .max_velocity_rad_per_s
        .as_slice()
        .try_into()
        .context("the UR10e URDF does not have 6 joints")?;
    arm.set_velocity_limits(v)?;
    let ur5 = KinArm::ur5_from_urdf(&proc.ur5_urdf, None)
        .with_context(|| format!("loading {}", proc.ur5_urdf.display()))?;

    eprintln!("[1/3] connecting to the UR10e and the UR5 ...");
    let cell = UrCell::connect(&cfg, Arc::new(arm.clone()), Arc::new(ur5))?;
    let home = cfg.robots.ur10e.home_q_rad;
    let q = cell.ur10e.joint_state()?.positions_rad;
    let off = q
        .iter()
        .zip(home)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    if off > HOME_TOLERANCE_RAD {
        bail!(
            "the UR10e is {off:.3} rad from robots.ur10e.home_q_rad; move it home (pendant) before the trial"
        );
    }
    cell.cautery.set_power_w(0.0)?;

    let model = CellModel {
        arm: &arm,
        world_from_base: cfg.robots.ur10e.base.to_pose(),
        world_from_trachea: proc.tissue_pose.to_pose(),
        home_q_rad: home,
    };
    let mut pcfg = ProcedureConfig::new(planner.clone(), proc.supervisor);
    pcfg.power_w = cfg.cautery.power_w;
    pcfg.speed_m_per_s = proc.speed_m_per_s;
    pcfg.tension_per_cut_m = proc.tension_per_cut_m;
    pcfg.grip_x_m = proc.grip_x_m;
    let supervisor = TerminalSupervisor::stdio();
    let clock = WallClock::new();
    let dev = Devices {
        arm: &cell.ur10e,
        camera: &cell.camera,
        cautery: &*cell.cautery,
        gripper: &*cell.gripper,
        clock: &clock,
        supervisor: &supervisor,
    };
    let mut observer = UrObserver {
        out: out.clone(),
        progress: Progress { cuts: planner.cuts },
        error: None,
    };
    eprintln!(
        "[2/3] running the workflow: {} cuts; every segmentation and cut is asked on this terminal ...",
        planner.cuts
    );
    let report = carina_workflow::run(
        dev,
        Perception {
            detector: &perception,
            segmenter: &perception,
        },
        &model,
        &pcfg,
        &mut observer,
    )?;
    // Whatever happened, leave the cautery off and the arm still.
    let _ = carina_hal::safety::stop_all(&*cell.cautery, &[&cell.ur10e as &dyn Arm]);

    eprintln!("[3/3] writing the results ...");
    let summary = UrSummary {
        backend: "ur",
        config_file: config.display().to_string(),
        supervisor: "interactive (terminal)",
        perception_model: model_path.display().to_string(),
        cuts_planned: planner.cuts,
        workflow: WorkflowSummary::of(&report),
        wall_time_s: wall.elapsed().as_secs_f64(),
    };
    write_json(&out.join("summary.json"), &summary)?;
    write_cycles_csv(&out.join("cycles.csv"), &report, &[])?;
    if let Some(e) = observer.error {
        bail!("{e} (results in {})", out.display());
    }
    println!(
        "ur: {:?}; {} cuts, {} snapshots, {} supervisor interventions, {:.0} s",
        report.ended,
        report.cycles.len(),
        report.images(),
        report.interventions(),
        summary.wall_time_s
    );
    println!("results in {}", out.display());
    if !report.ended.is_complete() {
        bail!(
            "the trial did not complete: {:?} (partial results in {})",
            report.ended,
            out.display()
        );
    }
    Ok(())
}
