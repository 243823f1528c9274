//! `carina trial --backend ur --config cell.toml`: the workflow on the real cell (UR10e with
//! the cautery, UR5 with the camera, captures from the camera's export folder), with a person
//! at the terminal approving every segmentation and every cut.

use crate::robots::{CellRobots, CellUrdfs, RobotsAtEvents};
use crate::{PerceptionChoice, Result, TrialError, TrialOptions, TrialOutcome, create_out};
use carina_core::scene::SupervisorPolicy;
use carina_hal::{Arm, Cautery, TerminalSupervisor};
use carina_kinematics::ArmModel;
use carina_planner::CellModel;
use carina_ur::WallClock;
use carina_ur::cell::UrCell;
use carina_ur::config::CellConfig;
use carina_workflow::{
    CaptureWriter, Devices, Observers, Perception, ProcedureConfig, Progress, RecordKeeper,
    WorkflowSummary, write_cycles_csv, write_json,
};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest joint distance from home at which the trial starts (rad).
const HOME_TOLERANCE_RAD: f64 = 0.01;

/// How long the primary interface may take to send the kinematics calibration (it streams at
/// 10 Hz; a loaded network or controller may be slow to accept the connection).
const CALIBRATION_READ_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(3);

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

/// Runs the trial on the cell of `config`.
pub fn run(config: &Path, opts: &TrialOptions) -> Result<TrialOutcome> {
    let wall = std::time::Instant::now();
    let cfg = CellConfig::load(config)?;
    let Some(proc) = cfg.procedure.clone() else {
        return Err(TrialError::Refused(format!(
            "{}: no [procedure] section (field `procedure`): the trial needs the tissue pose and the URDFs; see crates/carina-ur/examples/cell.example.toml",
            config.display()
        )));
    };
    if opts.supervisor == Some(SupervisorPolicy::Auto) {
        return Err(TrialError::Refused(
            "--supervisor auto is refused on the UR backend: real hardware needs a person to approve every segmentation and cut".into(),
        ));
    }
    let model_file = match &opts.perception {
        PerceptionChoice::Model => None,
        PerceptionChoice::ModelFile(m) => Some(m.as_path()),
        PerceptionChoice::Truth => {
            return Err(TrialError::Refused(
                "--perception truth is sim only: the real cell has no ground-truth labels".into(),
            ));
        }
    };
    let mut planner = cfg.planner.clone();
    if let Some(c) = opts.cuts {
        planner.cuts = c;
        planner.validate(&config.display().to_string())?;
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results").join("trial_ur"));
    create_out(&out)?;
    let perception = crate::load_perception(model_file, &opts.segmenter)?;
    eprintln!(
        "[1/3] reading the arms' kinematics calibrations, connecting to the UR10e and the UR5 ..."
    );
    let mut arm = carina_ur::calibration::calibrated_model(
        "ur10e",
        &cfg.robots.ur10e,
        &ArmModel::ur10e_from_urdf(&proc.ur10e_urdf, Some(&proc.tool_urdf))?,
        CALIBRATION_READ_TIMEOUT,
    )?;
    // Plan within the cell's joint-speed cap, so the host guards accept every motion.
    let capped =
        carina_hal::guard::capped(arm.limits().clone(), cfg.safety.max_joint_speed_rad_per_s);
    let v: [f64; 6] = capped
        .max_velocity_rad_per_s
        .as_slice()
        .try_into()
        .map_err(|_| {
            TrialError::Refused(format!(
                "{}: the UR10e URDF does not have 6 joints",
                proc.ur10e_urdf.display()
            ))
        })?;
    arm.set_velocity_limits(v)?;
    let ur5 = carina_ur::calibration::calibrated_model(
        "ur5",
        &cfg.robots.ur5,
        &ArmModel::ur5_from_urdf(&proc.ur5_urdf, None)?,
        CALIBRATION_READ_TIMEOUT,
    )?;
    for (name, model) in [("ur10e", &arm), ("ur5", &ur5)] {
        eprintln!("  {name}: {}", carina_ur::calibration::describe(model));
    }
    let ur5_model = ur5.clone();

    let cell = UrCell::connect(&cfg, Arc::new(arm.clone()), Arc::new(ur5))?;
    let home = cfg.robots.ur10e.home_q_rad;
    let q = cell.ur10e.joint_state()?.positions_rad;
    let off = q
        .iter()
        .zip(home)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    if off > HOME_TOLERANCE_RAD {
        return Err(TrialError::Refused(format!(
            "the UR10e is {off:.3} rad from robots.ur10e.home_q_rad; move it home (pendant) before the trial"
        )));
    }
    cell.cautery.set_power_w(0.0)?;

    // The gripper where the cell file says it stands (the cut is then checked against its
    // jaws, as on the simulated cell); without one, against nothing but the wall.
    let tool_solids = carina_planner::tool_solids(&proc.tool_urdf)?;
    let mut obstacles = Vec::new();
    if let (Some(urdf), Some(pose)) = (&proc.gripper_urdf, &proc.gripper_pose) {
        let trachea_from_gripper = proc.tissue_pose.to_pose().inverse() * pose.to_pose();
        obstacles = carina_planner::urdf_solids(urdf, "gripper_base", &[])?;
        for o in &mut obstacles {
            o.pose = trachea_from_gripper * o.pose;
        }
    }
    let tool_model = crate::tool_model(&proc.tool_urdf)?;
    let model = CellModel {
        arm: &arm,
        world_from_base: cfg.robots.ur10e.base.to_pose(),
        world_from_trachea: proc.tissue_pose.to_pose(),
        home_q_rad: home,
        tool_solids: &tool_solids,
        obstacles_in_trachea: &obstacles,
        arm_solids: None,
        standing_in_base: &[],
        tool_model: Some(&tool_model),
        seen_from_believed: carina_core::Pose::identity(),
    };
    let mut pcfg = ProcedureConfig::from_sections(&planner, &cfg.supervisor, &cfg.cautery);
    pcfg.grip_x_m = proc.grip_x_m;
    let terminal = TerminalSupervisor::stdio();
    let web = opts.console.as_ref().map(|c| c.supervisor());
    let supervisor: &dyn carina_hal::Supervisor = match &web {
        Some(w) => w,
        None => &terminal,
    };
    let clock = WallClock::new();
    let dev = Devices {
        arm: &cell.ur10e,
        camera: &cell.camera,
        cautery: &*cell.cautery,
        gripper: &*cell.gripper,
        clock: &clock,
        supervisor,
        interrupt: &opts.interrupt,
    };
    let mut progress = Progress { cuts: planner.cuts };
    // Nothing a decision was based on is lost: every capture is kept.
    let mut captures = CaptureWriter::new(&out, true);
    let mut keeper = RecordKeeper::default();
    // The rerun recording, on the cell's clock; failing it loses nothing else.
    let (recorder, mut recording_error) = crate::start_recording(opts, &out);
    if let Some(r) = &recorder {
        r.set_world_from_trachea(&model.world_from_trachea);
    }
    let mut recording = recorder.as_ref().map(|r| r.clocked(&clock));
    // The robots at each event, from the controllers' joint states (the cell file names no
    // camera mount or gripper URDF: the arms and the tool are drawn).
    let mut robots = match &recorder {
        Some(r) => {
            let urdfs = CellUrdfs {
                ur10e: &proc.ur10e_urdf,
                ur5: &proc.ur5_urdf,
                tool: &proc.tool_urdf,
                camera_mount: None,
                gripper: None,
            };
            let world_from = |c: &carina_ur::config::ControllerConfig| c.base.to_pose();
            match CellRobots::load(
                urdfs,
                (&arm, world_from(&cfg.robots.ur10e)),
                (&ur5_model, world_from(&cfg.robots.ur5)),
            ) {
                Ok(robots) => Some(RobotsAtEvents::new(
                    r,
                    robots,
                    (&cell.ur10e as &dyn Arm, &cell.ur5 as &dyn Arm),
                    arm.clone(),
                    &clock,
                )),
                Err(e) => {
                    recording_error.get_or_insert(format!("drawing the robots: {e}"));
                    None
                }
            }
        }
        None => None,
    };
    let mut console_view = opts.console.as_ref().map(|c| c.observer());
    if let Some(c) = &opts.console {
        c.record_to(&out.join("console.jsonl"))?;
    }
    let mut observers = Observers::new()
        .with(&mut keeper)
        .with(&mut progress)
        .with(&mut captures);
    if let Some(c) = console_view.as_mut() {
        observers = observers.with(c);
    }
    if let Some(r) = robots.as_mut() {
        observers = observers.with(r);
    }
    if let Some(r) = recording.as_mut() {
        observers = observers.with(r);
    }
    eprintln!(
        "[2/3] running the workflow: {} cuts; every segmentation and cut is asked {} ...",
        planner.cuts,
        if web.is_some() {
            "on the web console"
        } else {
            "on this terminal"
        }
    );
    let read_status = || {
        let arm = |a: &dyn Arm| a.joint_state();
        match (arm(&cell.ur10e), arm(&cell.ur5), cell.cautery.power_w()) {
            (Ok(a), Ok(b), Ok(p)) => crate::console::status(
                p,
                (&a.positions_rad, &a.velocities_rad_per_s),
                (&b.positions_rad, &b.velocities_rad_per_s),
            ),
            (a, b, p) => {
                let mut s = crate::console::status(f64::NAN, (&[], &[]), (&[], &[]));
                s.error = [a.err(), b.err(), p.err()]
                    .into_iter()
                    .flatten()
                    .map(|e| e.to_string())
                    .next();
                s
            }
        }
    };
    let result = crate::console::with_status(opts.console.as_ref(), read_status, || {
        crate::catch_panic(|| {
            carina_workflow::run(
                dev,
                Perception {
                    detector: &perception.detector,
                    segmenter: perception.segmenter(),
                },
                &model,
                &pcfg,
                &mut observers,
            )
        })
    });
    drop(observers);
    let report = crate::report_of(result, &keeper, &dev)?;
    if let Some(c) = &opts.console {
        c.set_finished(&format!("{:?}", report.ended));
    }
    // Whatever happened, leave the cautery off and the arm still.
    let _ = carina_hal::safety::stop_all(&*cell.cautery, &[&cell.ur10e as &dyn Arm]);
    drop(recording);
    drop(robots);
    if let Some(r) = recorder {
        recording_error = recording_error.or(crate::finish_recording(&r));
    }

    eprintln!("[3/3] writing the results ...");
    let summary = UrSummary {
        backend: "ur",
        config_file: config.display().to_string(),
        supervisor: if web.is_some() {
            "web console"
        } else {
            "interactive (terminal)"
        },
        perception_model: perception.describe(),
        cuts_planned: planner.cuts,
        workflow: WorkflowSummary::of(&report),
        wall_time_s: wall.elapsed().as_secs_f64(),
    };
    write_json(&out.join("summary.json"), &summary)?;
    write_cycles_csv(&out.join("cycles.csv"), &report, &[])?;
    let headline = format!(
        "ur: {:?}; {} cuts, {} snapshots, {} supervisor interventions, {:.0} s",
        report.ended,
        report.cycles.len(),
        report.images(),
        report.interventions(),
        summary.wall_time_s
    );
    Ok(TrialOutcome {
        headline,
        out,
        completed: report.ended.is_complete(),
        ended: report.ended,
        observer_error: crate::observer_errors([captures.error, recording_error]),
    })
}
