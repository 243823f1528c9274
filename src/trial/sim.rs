//! `carina trial <scene>` on the simulated cell: the workflow (ONNX perception, surface fit,
//! planner, supervisor) drives the rapier cell; every step is checked against ground truth.

use crate::scripted::report::{distance_to_polyline, write_json};
use crate::trial::expert::SimExpert;
use crate::trial::output::{CycleTruth, IouSummary, WorkflowSummary, write_cycles_csv};
use crate::trial::truth::{LabeledCamera, heights_above_goal_m};
use crate::trial::{TrialOptions, load_perception, procedure_config};
use anyhow::{Context, Result, bail};
use carina_core::io::capture::{CapturePaths, write_capture};
use carina_core::scene::{Scene, SupervisorPolicy};
use carina_core::{DetectionClass, LabeledBox, RgbdFrame};
use carina_hal::{Supervisor, TerminalSupervisor};
use carina_perception::{Segmentation, box_iou, mask_iou};
use carina_planner::{CellModel, PlannedPath};
use carina_sim::SimBackend;
use carina_sim::cell::ArmId;
use carina_surface::FittedSurface;
use carina_tissue::{CutGoal, OutcomeSummary};
use carina_workflow::{CycleRecord, Devices, Observer, Perception, Progress, Stage};
use nalgebra::Point3;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The sim run's `summary.json`.
#[derive(Debug, Serialize)]
struct SimSummary {
    scene: String,
    scene_file: String,
    seed: u64,
    backend: &'static str,
    supervisor: &'static str,
    perception_model: String,
    cuts_planned: u32,
    workflow: WorkflowSummary,
    detection_iou: IouSummary,
    max_path_error_mm: Option<f64>,
    outcome: OutcomeSummary,
    expert_log: Vec<String>,
    sim_time_s: f64,
    wall_time_s: f64,
    events: Vec<String>,
}

/// Ground-truth checks as the workflow runs.
struct SimObserver<'a> {
    backend: &'a SimBackend,
    camera: &'a LabeledCamera,
    goal: CutGoal,
    captures: Option<PathBuf>,
    truths: Vec<CycleTruth>,
    /// The path being executed, in the world frame.
    path_in_world: Vec<Point3<f64>>,
    world_from_trachea: carina_core::Pose,
    progress: Progress,
    error: Option<String>,
}

impl SimObserver<'_> {
    fn truth(&mut self, cycle: u32) -> &mut CycleTruth {
        let i = cycle as usize;
        if self.truths.len() <= i {
            self.truths.resize(i + 1, CycleTruth::default());
        }
        &mut self.truths[i]
    }

    fn max_path_error_m(&self) -> f64 {
        self.backend.with_cell(|c| {
            c.tip_track()
                .iter()
                .map(|(_, p)| distance_to_polyline(p, &self.path_in_world))
                .fold(0.0, f64::max)
        })
    }
}

fn box_of(boxes: &[LabeledBox], class: DetectionClass) -> Option<&LabeledBox> {
    boxes.iter().find(|b| b.class == class)
}

impl Observer for SimObserver<'_> {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.progress.stage(cycle, stage);
        match stage {
            // Track the tip only while the cautery is on.
            Stage::Resect => self.backend.with_cell(|c| c.record_tip_track(true)),
            Stage::Retract => {
                let e = self.max_path_error_m() * 1e3;
                self.truth(cycle).max_path_error_mm = Some(e);
                self.backend.with_cell(|c| c.record_tip_track(false));
            }
            _ => {}
        }
    }

    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        if let Some(dir) = &self.captures {
            let stem = format!("cycle_{cycle}_{image}");
            if let Err(e) = write_capture(&CapturePaths::new(dir, stem), frame, None) {
                self.error.get_or_insert(format!("writing a capture: {e}"));
            }
        }
    }

    fn segmented(&mut self, cycle: u32, boxes: &[LabeledBox], seg: &Segmentation) {
        let Some(truth) = self.camera.latest() else {
            return;
        };
        let t_tr = truth.mask(DetectionClass::Trachea);
        let t_tu = truth.mask(DetectionClass::Tumor);
        let b_tr = truth.bbox(DetectionClass::Trachea);
        let b_tu = truth.bbox(DetectionClass::Tumor);
        let r = self.truth(cycle);
        r.trachea_mask_iou = mask_iou(&seg.trachea_mask, &t_tr);
        r.tumor_mask_iou = mask_iou(&seg.tumor_mask, &t_tu);
        r.trachea_box_iou = b_tr
            .zip(box_of(boxes, DetectionClass::Trachea))
            .map(|(t, d)| box_iou(&t, &d.bbox));
        r.tumor_box_iou = b_tu
            .zip(box_of(boxes, DetectionClass::Tumor))
            .map(|(t, d)| box_iou(&t, &d.bbox));
    }

    fn planned(
        &mut self,
        cycle: u32,
        _surface: &FittedSurface,
        path: &PlannedPath,
        _next: Option<&PlannedPath>,
    ) {
        self.path_in_world = path
            .points_in_trachea
            .iter()
            .map(|p| self.world_from_trachea * p)
            .collect();
        // The planned path against the true surface + offset.
        let (lo, hi) =
            heights_above_goal_m(self.backend, self.path_in_world.iter(), self.goal.offset_m)
                .into_iter()
                .flatten()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
                    (lo.min(d), hi.max(d))
                });
        let t = self.truth(cycle);
        t.path_below_goal_mm = lo.is_finite().then_some(lo * 1e3);
        t.path_above_goal_mm = hi.is_finite().then_some(hi * 1e3);
    }

    fn cycle_done(&mut self, record: &CycleRecord) {
        self.progress.cycle_done(record);
        let goal = self.goal;
        let removed = self
            .backend
            .with_cell(|c| c.tissue().summary(&goal).tumor_volume_removed_pct);
        self.truth(record.cycle).tumor_volume_removed_pct = Some(removed);
        eprintln!("      tumor removed so far {removed:.1} % (ground truth)");
    }
}

/// Runs the trial and writes `summary.json`, `cycles.csv` (and captures).
pub fn run(scene_path: &Path, opts: &TrialOptions) -> Result<()> {
    let wall = Instant::now();
    let mut scene = Scene::load(scene_path)?;
    if let Some(c) = opts.cuts {
        scene.planner.cuts = c;
        scene.validate()?;
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sim_results").join(format!("trial_{}", scene.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let (perception, model_path) = load_perception(opts.model.as_deref())?;
    eprintln!(
        "[1/3] building the simulated cell for {} (perception model {}) ...",
        scene.name,
        model_path.display()
    );
    let backend = SimBackend::from_scene(&scene)?;
    let camera = LabeledCamera::new(backend.camera.clone());
    let calib = backend.calibration();
    let arm = backend.with_cell(|c| c.kinematics(ArmId::Ur10e).clone());
    let cell = CellModel {
        arm: &arm,
        world_from_base: calib.world_from_ur10e_base,
        // Where the operator placed the tissue: the scene's pose, not the simulator's state.
        world_from_trachea: scene.tissue.pose.to_pose(),
        home_q_rad: scene.robots.ur10e.home_q_rad,
    };
    let mut cfg = procedure_config(&scene.planner, &scene.supervisor, &scene.cautery);
    // Where the jaws were clamped: a cell fact, like the tissue pose.
    let g = carina_sim::cell::GRIP_POINT_IN_GRIPPER_BASE;
    let grip_in_world =
        backend.with_cell(|c| c.world_from_gripper_base()) * Point3::new(g[0], g[1], g[2]);
    cfg.grip_x_m = Some((cell.world_from_trachea.inverse() * grip_in_world).x);
    let expert = SimExpert::new(&backend, &camera, scene.planner.offset_m);
    let terminal = TerminalSupervisor::stdio();
    let policy = opts.supervisor.unwrap_or(scene.supervisor.policy);
    let (supervisor, supervisor_name): (&dyn Supervisor, _) = match policy {
        SupervisorPolicy::Auto => (&expert, "simulated expert (ground truth)"),
        SupervisorPolicy::Interactive => (&terminal, "interactive (terminal)"),
    };
    let dev = Devices {
        arm: &backend.ur10e,
        camera: &camera,
        cautery: &backend.cautery,
        gripper: &backend.gripper,
        clock: &backend.clock,
        supervisor,
    };
    let mut observer = SimObserver {
        backend: &backend,
        camera: &camera,
        goal: CutGoal {
            offset_m: scene.planner.offset_m,
        },
        captures: opts.captures.then(|| out.clone()),
        truths: Vec::new(),
        path_in_world: Vec::new(),
        world_from_trachea: cell.world_from_trachea,
        progress: Progress {
            cuts: scene.planner.cuts,
        },
        error: None,
    };
    eprintln!(
        "[2/3] running the workflow: {} cuts, supervisor {supervisor_name} ...",
        scene.planner.cuts
    );
    let report = carina_workflow::run(
        dev,
        Perception {
            detector: &perception,
            segmenter: &perception,
        },
        &cell,
        &cfg,
        &mut observer,
    )?;

    eprintln!("[3/3] measuring the outcome ...");
    let (outcome, sim_time_s, events) = backend.with_cell(|c| {
        (
            c.tissue().summary(&observer.goal),
            c.time_s(),
            c.events()
                .iter()
                .map(|e| format!("{e:?}"))
                .collect::<Vec<_>>(),
        )
    });
    let truths = observer.truths.clone();
    let summary = SimSummary {
        scene: scene.name.clone(),
        scene_file: scene_path.display().to_string(),
        seed: scene.seed,
        backend: "sim",
        supervisor: supervisor_name,
        perception_model: model_path.display().to_string(),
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
    };
    write_json(&out.join("summary.json"), &summary)?;
    write_cycles_csv(&out.join("cycles.csv"), &report, &truths)?;
    if let Some(e) = observer.error {
        bail!("{e} (results in {})", out.display());
    }
    let o = &summary.outcome;
    let iou = &summary.detection_iou;
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2}"));
    println!(
        "{}: {:?}; {} cuts, tumor removed {:.1} %, healthy removed {:.1} mm³, perforated {}, lumen reopened {:.1} %, cut-surface RMSE {} mm; IoU trachea {} tumor {}; {} supervisor interventions; {:.0} s simulated in {:.1} s",
        scene.name,
        report.ended,
        report.cycles.len(),
        o.tumor_volume_removed_pct,
        o.healthy_volume_removed_mm3,
        o.perforated,
        o.lumen_reopening_pct,
        f(o.cut_surface_rmse_mm),
        f(iou.trachea_mask_iou_mean),
        f(iou.tumor_mask_iou_mean),
        report.interventions(),
        sim_time_s,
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
