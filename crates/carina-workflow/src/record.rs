//! What the procedure records: one row per cycle and the run's report.

use crate::state::{Ended, Stage};
use carina_core::{LabeledBox, PerceptionFlag};
use serde::Serialize;
use std::collections::BTreeMap;

/// Everything one resection cycle observed and decided.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CycleRecord {
    /// Cycle (0-based).
    pub cycle: u32,
    /// Snapshots taken in this cycle (1 unless the supervisor asked to re-image).
    pub images: u32,
    /// The detector's boxes of the last snapshot.
    pub detections: Vec<LabeledBox>,
    /// What the checks of the last snapshot's detections raised to the supervisor.
    pub perception_flags: Vec<PerceptionFlag>,
    /// The boxes segmentation used (the detector's or the supervisor's).
    pub boxes_used: Vec<LabeledBox>,
    /// The supervisor replaced the detector's boxes.
    pub boxes_from_supervisor: bool,
    /// Segmentation and cut rejections by the supervisor in this cycle.
    pub rejections: u32,
    /// Points in the trachea cloud (trachea minus tumor).
    pub trachea_points: usize,
    /// Points in the tumor cloud.
    pub tumor_points: usize,
    /// RMSE of the surface fit to the trachea cloud (m).
    pub surface_fit_rmse_m: f64,
    /// Position of the cycle's first pass along the airway (trachea frame, m).
    pub cut_x_m: f64,
    /// Passes the cycle's cut made across the airway.
    pub passes: usize,
    /// Length of the cut path, all passes and the steps between them (m).
    pub cut_length_m: f64,
    /// RMSE between this cycle's first pass as predicted last cycle and the same pass
    /// planned on this cycle's snapshot (m); none in cycle 0.
    pub self_supervision_rmse_m: Option<f64>,
    /// The RMSE was at or above the supervisor's threshold.
    pub self_supervision_flagged: bool,
    /// The previous cycle's cut as re-imaged on this cycle's snapshot, against the kerf
    /// surface it was planned to leave ([`carina_planner::ExecutedCut`]); none in cycle 0 and
    /// where too little of the kerf was seen.
    pub executed_cut: Option<carina_planner::KerfCheck>,
    /// The executed-cut RMSE was at or above the supervisor's threshold (the tool is checked
    /// again before this cycle's cut).
    pub executed_cut_flagged: bool,

    /// Time the cautery was on (s, backend clock).
    pub energized_s: f64,
    /// The tool check of this cycle, when one ran.
    pub tool_check: Option<ToolCheckRecord>,
    /// Backend-clock time spent in each stage (s); deterministic in simulation.
    pub stage_clock_s: BTreeMap<Stage, f64>,
    /// Wall-clock time spent in each stage (s); varies with the machine.
    pub stage_wall_s: BTreeMap<Stage, f64>,
}

impl CycleRecord {
    /// Supervisor interventions in this cycle: drawn boxes and rejections.
    pub fn interventions(&self) -> u32 {
        self.rejections + u32::from(self.boxes_from_supervisor)
    }
}

/// What one tool check measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ToolCheckRecord {
    /// Where the tip was held (trachea frame, as commanded before any correction, m).
    pub hover_tip_in_trachea_m: [f64; 3],
    /// Seen minus believed tip position (world, m): what the correction so far left.
    pub offset_world_m: [f64; 3],
    /// One standard deviation of each component (m).
    pub sigma_world_m: [f64; 3],
    /// Rotation of the tool as seen about the believed tip (rotation vector, world, rad).
    pub rotation_world_rad: [f64; 3],
    /// Tool points fitted.
    pub points: usize,
    /// RMS distance of the points to the fitted tool (m).
    pub fit_rms_m: f64,
    /// The offset was added to the tip correction.
    pub applied: bool,
}

impl ToolCheckRecord {
    /// Length of the measured offset (m).
    pub fn offset_norm_m(&self) -> f64 {
        self.offset_world_m
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    }
}

/// The whole run.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Completed cycles (a cut was made).
    pub cycles: Vec<CycleRecord>,
    /// The cycle that did not finish, if the run stopped inside one.
    pub unfinished: Option<CycleRecord>,
    /// How the run ended.
    pub ended: Ended,
    /// Positions along the airway of every pass cut, in order (trachea frame, m).
    pub schedule_x_m: Vec<f64>,
    /// Tumor length along the airway measured in cycle 0 (m).
    pub tumor_length_m: Option<f64>,
    /// The tip offset the last cuts were commanded short by (the last applied tool check;
    /// world, m).
    pub tip_correction_world_m: [f64; 3],
}

impl Report {
    /// Supervisor interventions over the run (drawn boxes and rejections).
    pub fn interventions(&self) -> u32 {
        self.cycles
            .iter()
            .chain(self.unfinished.iter())
            .map(CycleRecord::interventions)
            .sum()
    }

    /// Snapshots taken over the run.
    pub fn images(&self) -> u32 {
        self.cycles
            .iter()
            .chain(self.unfinished.iter())
            .map(|c| c.images)
            .sum()
    }
}
