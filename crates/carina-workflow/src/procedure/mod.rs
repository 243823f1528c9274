//! The procedure: one resection cycle after another, each
//! *image → detect → review → segment → fit → plan → review → reach-in → resect → retract →
//! tension*, until every planned cut is made, the tumor is gone, the supervisor stops it or a
//! stage fails. Any failure switches the cautery off and stops the arm before it is reported.

use crate::config::{JAW_SAFETY_M, ProcedureConfig};
use crate::observer::Observer;
use crate::record::{CycleRecord, Report};
use crate::state::{Ended, Stage};
use crate::{Result, WorkflowError};
use carina_core::{DetectionClass, LabeledBox, Pose};
use carina_hal::sequence::run_motion_until;
use carina_hal::{
    Arm, Cautery, Clock, CutReview, Decision, Gripper, HalError, Interrupt, RgbdCamera,
    SegmentationReview, Supervisor, safety,
};
use carina_perception::{
    Detector, Segmentation, Segmenter, perception_flags, segment_frame_excluding,
    segmentation_flags,
};
use carina_planner::{CellModel, CutTool, PlannedPath};
use nalgebra::Point3;
use std::time::Instant;

mod tool_check;

/// The devices the procedure drives.
#[derive(Clone, Copy)]
pub struct Devices<'a> {
    /// The UR10e with the cautery (guarded by the backend's safety decorators).
    pub arm: &'a dyn Arm,
    /// The RGBD camera.
    pub camera: &'a dyn RgbdCamera,
    /// The electrocautery output.
    pub cautery: &'a dyn Cautery,
    /// The gripper that tensions the tumor.
    pub gripper: &'a dyn Gripper,
    /// The backend's clock.
    pub clock: &'a dyn Clock,
    /// The person (or simulated expert) who approves segmentations and cuts.
    pub supervisor: &'a dyn Supervisor,
    /// Raised from outside to stop the procedure: checked at every stage and while the arm
    /// moves; the run then ends [`Ended::Interrupted`] with the cautery off and the arm stopped.
    pub interrupt: &'a Interrupt,
}

/// The perception models.
#[derive(Clone, Copy)]
pub struct Perception<'a> {
    /// Trachea and tumor boxes.
    pub detector: &'a dyn Detector,
    /// Box-prompted masks.
    pub segmenter: &'a dyn Segmenter,
}

/// Step by which the first pass backs away from the jaws until the tool clears them (m).
const COLLISION_BACKOFF_M: f64 = 0.00025;

/// What a cycle came to.
enum CycleEnd {
    /// The cut was made.
    Cut,
    /// No tumor left to cut.
    NoTumor,
    /// The supervisor rejected every attempt.
    Stopped(Stage, String),
}

/// A cycle that failed in `stage`.
struct Failure {
    stage: Stage,
    error: WorkflowError,
}

/// The state carried from one cycle to the next.
#[derive(Default)]
struct Carry {
    /// Every pass cut so far, in order (m along the airway).
    passes_x_m: Vec<f64>,
    /// The tumor's extent in the first snapshot.
    first_extent: Option<carina_planner::TumorExtent>,
    /// The next cycle's first pass as predicted in this cycle, with the y range and top it
    /// was planned over.
    predicted: Option<Prediction>,
    /// The cut approved last, with the stretches that cut tissue, for the next snapshot to
    /// judge how it was executed.
    last_cut: Option<carina_planner::ExecutedCut>,
    /// Area of the tumor box the last segmentation used (px²), for the area-jump flag.
    last_tumor_box_area_px2: Option<f64>,
}

/// A pass planned one cycle ahead, and what it was planned over.
struct Prediction {
    path: PlannedPath,
    y_range_m: (f64, f64),
    z_top_m: f64,
}

/// The plan of one attempt before review.
struct Plan {
    path: PlannedPath,
    next: Option<Prediction>,
    rmse_m: Option<f64>,
}

/// One run of the procedure.
struct Run<'a, 'o> {
    dev: Devices<'a>,
    perception: Perception<'a>,
    /// The cell as the workflow believes it, with the tip correction the tool checks measured.
    cell: CellModel<'a>,
    cfg: &'a ProcedureConfig,
    observer: &'o mut dyn Observer,
    trachea_from_world: Pose,
    carry: Carry,
    /// The stage now running, and when it began (backend clock, wall clock).
    stage: Stage,
    stage_start: (std::time::Duration, Instant),
}

/// Runs the procedure. `Err` only for a configuration that cannot start; everything that happens
/// once it runs — faults included — is in the report, with the cycles completed so far.
pub fn run(
    dev: Devices<'_>,
    perception: Perception<'_>,
    cell: &CellModel<'_>,
    cfg: &ProcedureConfig,
    observer: &mut dyn Observer,
) -> Result<Report> {
    cfg.validate()?;
    let mut run = Run {
        dev,
        perception,
        cell: *cell,
        cfg,
        observer,
        trachea_from_world: cell.world_from_trachea.inverse(),
        carry: Carry::default(),
        stage: Stage::Imaging,
        stage_start: (dev.clock.now(), Instant::now()),
    };
    let mut cycles = Vec::new();
    let mut ended = Ended::CutsDone;
    let mut unfinished = None;
    for cycle in 0..cfg.planner.cuts {
        let mut rec = CycleRecord {
            cycle,
            ..CycleRecord::default()
        };
        let outcome = run.cycle(&mut rec);
        run.close_stage(&mut rec);
        match outcome {
            Ok(CycleEnd::Cut) => {
                run.observer.cycle_done(&rec);
                cycles.push(rec);
            }
            Ok(CycleEnd::NoTumor) => {
                ended = if cycle == 0 {
                    Ended::Stopped {
                        cycle,
                        stage: Stage::SegmentationReview,
                        reason: "no tumor detected in the first snapshot".into(),
                    }
                } else {
                    Ended::TumorDetached { cycle }
                };
                unfinished = Some(rec);
                break;
            }
            Ok(CycleEnd::Stopped(stage, reason)) => {
                ended = Ended::Stopped {
                    cycle,
                    stage,
                    reason,
                };
                unfinished = Some(rec);
                break;
            }
            Err(f) => {
                // Whatever failed, nothing keeps cutting or moving.
                let stop = safety::stop_all(dev.cautery, &[dev.arm]);
                let mut error = f.error.to_string();
                if let Err(e) = &stop {
                    error.push_str(&format!("; stopping also failed: {e}"));
                }
                ended = match f.error {
                    WorkflowError::Hal(HalError::Interrupted(_)) if stop.is_ok() => {
                        Ended::Interrupted {
                            cycle,
                            stage: f.stage,
                        }
                    }
                    _ => Ended::Faulted {
                        cycle,
                        stage: f.stage,
                        error,
                    },
                };
                unfinished = Some(rec);
                break;
            }
        }
    }
    // The correction the last cuts ran with: the last check that was applied.
    let applied = cycles
        .iter()
        .chain(unfinished.iter())
        .filter_map(|c: &CycleRecord| c.tool_check.filter(|t| t.applied))
        .next_back()
        .unwrap_or_default();
    Ok(Report {
        cycles,
        unfinished,
        ended,
        schedule_x_m: run.carry.passes_x_m.clone(),
        tumor_length_m: run.carry.first_extent.map(|e| e.length_m()),
        tip_correction_world_m: applied.offset_world_m,
    })
}

/// Keeps the best-scoring box of each class.
fn best_per_class(boxes: &[LabeledBox]) -> Vec<LabeledBox> {
    let mut out: Vec<LabeledBox> = Vec::new();
    for b in boxes {
        match out.iter_mut().find(|o| o.class == b.class) {
            Some(o) if o.score < b.score => *o = *b,
            Some(_) => {}
            None => out.push(*b),
        }
    }
    out.sort_by_key(|b| b.class);
    out
}

fn has(boxes: &[LabeledBox], class: DetectionClass) -> bool {
    boxes.iter().any(|b| b.class == class)
}

/// A stage's result carrying the stage it failed in.
trait InStage<T> {
    fn in_stage(self, stage: Stage) -> std::result::Result<T, Failure>;
}

impl<T, E: Into<WorkflowError>> InStage<T> for std::result::Result<T, E> {
    fn in_stage(self, stage: Stage) -> std::result::Result<T, Failure> {
        self.map_err(|e| Failure {
            stage,
            error: e.into(),
        })
    }
}

/// What one snapshot led to.
enum Attempt {
    /// An approved cut, ready to execute.
    Approved(PlannedPath),
    /// Re-image (the supervisor rejected something).
    Retry(Stage, String),
    /// Stop the procedure for a person to decide.
    Stop(Stage, String),
    /// Nothing left to cut.
    NoTumor,
}

impl Run<'_, '_> {
    /// Ends the current stage's timing and starts `next`, unless a stop was requested.
    fn enter(&mut self, rec: &mut CycleRecord, next: Stage) -> std::result::Result<(), Failure> {
        self.close_stage(rec);
        self.stage = next;
        if self.dev.interrupt.is_raised() {
            return Err(Failure {
                stage: next,
                error: HalError::Interrupted(format!("stop requested before {}", next.name()))
                    .into(),
            });
        }
        self.observer.stage(rec.cycle, next);
        Ok(())
    }

    fn close_stage(&mut self, rec: &mut CycleRecord) {
        let (clock0, wall0) = self.stage_start;
        let clock1 = self.dev.clock.now();
        *rec.stage_clock_s.entry(self.stage).or_default() +=
            clock1.saturating_sub(clock0).as_secs_f64();
        *rec.stage_wall_s.entry(self.stage).or_default() += wall0.elapsed().as_secs_f64();
        self.stage_start = (clock1, Instant::now());
    }

    fn cycle(&mut self, rec: &mut CycleRecord) -> std::result::Result<CycleEnd, Failure> {
        let mut last = (Stage::Imaging, String::new());
        for _ in 0..=self.cfg.max_reimages {
            match self.attempt(rec)? {
                Attempt::Approved(path) => {
                    self.execute(rec, &path)?;
                    return Ok(CycleEnd::Cut);
                }
                Attempt::NoTumor => return Ok(CycleEnd::NoTumor),
                Attempt::Stop(stage, reason) => return Ok(CycleEnd::Stopped(stage, reason)),
                Attempt::Retry(stage, reason) => {
                    rec.rejections += 1;
                    last = (stage, reason);
                }
            }
        }
        Ok(CycleEnd::Stopped(
            last.0,
            format!(
                "{} (after {} snapshots in cycle {})",
                last.1, rec.images, rec.cycle
            ),
        ))
    }

    /// Image, detect, review, segment, fit, plan and review once.
    fn attempt(&mut self, rec: &mut CycleRecord) -> std::result::Result<Attempt, Failure> {
        let cycle = rec.cycle;
        self.enter(rec, Stage::Imaging)?;
        let frame = self.dev.camera.capture().in_stage(Stage::Imaging)?;
        self.observer.captured(cycle, rec.images, &frame);
        rec.images += 1;

        self.enter(rec, Stage::Detection)?;
        let detections = best_per_class(
            &self
                .perception
                .detector
                .detect(&frame)
                .in_stage(Stage::Detection)?,
        );
        rec.detections = detections.clone();
        self.observer.detected(cycle, &detections);
        let mut flags = perception_flags(&frame, &detections, self.carry.last_tumor_box_area_px2);
        // The jaws' pixels: flagged where the trachea mask holds them, and kept out of the wall's
        // cloud whatever the segmentation.
        let gripper = match self
            .perception
            .detector
            .gripper_box(&frame)
            .in_stage(Stage::Detection)?
        {
            Some(b) => self
                .perception
                .segmenter
                .segment_gripper(&frame, &b)
                .in_stage(Stage::Segmentation)?,
            None => None,
        };
        // The detector's own boxes are segmented before the review, as the paper's supervisor
        // saw the masks: the masks' own flags (the segmenter's quality score, gripper pixels in
        // the trachea mask) reach the review, and an approval uses this segmentation. A box the
        // segmenter cannot use is the supervisor's to replace: its error is raised only if these
        // boxes are approved.
        let detected_seg = if has(&detections, DetectionClass::Tumor)
            && has(&detections, DetectionClass::Trachea)
        {
            let seg = segment_frame_excluding(
                self.perception.segmenter,
                &frame,
                &detections,
                gripper.as_ref(),
            );
            if let Ok(seg) = &seg {
                flags.extend(segmentation_flags(seg, gripper.as_ref()));
            }
            Some(seg)
        } else {
            None
        };
        rec.perception_flags = flags.clone();

        self.enter(rec, Stage::SegmentationReview)?;
        let review = SegmentationReview {
            cycle,
            frame: &frame,
            detections: &detections,
            score_threshold: self.cfg.supervisor.detection_score_threshold,
            flags: &flags,
        };
        let mut approved_seg = None;
        let boxes = match self.dev.supervisor.review_segmentation(&review) {
            Decision::Approve => {
                rec.boxes_from_supervisor = false;
                approved_seg = detected_seg;
                detections
            }
            Decision::ReplaceBoxes(b) => {
                rec.boxes_from_supervisor = true;
                best_per_class(&b)
            }
            Decision::Reject { reason } => {
                return Ok(Attempt::Retry(Stage::SegmentationReview, reason));
            }
        };
        rec.boxes_used = boxes.clone();
        if !has(&boxes, DetectionClass::Tumor) {
            return Ok(Attempt::NoTumor);
        }
        if !has(&boxes, DetectionClass::Trachea) {
            return Ok(Attempt::Retry(
                Stage::SegmentationReview,
                "no trachea box to segment".into(),
            ));
        }

        self.enter(rec, Stage::Segmentation)?;
        let seg = approved_seg
            .unwrap_or_else(|| {
                segment_frame_excluding(self.perception.segmenter, &frame, &boxes, gripper.as_ref())
            })
            .in_stage(Stage::Segmentation)?;
        self.carry.last_tumor_box_area_px2 = boxes
            .iter()
            .find(|b| b.class == DetectionClass::Tumor)
            .map(|b| b.bbox.area_px2());
        rec.trachea_points = seg.trachea_cloud_in_world.len();
        rec.tumor_points = seg.tumor_cloud_in_world.len();
        self.observer.segmented(cycle, &boxes, &seg);
        self.check_executed_cut(rec, &frame);

        if self.tool_check_due(rec)
            && let Some(reason) = self.tool_check(rec, &seg)?
        {
            return Ok(Attempt::Stop(Stage::ToolCheck, reason));
        }
        let attempt = self.plan_and_review(rec, &seg)?;
        if let Attempt::Approved(path) = &attempt {
            // The cut to judge on the next snapshot, with where it meets tissue on this one.
            let tissue = self.points_over(&frame, &path.points_in_trachea);
            self.carry.last_cut = Some(carina_planner::ExecutedCut::new(
                path,
                self.tool().kerf_radius_m,
                &tissue,
            ));
        }
        Ok(attempt)
    }

    fn in_trachea(&self, cloud: &carina_core::PointCloud) -> Vec<Point3<f64>> {
        cloud
            .valid_points()
            .map(|p| self.trachea_from_world * p)
            .collect()
    }

    /// The snapshot's depth points over a path (trachea frame).
    fn points_over(
        &self,
        frame: &carina_core::RgbdFrame,
        path: &[Point3<f64>],
    ) -> Vec<Point3<f64>> {
        carina_planner::points_over_path(
            frame,
            &self.trachea_from_world,
            path,
            self.tool().kerf_radius_m,
        )
    }

    /// Judges the last cut on this snapshot: its re-imaged kerf against the kerf surface it
    /// was planned to leave. A flagged cut has the tool checked again before the next one.
    fn check_executed_cut(&self, rec: &mut CycleRecord, frame: &carina_core::RgbdFrame) {
        let Some(cut) = &self.carry.last_cut else {
            return;
        };
        rec.executed_cut = cut.check(&self.points_over(frame, &cut.points_in_trachea));
        rec.executed_cut_flagged = rec
            .executed_cut
            .is_some_and(|c| c.rmse_m >= self.cfg.supervisor.executed_cut_threshold_m);
    }

    fn plan_and_review(
        &mut self,
        rec: &mut CycleRecord,
        seg: &Segmentation,
    ) -> std::result::Result<Attempt, Failure> {
        let cycle = rec.cycle;
        let p = &self.cfg.planner;
        self.enter(rec, Stage::SurfaceFit)?;
        // The lumen only: the rims and the outer wall fold the cloud over (see lumen_points).
        let trachea = carina_planner::lumen_points(&self.in_trachea(&seg.trachea_cloud_in_world));
        let surface = carina_planner::fit_trachea(&trachea, &p.surface_model, p.robust_fit)
            .in_stage(Stage::SurfaceFit)?;
        rec.surface_fit_rmse_m = surface.rmse_m(&trachea);

        self.enter(rec, Stage::Planning)?;
        let trust = carina_planner::FitTrust::new(&surface, &trachea);
        let Some(plan) = self
            .plan(rec, seg, &surface, &trust)
            .in_stage(Stage::Planning)?
        else {
            return Ok(Attempt::NoTumor);
        };
        let (path, rmse) = (plan.path, plan.rmse_m);
        rec.cut_x_m = path.x_m;
        rec.passes = path.pass_x_m.len();
        rec.cut_length_m = path
            .points_in_trachea
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum();
        rec.self_supervision_rmse_m = rmse;
        let threshold_m = self.cfg.supervisor.self_supervision_threshold_m;
        rec.self_supervision_flagged = rmse.is_some_and(|r| r >= threshold_m);
        let next = plan.next;
        self.observer
            .planned(cycle, &surface, &path, next.as_ref().map(|n| &n.path));

        self.enter(rec, Stage::CutReview)?;
        let cut_path = carina_planner::to_cut_path(
            &path,
            &self.cell.world_from_trachea,
            p.pitch_rad,
            self.cfg.speed_m_per_s,
            self.cfg.power_w,
        );
        let review = CutReview {
            cycle,
            path: &cut_path,
            self_supervision_rmse_m: rmse,
            threshold_m,
            executed_cut_rmse_m: rec.executed_cut.map(|c| c.rmse_m),
            executed_cut_threshold_m: self.cfg.supervisor.executed_cut_threshold_m,
        };
        match self.dev.supervisor.review_cut(&review) {
            Decision::Approve => {
                // The prediction of the next cut is kept only once this cut goes ahead.
                self.carry.predicted = next;
                Ok(Attempt::Approved(path))
            }
            Decision::ReplaceBoxes(_) => Ok(Attempt::Retry(
                Stage::CutReview,
                "boxes are no answer to a cut review".into(),
            )),
            Decision::Reject { reason } => Ok(Attempt::Retry(Stage::CutReview, reason)),
        }
    }

    /// The electrode as the planner sees it: the kerf at the planned power and speed.
    /// Where the first pass starts (`None`: the cell does not know where the jaws are).
    ///
    /// With the jaws' shapes known, the first pass starts with its kerf reaching the grip
    /// point (the tool leans away from the gripper, so under a jaw high above the floor the
    /// tip reaches past its face) and [`Procedure::plan`] backs it off until the cut clears
    /// every obstacle. Without the shapes, the kerf stops [`JAW_SAFETY_M`] short of the jaws'
    /// −x face.
    fn first_pass_start(&self, tool: &CutTool) -> Option<f64> {
        let g = self.cfg.grip_x_m?;
        Some(if self.cell.obstacles_in_trachea.is_empty() {
            g - self.cfg.jaw_half_length_m - JAW_SAFETY_M - tool.kerf_radius_m
        } else {
            g - tool.kerf_radius_m
        })
    }

    fn tool(&self) -> CutTool {
        CutTool {
            kerf_radius_m: self.cfg.kerf().kerf_radius_m,
            active_length_m: self.cfg.cautery.active_length_m,
            pitch_rad: self.cfg.planner.pitch_rad,
        }
    }

    /// This cycle's passes from the tumor as imaged now (`None`: no tumor left beyond the
    /// last pass), the self-supervision RMSE of the pass predicted last cycle, and the
    /// prediction of the next cycle's first pass.
    fn plan(
        &mut self,
        rec: &CycleRecord,
        seg: &Segmentation,
        surface: &carina_surface::FittedSurface,
        trust: &carina_planner::FitTrust,
    ) -> carina_planner::Result<Option<Plan>> {
        let p = &self.cfg.planner;
        let tool = self.tool();
        let spacing = carina_planner::pass_spacing_m(tool.kerf_radius_m, p.scallop_height_m)?;
        let front = self.carry.passes_x_m.last().copied();
        // The tumor still to cut: what lies beyond the last kerf (the severed part is peeled
        // back over the front, toward the gripper).
        let tumor: Vec<Point3<f64>> = self
            .in_trachea(&seg.tumor_cloud_in_world)
            .into_iter()
            .filter(|q| front.is_none_or(|f| q.x < f - tool.kerf_radius_m))
            .collect();
        let mut first_x = None;
        let extent = match self.carry.first_extent {
            None => {
                let mut extent = carina_planner::tumor_extent(&tumor)?;
                self.carry.first_extent = Some(extent);
                // The segmented tumor bleeds past its true end, where the jaws sit.
                extent.x_max_m -= self.cfg.gripper_margin_m;
                first_x = self.first_pass_start(&tool);
                extent
            }
            // Cutting works from the gripper side: the far end and the sides do not move, and
            // a thin edge seen in cycle 0 may fade from later snapshots (or the whole rest,
            // when it lies low against the wall); the band goes on to the far end seen.
            Some(e0) => match carina_planner::tumor_extent(&tumor) {
                Ok(mut extent) => {
                    extent.x_min_m = extent.x_min_m.min(e0.x_min_m);
                    extent.y_min_m = extent.y_min_m.min(e0.y_min_m);
                    extent.y_max_m = extent.y_max_m.max(e0.y_max_m);
                    extent
                }
                // Too little of it seen now (before or after dropping stray points).
                Err(carina_planner::PlannerError::TooFewPoints { .. }) => e0,
                Err(e) => return Err(e),
            },
        };
        let cycles_left = p.cuts - rec.cycle;
        let index = rec.cycle as usize;
        // The first cut goes as close to the jaws as the tool clears them by the margin; any
        // other collision is a refusal.
        let obstacles = self.obstacles_seen_from_the_tip();
        let (schedule, path) = loop {
            let Some(schedule) =
                carina_planner::cycle_schedule(&extent, front, first_x, cycles_left, spacing)?
            else {
                return Ok(None);
            };
            let path = match carina_planner::plan_band(
                surface, trust, &schedule, p.offset_m, &tool, index,
            ) {
                // All the tumor left lies within the clearance: done.
                Err(carina_planner::PlannerError::NothingToCut { .. }) => return Ok(None),
                r => r?,
            };
            let hit = carina_planner::first_collision(
                &path,
                p.pitch_rad,
                self.cell.tool_solids,
                &obstacles,
                JAW_SAFETY_M,
            );
            match hit {
                None => break (schedule, path),
                Some(_)
                    if front.is_none()
                        && schedule.x_m[0] - COLLISION_BACKOFF_M > extent.x_min_m =>
                {
                    first_x = Some(schedule.x_m[0] - COLLISION_BACKOFF_M);
                }
                Some(c) => {
                    let tip = path.points_in_trachea[c.sample];
                    return Err(carina_planner::PlannerError::Collision {
                        index,
                        tool: c.tool,
                        obstacle: c.obstacle,
                        tip_m: [tip.x, tip.y, tip.z],
                        distance_m: c.distance_m,
                        margin_m: JAW_SAFETY_M,
                    });
                }
            }
        };
        let rmse_m = match &self.carry.predicted {
            Some(pred) => match carina_planner::plan_pass(
                surface,
                trust,
                pred.path.x_m,
                pred.y_range_m,
                pred.z_top_m,
                p.offset_m,
                &tool,
                pred.path.index,
            ) {
                Ok(now) => Some(carina_planner::path_rmse_m(&pred.path, &now)?),
                // The predicted pass has no tumor or no trusted surface on this snapshot (it
                // was freed, or lies in the cut's shadow): there is nothing to compare.
                Err(
                    carina_planner::PlannerError::NothingToCut { .. }
                    | carina_planner::PlannerError::NoSurface { .. },
                ) => None,
                Err(e) => return Err(e),
            },
            None => None,
        };
        let y_range_m = (schedule.y_min_m, schedule.y_max_m);
        // A prediction that cannot be planned on this snapshot is simply not made.
        let next = schedule.next_x_m.and_then(|x| {
            carina_planner::plan_pass(
                surface,
                trust,
                x,
                y_range_m,
                schedule.z_top_m,
                p.offset_m,
                &tool,
                rec.cycle as usize + 1,
            )
            .ok()
            .map(|path| Prediction {
                path,
                y_range_m,
                z_top_m: schedule.z_top_m,
            })
        });
        Ok(Some(Plan { path, next, rmse_m }))
    }

    /// Reach-in, resect, retract, tension.
    fn execute(
        &mut self,
        rec: &mut CycleRecord,
        path: &PlannedPath,
    ) -> std::result::Result<(), Failure> {
        let p = &self.cfg.planner;
        let traj =
            carina_planner::plan_cycle(&self.cell, path, p.pitch_rad, self.cfg.speed_m_per_s)
                .in_stage(Stage::Planning)?;
        let (arm, cautery, clock) = (self.dev.arm, self.dev.cautery, self.dev.clock);
        let margin = self.cfg.motion_margin;
        let stop = self.dev.interrupt;
        let run_motion =
            |t: &carina_core::Trajectory| run_motion_until(arm, clock, t, margin, stop);

        self.enter(rec, Stage::ReachIn)?;
        safety::guarded(cautery, &[arm], || {
            cautery.set_power_w(0.0)?;
            run_motion(&traj.reach_in)
        })
        .in_stage(Stage::ReachIn)?;

        self.enter(rec, Stage::Resect)?;
        let power_w = self.cfg.power_w;
        rec.energized_s = safety::guarded(cautery, &[arm], || {
            cautery.set_power_w(power_w)?;
            let t_on = clock.now();
            run_motion(&traj.cut)?;
            cautery.set_power_w(0.0)?;
            Ok((clock.now() - t_on).as_secs_f64())
        })
        .in_stage(Stage::Resect)?;

        self.enter(rec, Stage::Retract)?;
        safety::guarded(cautery, &[arm], || run_motion(&traj.retract)).in_stage(Stage::Retract)?;

        self.carry.passes_x_m.extend(&path.pass_x_m);

        self.enter(rec, Stage::Tension)?;
        if self.cfg.tension_per_cut_m > 0.0 {
            self.dev
                .gripper
                .retract_m(self.cfg.tension_per_cut_m)
                .in_stage(Stage::Tension)?;
        }
        Ok(())
    }
}
