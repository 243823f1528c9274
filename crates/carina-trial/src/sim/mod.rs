//! The digital twin's trial: a scene on the simulated cell. The workflow (perception, surface
//! fit, planner, supervisor) drives the rapier cell, and every cycle is scored against the
//! ground truth the workflow never sees.

pub mod expert;
pub mod observer;
pub mod perception;
pub mod record;
pub mod replay;
pub mod truth;

use crate::{PerceptionChoice, Result, TrialOptions, TrialOutcome, create_out, tool_model};
use carina_core::scene::{Scene, SupervisorPolicy};
use carina_hal::{Supervisor, TerminalSupervisor};
use carina_planner::CellModel;
use carina_sim::SimBackend;
use carina_sim::cell::{ArmId, CAUTERY_URDF, GRIPPER_URDF};
use carina_tissue::{CutGoal, OutcomeSummary};
use carina_workflow::{
    CaptureWriter, Devices, IouSummary, Observers, Perception, ProcedureConfig, Progress,
    RecordKeeper, WorkflowSummary, write_cycles_csv, write_json,
};
use expert::SimExpert;
use observer::TruthObserver;
use perception::TruthPerception;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use truth::LabeledCamera;

/// The sim run's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SimSummary {
    /// Scene name.
    pub scene: String,
    /// The scene file (or how the scene was made).
    pub scene_file: String,
    /// The scene's master seed.
    pub seed: u64,
    /// `sim`.
    pub backend: &'static str,
    /// Who supervised.
    pub supervisor: &'static str,
    /// The perception model file, or the ground truth.
    pub perception_model: String,
    /// Cuts the planner was asked for.
    pub cuts_planned: u32,
    /// The workflow's part, the same on every backend.
    pub workflow: WorkflowSummary,
    /// Mean IoUs against the labels.
    pub detection_iou: IouSummary,
    /// Worst tip distance from the planned path while energized (mm).
    pub max_path_error_mm: Option<f64>,
    /// The paper's outcome metrics on the voxel ground truth.
    pub outcome: OutcomeSummary,
    /// The simulated expert's interventions.
    pub expert_log: Vec<String>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Faults and safety events of the cell.
    pub events: Vec<String>,
    /// The state the run left the cell in, measured over [`SETTLE`] after it ended.
    pub final_state: FinalState,
}

/// What the cell was doing when the run had ended: how a fault, a stop request or a panic left
/// it (the cautery must be off and the arm still).
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// Cautery power as the device reports it (W).
    pub cautery_power_w: f64,
    /// The UR10e's fastest joint speed over [`SETTLE`] (its displacement over the window, rad,
    /// divided by the window, s): zero for an arm at rest, whatever its servo jitter.
    pub ur10e_joint_speed_rad_per_s: f64,
}

/// The window over which the cell's final state is measured, once the run has ended (simulated
/// time): a stopped arm is brought to rest within a few servo periods, so its joints should
/// not move over a quarter second; one still cutting at 2 mm/s turns its joints by ~1e-3 rad.
const SETTLE: std::time::Duration = std::time::Duration::from_millis(250);

/// Measures [`FinalState`] through the hal traits, so it reads as it would on any backend: the
/// cautery's power, and the UR10e's joint positions at the start and the end of [`SETTLE`].
pub fn final_state(
    cautery: &dyn carina_hal::Cautery,
    arm: &dyn carina_hal::Arm,
    clock: &dyn carina_hal::Clock,
) -> carina_hal::Result<FinalState> {
    let q0 = arm.joint_state()?.positions_rad;
    clock.sleep(SETTLE);
    let q1 = arm.joint_state()?.positions_rad;
    let moved = q0
        .iter()
        .zip(&q1)
        .fold(0.0_f64, |m, (a, b)| m.max((b - a).abs()));
    Ok(FinalState {
        cautery_power_w: cautery.power_w()?,
        ur10e_joint_speed_rad_per_s: moved / SETTLE.as_secs_f64(),
    })
}

/// One finished sim trial, as a study aggregates it.
#[derive(Debug, Clone)]
pub struct SimTrial {
    /// What `summary.json` holds.
    pub summary: SimSummary,
    /// The workflow's record.
    pub report: carina_workflow::Report,
    /// The ground-truth checks per cycle.
    pub truths: Vec<carina_workflow::CycleTruth>,
    /// The first capture-write error, if any.
    pub observer_error: Option<String>,
}

/// What `summary.json` names the perception of a run.
const TRUTH_PERCEPTION: &str = "ground truth (the simulated camera's labels)";

/// Loads the scene of `scene_path`, runs the trial and writes `summary.json`, `cycles.csv` (and
/// the captures, and with `opts.record` the rerun recording) into the output folder (default
/// `sim_results/trial_<scene>`).
pub fn run(scene_path: &Path, opts: &TrialOptions) -> Result<TrialOutcome> {
    let scene = Scene::load(scene_path)?;
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results").join(format!("trial_{}", scene.name)));
    let trial = run_scene(scene, &scene_path.display().to_string(), &out, opts)?;
    let summary = &trial.summary;
    let o = &summary.outcome;
    let iou = &summary.detection_iou;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2}"));
    let headline = format!(
        "{}: {:?}; {} cuts, tumor removed {:.1} % (paper-style {:.1} %), healthy removed {:.1} mm³, perforated {}, lumen reopened {:.1} %, cut-surface RMSE {} mm; IoU trachea {} tumor {}; {} supervisor interventions; {:.0} s simulated in {:.1} s",
        summary.scene,
        trial.report.ended,
        trial.report.cycles.len(),
        o.tumor_only_removed_pct,
        o.tumor_volume_removed_pct,
        o.healthy_volume_removed_mm3,
        o.perforated,
        o.lumen_reopening_pct,
        f(o.cut_surface_rmse_mm),
        f(iou.trachea_mask_iou_mean),
        f(iou.tumor_mask_iou_mean),
        trial.report.interventions(),
        summary.sim_time_s,
        summary.wall_time_s
    );
    Ok(TrialOutcome {
        headline,
        out,
        completed: trial.report.ended.is_complete(),
        ended: trial.report.ended,
        observer_error: trial.observer_error,
    })
}

/// Runs the trial of `scene` (its `opts.cuts` override applied) and writes `summary.json`,
/// `cycles.csv` (and, with `opts.captures`, the captures) into `out`; `scene_file` says where the
/// scene came from. With `opts.quiet` nothing is printed.
pub fn run_scene(
    scene: Scene,
    scene_file: &str,
    out: &Path,
    opts: &TrialOptions,
) -> Result<SimTrial> {
    let (name, seed) = (scene.name.clone(), scene.seed);
    match crate::catch_panic(|| run_scene_inner(scene, scene_file, out, opts)) {
        Ok(r) => r,
        Err(message) => {
            // A panic outside the workflow (the workflow's own are caught inside): the folder
            // still says what happened.
            let error = format!("internal error (panic): {message}");
            let stub = serde_json::json!({
                "scene": name,
                "scene_file": scene_file,
                "seed": seed,
                "backend": "sim",
                "workflow": { "completed": false },
                "error": error,
            });
            create_out(out)?;
            write_json(&out.join("summary.json"), &stub)?;
            Err(crate::TrialError::Refused(format!(
                "{error} (summary in {})",
                out.display()
            )))
        }
    }
}

fn run_scene_inner(
    mut scene: Scene,
    scene_file: &str,
    out: &Path,
    opts: &TrialOptions,
) -> Result<SimTrial> {
    let wall = Instant::now();
    if let Some(c) = opts.cuts {
        scene.planner.cuts = c;
        scene.validate()?;
    }
    let out = out.to_path_buf();
    create_out(&out)?;
    let say = |line: String| {
        if !opts.quiet {
            eprintln!("{line}");
        }
    };
    let model = match &opts.perception {
        PerceptionChoice::Truth => None,
        PerceptionChoice::Model => Some(crate::load_perception(None, &opts.segmenter)?),
        PerceptionChoice::ModelFile(m) => Some(crate::load_perception(Some(m), &opts.segmenter)?),
    };
    let model_name = model.as_ref().map_or(
        TRUTH_PERCEPTION.to_string(),
        crate::LoadedPerception::describe,
    );
    say(format!(
        "[1/3] building the simulated cell for {} (perception: {model_name}) ...",
        scene.name,
    ));
    let backend = SimBackend::from_scene(&scene)?;
    let camera = LabeledCamera::new(backend.camera.clone());
    let calib = backend.calibration();
    let arm = backend.with_cell(|c| c.kinematics(ArmId::Ur10e).clone());
    // The cell's own geometry the planner checks the cut against: the tool, and the gripper
    // where it was clamped (stage at 0: tension only moves the jaws away from the cut).
    let tool_solids = carina_planner::tool_solids(&scene.resolve(Path::new(CAUTERY_URDF)))?;
    let trachea_from_gripper =
        scene.tissue.pose.to_pose().inverse() * backend.with_cell(|c| c.world_from_gripper_base());
    let mut obstacles =
        carina_planner::urdf_solids(&scene.resolve(Path::new(GRIPPER_URDF)), "gripper_base", &[])?;
    for o in &mut obstacles {
        o.pose = trachea_from_gripper * o.pose;
    }

    // The UR10e's transits are checked against the UR5 and its camera, which stand at their
    // home joints through the procedure (in the UR10e's base frame as the workflow believes).
    // The arms' meshes as the cell found them (search path, collision-free links).
    let search = carina_sim::robot_mesh::scene_mesh_search(&scene)?;
    let lookup = |cfg: &carina_core::scene::ArmConfig| carina_planner::MeshLookup {
        search: search.clone(),
        collision_free_links: cfg.collision_free_links.clone(),
    };
    let arm_solids = carina_planner::ArmSolids::load(
        &scene.resolve(&scene.robots.ur10e.urdf),
        &arm,
        &tool_solids,
        &lookup(&scene.robots.ur10e),
    )?;
    let ur5_urdf = scene.resolve(&scene.robots.ur5.urdf);
    let mount_urdf = scene.resolve(&scene.camera.mount_urdf);
    let standing = carina_planner::standing_arm_solids(
        "ur5",
        &carina_kinematics::ArmModel::ur5_from_urdf(&ur5_urdf, Some(&mount_urdf))?,
        &ur5_urdf,
        &lookup(&scene.robots.ur5),
        Some(&mount_urdf),
        &scene.robots.ur5.home_q_rad,
        &(calib.world_from_ur10e_base.inverse() * calib.world_from_ur5_base),
    )?;
    let tool_model = tool_model(&scene.resolve(Path::new(CAUTERY_URDF)))?;
    let cell = CellModel {
        arm: &arm,
        world_from_base: calib.world_from_ur10e_base,
        // Where the operator placed the tissue: the scene's pose, not the simulator's state.
        world_from_trachea: scene.tissue.pose.to_pose(),
        home_q_rad: scene.robots.ur10e.home_q_rad,
        tool_solids: &tool_solids,
        obstacles_in_trachea: &obstacles,
        arm_solids: Some(&arm_solids),
        standing_in_base: &standing,
        tool_model: Some(&tool_model),
        seen_from_believed: carina_core::Pose::identity(),
    };
    let mut cfg = ProcedureConfig::from_sections(&scene.planner, &scene.supervisor, &scene.cautery);
    // Where the jaws were clamped: a cell fact, like the tissue pose.
    let pull = backend.with_cell(|c| c.gripper_pull());
    cfg.grip_x_m = Some(pull.grip_in_trachea.x);
    let expert = SimExpert::new(&backend, &camera, scene.planner.offset_m);
    let terminal = TerminalSupervisor::stdio();
    let web = opts.console.as_ref().map(|c| c.supervisor());
    let policy = opts.supervisor.unwrap_or(scene.supervisor.policy);
    let (supervisor, supervisor_name): (&dyn Supervisor, _) = match (&web, policy) {
        (Some(w), _) => (w, "web console"),
        (None, SupervisorPolicy::Auto) => (&expert, "simulated expert (ground truth)"),
        (None, SupervisorPolicy::Interactive) => (&terminal, "interactive (terminal)"),
    };
    let dev = Devices {
        arm: &backend.ur10e,
        camera: &camera,
        cautery: &backend.cautery,
        gripper: &backend.gripper,
        clock: &backend.clock,
        supervisor,
        interrupt: &opts.interrupt,
    };
    let goal = CutGoal {
        offset_m: scene.planner.offset_m,
    };
    let mut progress = Progress {
        cuts: scene.planner.cuts,
    };
    let mut captures = CaptureWriter::new(&out, false);
    let pristine = backend.with_cell(|c| c.tissue().clone());
    let replay = replay::PlanReplay::new(
        pristine,
        cfg.cautery,
        (cfg.power_w, cfg.speed_m_per_s, cfg.planner.pitch_rad),
        pull,
        cfg.tension_per_cut_m,
    );
    let mut truth = TruthObserver::new(&backend, &camera, goal, cell.world_from_trachea, replay);
    truth.quiet = opts.quiet;
    // The rerun recording, beside the other writers: failing to start or write it loses
    // nothing else and is reported like a lost capture.
    let (mut recording, mut recording_error) = (None, None);
    let started = crate::open_recorder(opts, &out).map(|r| {
        r.and_then(|r| {
            record::SimRecording::start(r, &scene, &backend, &camera, &expert, goal, cfg.power_w)
        })
    });
    match started {
        Some(Ok(r)) => {
            truth.recorder = Some(r.recorder().clone());
            recording = Some(r);
        }
        Some(Err(e)) => recording_error = Some(format!("starting the recording: {e}")),
        None => {}
    }
    let mut keeper = RecordKeeper::default();
    let mut console_view = opts.console.as_ref().map(|c| c.observer());
    if let Some(c) = &opts.console {
        c.record_to(&out.join("console.jsonl"))?;
    }
    let mut observers = Observers::new().with(&mut keeper);
    if !opts.quiet {
        observers = observers.with(&mut progress);
    }
    if let Some(c) = console_view.as_mut() {
        observers = observers.with(c);
    }
    if opts.captures {
        observers = observers.with(&mut captures);
    }
    if let Some(r) = recording.as_mut() {
        // Before `truth`, which stops the tip track the recording reads at the retract.
        observers = observers.with(r);
    }
    let mut observers = observers.with(&mut truth);
    say(format!(
        "[2/3] running the workflow: {} cuts, supervisor {supervisor_name} ...",
        scene.planner.cuts
    ));
    let truth_perception = TruthPerception::new(&camera);
    let perception = match &model {
        Some(m) => Perception {
            detector: &m.detector,
            segmenter: m.segmenter(),
        },
        None => Perception {
            detector: &truth_perception,
            segmenter: &truth_perception,
        },
    };
    let read_status = || {
        backend.with_cell(|c| {
            let arm = |id| (c.actual_q(id), c.actual_qd(id));
            crate::console::status(c.power_w(), arm(ArmId::Ur10e), arm(ArmId::Ur5))
        })
    };
    let result = crate::console::with_status(opts.console.as_ref(), read_status, || {
        crate::catch_panic(|| carina_workflow::run(dev, perception, &cell, &cfg, &mut observers))
    });
    drop(observers);
    let report = crate::report_of(result, &keeper, &dev)?;
    if let Some(c) = &opts.console {
        c.set_finished(&format!("{:?}", report.ended));
    }
    recording_error = recording
        .and_then(record::SimRecording::finish)
        .or(recording_error);

    say("[3/3] measuring the outcome ...".into());
    let planned_removal_pct = truth.planned_removal_pct();
    let replay_error = truth.replay_error().map(str::to_string);
    let (mut outcome, sim_time_s, events) = backend.with_cell(|c| {
        (
            c.tissue().summary(&goal),
            c.time_s(),
            c.events()
                .iter()
                .map(|e| format!("{e:?}"))
                .collect::<Vec<_>>(),
        )
    });
    outcome.planned_tumor_removal_pct = planned_removal_pct;
    let truths = truth.truths;
    // Every metric above was taken when the run ended; the final state is measured after it.
    let final_state = final_state(&backend.cautery, &backend.ur10e, &backend.clock)?;
    let summary = SimSummary {
        scene: scene.name.clone(),
        scene_file: scene_file.to_string(),
        seed: scene.seed,
        backend: "sim",
        supervisor: supervisor_name,
        perception_model: model_name,
        cuts_planned: scene.planner.cuts,
        workflow: WorkflowSummary::of(&report),
        detection_iou: IouSummary::of(&truths),
        max_path_error_mm: truths
            .iter()
            .filter_map(|t| t.max_path_error_mm)
            .reduce(f64::max),
        outcome,
        expert_log: expert.log.lock().unwrap_or_else(|p| p.into_inner()).clone(),
        sim_time_s,
        wall_time_s: wall.elapsed().as_secs_f64(),
        events,
        final_state,
    };
    write_json(&out.join("summary.json"), &summary)?;
    write_cycles_csv(&out.join("cycles.csv"), &report, &truths)?;
    Ok(SimTrial {
        summary,
        report,
        truths,
        observer_error: crate::observer_errors([captures.error, recording_error, replay_error]),
    })
}
