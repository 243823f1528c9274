//! The ground-truth observer: as the workflow runs on the simulated cell, it scores each cycle
//! against the truth the workflow never sees (labels, the true trachea surface, the tip track,
//! the voxel tissue).

use super::replay::PlanReplay;
use super::truth::{LabeledCamera, heights_above_goal_m};
use carina_core::{DetectionClass, LabeledBox, RgbdFrame};
use carina_perception::{Segmentation, box_iou, mask_iou};
use carina_planner::PlannedPath;
use carina_sim::SimBackend;
use carina_surface::FittedSurface;
use carina_tissue::CutGoal;
use carina_workflow::{CycleRecord, CycleTruth, Observer, Stage, ToolCheckRecord};
use nalgebra::{Point3, Vector3};

/// Distance from `p` to the polyline `path` (m).
pub fn distance_to_polyline(p: &Point3<f64>, path: &[Point3<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-30)).clamp(0.0, 1.0);
            (p - (a + ab * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Ground-truth checks per cycle ([`CycleTruth`]).
pub struct TruthObserver<'a> {
    backend: &'a SimBackend,
    camera: &'a LabeledCamera,
    goal: CutGoal,
    world_from_trachea: carina_core::Pose,
    /// The path being executed where the plan means it on the true tissue, in the world frame.
    path_in_world: Vec<Point3<f64>>,
    /// The planned cuts, executed exactly on a copy of the true tissue.
    replay: PlanReplay,
    /// The path of the cycle under way.
    pending: Option<PlannedPath>,
    /// A replay that failed (the planned removal is then unknown).
    replay_error: Option<String>,
    /// One entry per cycle seen.
    pub truths: Vec<CycleTruth>,
    /// Print nothing (the removal so far is printed after each cycle otherwise).
    pub quiet: bool,
    /// The run's recording, where the scores against the truth go as scalars as they are
    /// made (the mask IoUs of each segmentation).
    pub recorder: Option<carina_viz::Recorder>,
    /// `trachea_true_from_trachea_seen`: where a point the camera places in the plan's frame
    /// truly is (the estimated calibration's error, known here, never to the workflow).
    true_from_seen: carina_core::Pose,
}

impl<'a> TruthObserver<'a> {
    /// Scores runs on `backend`, whose labelled captures come from `camera`; `goal` is the cut
    /// goal (true surface + offset), `world_from_trachea` the frame the plan is in and
    /// `replay` the copy of the tissue the planned cuts are replayed on.
    pub fn new(
        backend: &'a SimBackend,
        camera: &'a LabeledCamera,
        goal: CutGoal,
        world_from_trachea: carina_core::Pose,
        replay: PlanReplay,
    ) -> Self {
        Self {
            backend,
            camera,
            goal,
            world_from_trachea,
            path_in_world: Vec::new(),
            replay,
            pending: None,
            replay_error: None,
            truths: Vec::new(),
            quiet: false,
            recorder: None,
            true_from_seen: {
                let w = backend.with_cell(|c| {
                    c.actual_world_from_camera() * c.estimated_world_from_camera().inverse()
                });
                world_from_trachea.inverse() * w * world_from_trachea
            },
        }
    }

    fn truth(&mut self, cycle: u32) -> &mut CycleTruth {
        let i = cycle as usize;
        if self.truths.len() <= i {
            self.truths.resize(i + 1, CycleTruth::default());
        }
        &mut self.truths[i]
    }

    /// The tumor the plans of every cycle done remove when executed exactly on the true
    /// tissue (% of the tumor, [`PlanReplay`]). `None` before the first cut, or when a replay
    /// failed ([`TruthObserver::replay_error`]).
    pub fn planned_removal_pct(&self) -> Option<f64> {
        self.replay_error
            .is_none()
            .then(|| self.replay.removed_pct())
            .flatten()
    }

    /// Why the planned removal is unknown, if a replay failed.
    pub fn replay_error(&self) -> Option<&str> {
        self.replay_error.as_deref()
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

impl Observer for TruthObserver<'_> {
    fn stage(&mut self, cycle: u32, stage: Stage) {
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

    fn detected(&mut self, cycle: u32, detections: &[LabeledBox]) {
        let Some(truth) = self.camera.latest() else {
            return;
        };
        // The detector's own boxes, before the supervisor sees them: a class in view that it
        // missed scores 0; one not in view is not scored.
        let score = |class: DetectionClass| {
            let det = box_of(detections, class);
            let iou = truth
                .bbox(class)
                .map(|t| det.map_or(0.0, |d| box_iou(&t, &d.bbox)));
            (iou, det.map(|d| d.score))
        };
        let (tr_iou, tr_score) = score(DetectionClass::Trachea);
        let (tu_iou, tu_score) = score(DetectionClass::Tumor);
        let r = self.truth(cycle);
        r.trachea_box_iou = tr_iou;
        r.tumor_box_iou = tu_iou;
        r.trachea_score = tr_score;
        r.tumor_score = tu_score;
    }

    fn segmented(&mut self, cycle: u32, _boxes: &[LabeledBox], seg: &Segmentation) {
        let Some(truth) = self.camera.latest() else {
            return;
        };
        let t_tr = truth.mask(DetectionClass::Trachea);
        let t_tu = truth.mask(DetectionClass::Tumor);
        let r = self.truth(cycle);
        r.trachea_mask_iou = mask_iou(&seg.trachea_mask, &t_tr);
        r.tumor_mask_iou = mask_iou(&seg.tumor_mask, &t_tu);
        let (tr, tu) = (r.trachea_mask_iou, r.tumor_mask_iou);
        if let Some(rec) = &self.recorder {
            // At the time the recording's own hook, earlier in the list, set.
            for (name, v) in [("trachea_mask_iou", tr), ("tumor_mask_iou", tu)] {
                if let Some(v) = v {
                    rec.log_metric(name, v);
                }
            }
        }
    }

    fn planned(
        &mut self,
        cycle: u32,
        _surface: &FittedSurface,
        path: &PlannedPath,
        _next: Option<&PlannedPath>,
    ) {
        self.pending = Some(path.clone());
        self.path_in_world = path
            .points_in_trachea
            .iter()
            .map(|p| self.world_from_trachea * (self.true_from_seen * p))
            .collect();
        // The planned path, on the true tissue, against the true surface + offset.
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

    fn tool_checked(&mut self, cycle: u32, _frame: &RgbdFrame, check: &ToolCheckRecord) {
        // Where the camera, through the estimated calibration, would place the true tip, less
        // where the tool as built puts it: the offset a perfect measurement returns.
        let truth = self.backend.with_cell(|c| {
            let tip = c.tip_world().translation.vector;
            let world_est_from_world =
                c.estimated_world_from_camera() * c.actual_world_from_camera().inverse();
            world_est_from_world * Point3::from(tip)
                - Point3::from(c.nominal_tip_world().translation.vector)
        });
        let t = self.truth(cycle);
        t.tool_offset_true_mm = Some((truth * 1e3).into());
        t.tool_offset_error_mm =
            (check.points > 0).then(|| (Vector3::from(check.offset_world_m) - truth).norm() * 1e3);
    }

    fn cycle_done(&mut self, record: &CycleRecord) {
        let goal = self.goal;
        // The replay cuts the plan where it means to cut on the true tissue.
        let true_from_seen = self.true_from_seen;
        if let Some(mut path) = self.pending.take()
            && self.replay_error.is_none()
            && let Err(e) = {
                for p in &mut path.points_in_trachea {
                    *p = true_from_seen * *p;
                }
                self.replay.cut(&path)
            }
        {
            self.replay_error = Some(format!("replaying cut {}: {e}", path.index));
        }
        let planned = self.planned_removal_pct();
        let s = self.backend.with_cell(|c| c.tissue().summary(&goal));
        let removed = s.tumor_volume_removed_pct;
        let t = self.truth(record.cycle);
        t.tumor_volume_removed_pct = Some(removed);
        t.planned_tumor_removal_pct = planned;
        t.resectable_tumor_removed_pct = Some(s.resectable_tumor_removed_pct);
        if !self.quiet {
            eprintln!("      tumor removed so far {removed:.1} % (ground truth)");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_distance() {
        let path = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert!((distance_to_polyline(&Point3::new(0.5, 0.2, 0.0), &path) - 0.2).abs() < 1e-12);
        assert!((distance_to_polyline(&Point3::new(1.3, 0.5, 0.0), &path) - 0.3).abs() < 1e-12);
        assert!((distance_to_polyline(&Point3::new(-1.0, 0.0, 0.0), &path) - 1.0).abs() < 1e-12);
    }
}
