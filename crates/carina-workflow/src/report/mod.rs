//! What every run writes, on either backend: the workflow's part of `summary.json`
//! ([`WorkflowSummary`]) and `cycles.csv` ([`write_cycles_csv`]), units in the names and
//! millimetres at this edge only. The ground-truth columns ([`CycleTruth`]) are filled where a
//! backend knows the truth (the simulated cell) and left empty elsewhere, so both backends write
//! one format.

use crate::record::{CycleRecord, Report};
use crate::state::{Ended, Stage};
use crate::{Result, WorkflowError};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Ground-truth measurements of one cycle (simulation only).
#[derive(Debug, Clone, Default, Serialize)]
pub struct CycleTruth {
    /// Mask IoU of the trachea segmentation with the true labels.
    pub trachea_mask_iou: Option<f64>,
    /// Mask IoU of the tumor segmentation with the true labels.
    pub tumor_mask_iou: Option<f64>,
    /// Box IoU of the detector's own trachea box (before any supervisor correction) with the
    /// true box; 0 when the trachea is in view and the detector found none.
    pub trachea_box_iou: Option<f64>,
    /// Box IoU of the detector's own tumor box with the true box; 0 when a tumor is in view
    /// and the detector found none.
    pub tumor_box_iou: Option<f64>,
    /// The detector's score of its trachea box, if it found one.
    pub trachea_score: Option<f64>,
    /// The detector's score of its tumor box, if it found one.
    pub tumor_score: Option<f64>,
    /// Tumor volume removed after this cycle's cut (%).
    pub tumor_volume_removed_pct: Option<f64>,
    /// Tumor the cuts so far remove when their plans are replayed exactly on the true tissue,
    /// where they mean to cut it (% of the tumor).
    pub planned_tumor_removal_pct: Option<f64>,
    /// Of the tumor above the goal surface, the share removed so far (%).
    pub resectable_tumor_removed_pct: Option<f64>,
    /// Worst distance of the actual tip, while energized, from the planned path placed on the
    /// true tissue (mm): execution and whatever calibration and tool error is left.
    pub max_path_error_mm: Option<f64>,
    /// Worst signed height of the planned path, placed on the true tissue (through the true
    /// calibration), above the true trachea surface + offset (mm; negative: below the goal,
    /// toward the wall).
    pub path_below_goal_mm: Option<f64>,
    /// Same, the highest point above the goal (mm).
    pub path_above_goal_mm: Option<f64>,
    /// The tip offset the tool check should have seen: where the true tip appears through the
    /// estimated calibration, minus where the cell believed it (world, mm).
    pub tool_offset_true_mm: Option<[f64; 3]>,
    /// Length of the measured minus the true offset (mm).
    pub tool_offset_error_mm: Option<f64>,
}

/// Mean of the present values.
pub fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Per-class mean IoUs over the run.
#[derive(Debug, Clone, Serialize)]
pub struct IouSummary {
    /// Mean trachea mask IoU.
    pub trachea_mask_iou_mean: Option<f64>,
    /// Mean tumor mask IoU.
    pub tumor_mask_iou_mean: Option<f64>,
    /// Mean trachea box IoU (the detector's own boxes).
    pub trachea_box_iou_mean: Option<f64>,
    /// Mean tumor box IoU (the detector's own boxes).
    pub tumor_box_iou_mean: Option<f64>,
    /// Mean detector score of the trachea boxes it found.
    pub trachea_score_mean: Option<f64>,
    /// Mean detector score of the tumor boxes it found.
    pub tumor_score_mean: Option<f64>,
}

impl IouSummary {
    /// Means over the cycles' truths.
    pub fn of(truths: &[CycleTruth]) -> Self {
        Self {
            trachea_mask_iou_mean: mean(truths.iter().map(|t| t.trachea_mask_iou)),
            tumor_mask_iou_mean: mean(truths.iter().map(|t| t.tumor_mask_iou)),
            trachea_box_iou_mean: mean(truths.iter().map(|t| t.trachea_box_iou)),
            tumor_box_iou_mean: mean(truths.iter().map(|t| t.tumor_box_iou)),
            trachea_score_mean: mean(truths.iter().map(|t| t.trachea_score)),
            tumor_score_mean: mean(truths.iter().map(|t| t.tumor_score)),
        }
    }
}

/// One tool check in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ToolCheckSummary {
    /// Cycle it ran in.
    pub cycle: u32,
    /// Seen minus believed tip (world, mm).
    pub offset_mm: [f64; 3],
    /// Its length (mm).
    pub offset_norm_mm: f64,
    /// One standard deviation per component (mm).
    pub sigma_mm: [f64; 3],
    /// Rotation of the tool as seen about the believed tip (rotation vector, world, mrad).
    pub rotation_mrad: [f64; 3],
    /// Tool points fitted (0: the tool was not found).
    pub points: usize,
    /// RMS distance of the points to the fitted tool (mm).
    pub fit_rms_mm: f64,
    /// Whether it became the tip correction.
    pub applied: bool,
}

/// The workflow's side of `summary.json`, the same for every backend.
#[derive(Debug, Clone, Serialize)]
pub struct WorkflowSummary {
    /// How the run ended.
    pub ended: Ended,
    /// True when every cut was made or the tumor came off.
    pub completed: bool,
    /// Cuts made.
    pub cuts: usize,
    /// Snapshots taken.
    pub images: u32,
    /// Supervisor interventions (drawn boxes and rejections).
    pub supervisor_interventions: u32,
    /// Cycles whose self-supervision RMSE was at or above the threshold.
    pub self_supervision_flags: usize,
    /// Perception flags raised to the supervisor, by name, over the completed cycles' last
    /// snapshots (see `carina_perception::perception_flags`).
    pub perception_flags: BTreeMap<&'static str, usize>,
    /// Self-supervision RMSE per cycle (mm; null in cycle 0).
    pub self_supervision_rmse_mm: Vec<Option<f64>>,
    /// Cycles whose snapshot flagged the previous cut as executed off its plan.
    pub executed_cut_flags: usize,
    /// Per cycle, the previous cut re-imaged against its planned kerf surface: RMSE (mm; null
    /// in cycle 0 and where too little of the kerf was seen).
    pub executed_cut_rmse_mm: Vec<Option<f64>>,
    /// Surface-fit RMSE per cycle (mm).
    pub surface_fit_rmse_mm: Vec<f64>,

    /// Cut positions along the airway planned in cycle 0 (mm, trachea frame).
    pub schedule_x_mm: Vec<f64>,
    /// Tumor length along the airway measured in cycle 0 (mm).
    pub tumor_length_mm: Option<f64>,
    /// Every tool check, in order.
    pub tool_checks: Vec<ToolCheckSummary>,
    /// The tip offset the last cuts were corrected by (world, mm; zero: none).
    pub tip_correction_mm: [f64; 3],
    /// Backend-clock time per stage over the run (s).
    pub stage_clock_s: BTreeMap<Stage, f64>,
    /// Wall-clock time per stage over the run (s).
    pub stage_wall_s: BTreeMap<Stage, f64>,
}

impl WorkflowSummary {
    /// Summarizes a report.
    pub fn of(r: &Report) -> Self {
        let all = || r.cycles.iter().chain(r.unfinished.iter());
        let mut stage_clock_s = BTreeMap::new();
        let mut stage_wall_s = BTreeMap::new();
        for c in all() {
            for (s, v) in &c.stage_clock_s {
                *stage_clock_s.entry(*s).or_insert(0.0) += v;
            }
            for (s, v) in &c.stage_wall_s {
                *stage_wall_s.entry(*s).or_insert(0.0) += v;
            }
        }
        Self {
            ended: r.ended.clone(),
            completed: r.ended.is_complete(),
            cuts: r.cycles.len(),
            images: r.images(),
            supervisor_interventions: r.interventions(),
            perception_flags: r.cycles.iter().flat_map(|c| &c.perception_flags).fold(
                BTreeMap::new(),
                |mut m, f| {
                    *m.entry(f.name()).or_insert(0) += 1;
                    m
                },
            ),
            self_supervision_flags: r
                .cycles
                .iter()
                .filter(|c| c.self_supervision_flagged)
                .count(),
            self_supervision_rmse_mm: r
                .cycles
                .iter()
                .map(|c| c.self_supervision_rmse_m.map(|v| v * 1e3))
                .collect(),
            executed_cut_flags: all().filter(|c| c.executed_cut_flagged).count(),
            executed_cut_rmse_mm: all()
                .map(|c| c.executed_cut.map(|e| e.rmse_m * 1e3))
                .collect(),
            surface_fit_rmse_mm: r
                .cycles
                .iter()
                .map(|c| c.surface_fit_rmse_m * 1e3)
                .collect(),

            schedule_x_mm: r.schedule_x_m.iter().map(|x| x * 1e3).collect(),
            tumor_length_mm: r.tumor_length_m.map(|v| v * 1e3),
            tool_checks: all()
                .filter_map(|c| c.tool_check.map(|t| (c.cycle, t)))
                .map(|(cycle, t)| ToolCheckSummary {
                    cycle,
                    offset_mm: t.offset_world_m.map(|v| v * 1e3),
                    offset_norm_mm: t.offset_norm_m() * 1e3,
                    sigma_mm: t.sigma_world_m.map(|v| v * 1e3),
                    rotation_mrad: t.rotation_world_rad.map(|v| v * 1e3),
                    points: t.points,
                    fit_rms_mm: t.fit_rms_m * 1e3,
                    applied: t.applied,
                })
                .collect(),
            tip_correction_mm: r.tip_correction_world_m.map(|v| v * 1e3),
            stage_clock_s,
            stage_wall_s,
        }
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.digits$}"))
}

/// Writes `value` as pretty JSON (with a final newline).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| WorkflowError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(|e| io_error(path, &e))
}

fn io_error(path: &Path, e: &std::io::Error) -> WorkflowError {
    WorkflowError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `cycles.csv`: one row per completed cycle (and the unfinished one, marked); the
/// ground-truth columns come from `truths` (indexed by cycle; empty where there is none).
pub fn write_cycles_csv(path: &Path, report: &Report, truths: &[CycleTruth]) -> Result<()> {
    let mut text = String::new();
    cycles_csv(&mut text, report, truths).map_err(|e| WorkflowError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    std::fs::write(path, text).map_err(|e| io_error(path, &e))
}

fn cycles_csv(f: &mut String, report: &Report, truths: &[CycleTruth]) -> std::fmt::Result {
    use std::fmt::Write;
    writeln!(
        f,
        "cycle,completed,cut_x_mm,cut_length_mm,images,boxes_from_supervisor,rejections,trachea_points,tumor_points,surface_fit_rmse_mm,self_supervision_rmse_mm,self_supervision_flagged,energized_s,trachea_mask_iou,tumor_mask_iou,trachea_box_iou,tumor_box_iou,trachea_score,tumor_score,tumor_volume_removed_pct,planned_tumor_removal_pct,resectable_tumor_removed_pct,max_path_error_mm,path_below_goal_mm,path_above_goal_mm,tool_offset_x_mm,tool_offset_y_mm,tool_offset_z_mm,tool_offset_sigma_mm,tool_offset_error_mm,executed_cut_rmse_mm,executed_cut_median_mm,executed_cut_points,executed_cut_flagged,perception_flags"
    )?;
    let rows = report
        .cycles
        .iter()
        .map(|c| (c, true))
        .chain(report.unfinished.iter().map(|c| (c, false)));
    for (c, done) in rows {
        let c: &CycleRecord = c;
        let t = truths.get(c.cycle as usize).cloned().unwrap_or_default();
        let tool = c.tool_check.filter(|c| c.points > 0);
        writeln!(
            f,
            "{},{},{:.3},{:.3},{},{},{},{},{},{:.4},{},{},{:.3},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.cycle,
            done,
            c.cut_x_m * 1e3,
            c.cut_length_m * 1e3,
            c.images,
            c.boxes_from_supervisor,
            c.rejections,
            c.trachea_points,
            c.tumor_points,
            c.surface_fit_rmse_m * 1e3,
            opt(c.self_supervision_rmse_m.map(|v| v * 1e3), 4),
            c.self_supervision_flagged,
            c.energized_s,
            opt(t.trachea_mask_iou, 4),
            opt(t.tumor_mask_iou, 4),
            opt(t.trachea_box_iou, 4),
            opt(t.tumor_box_iou, 4),
            opt(t.trachea_score, 4),
            opt(t.tumor_score, 4),
            opt(t.tumor_volume_removed_pct, 2),
            opt(t.planned_tumor_removal_pct, 2),
            opt(t.resectable_tumor_removed_pct, 2),
            opt(t.max_path_error_mm, 4),
            opt(t.path_below_goal_mm, 4),
            opt(t.path_above_goal_mm, 4),
            opt(tool.map(|c| c.offset_world_m[0] * 1e3), 4),
            opt(tool.map(|c| c.offset_world_m[1] * 1e3), 4),
            opt(tool.map(|c| c.offset_world_m[2] * 1e3), 4),
            opt(
                tool.map(|c| c.sigma_world_m.iter().map(|v| v * v).sum::<f64>().sqrt() * 1e3),
                4
            ),
            opt(t.tool_offset_error_mm, 4),
            opt(c.executed_cut.map(|e| e.rmse_m * 1e3), 4),
            opt(c.executed_cut.map(|e| e.median_m * 1e3), 4),
            c.executed_cut.map_or(0, |e| e.points),
            c.executed_cut_flagged,
            c.perception_flags
                .iter()
                .map(|f| f.name())
                .collect::<Vec<_>>()
                .join(";"),
        )?;
    }
    Ok(())
}
