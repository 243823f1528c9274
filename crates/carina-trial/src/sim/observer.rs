//! The ground-truth observer: as the workflow runs on the simulated cell, it scores each cycle
//! against the truth the workflow never sees (labels, the true trachea surface, the tip track,
//! the voxel tissue).

use super::truth::{LabeledCamera, heights_above_goal_m};
use carina_core::{DetectionClass, LabeledBox};
use carina_perception::{Segmentation, box_iou, mask_iou};
use carina_planner::{KerfFloor, PlannedPath};
use carina_sim::SimBackend;
use carina_surface::FittedSurface;
use carina_tissue::CutGoal;
use carina_workflow::{CycleRecord, CycleTruth, Observer, Stage};
use nalgebra::Point3;

/// Cell of the planned kerf floor's height map (m): half the 0.25 mm voxel of the shipped
/// scenes, finer than the voxels it is compared with.
const FLOOR_CELL_M: f64 = 1.25e-4;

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
    /// The path being executed, in the world frame.
    path_in_world: Vec<Point3<f64>>,
    /// The kerf radius the plan assumed (m).
    kerf_radius_m: f64,
    /// The path of the cycle under way, and those of the cycles done.
    pending: Option<PlannedPath>,
    executed: Vec<PlannedPath>,
    /// One entry per cycle seen.
    pub truths: Vec<CycleTruth>,
    /// Print nothing (the removal so far is printed after each cycle otherwise).
    pub quiet: bool,
}

impl<'a> TruthObserver<'a> {
    /// Scores runs on `backend`, whose labelled captures come from `camera`; `goal` is the cut
    /// goal (true surface + offset), `world_from_trachea` the frame the plan is in and
    /// `kerf_radius_m` the kerf the plan assumed.
    pub fn new(
        backend: &'a SimBackend,
        camera: &'a LabeledCamera,
        goal: CutGoal,
        world_from_trachea: carina_core::Pose,
        kerf_radius_m: f64,
    ) -> Self {
        Self {
            backend,
            camera,
            goal,
            world_from_trachea,
            path_in_world: Vec::new(),
            kerf_radius_m,
            pending: None,
            executed: Vec::new(),
            truths: Vec::new(),
            quiet: false,
        }
    }

    fn truth(&mut self, cycle: u32) -> &mut CycleTruth {
        let i = cycle as usize;
        if self.truths.len() <= i {
            self.truths.resize(i + 1, CycleTruth::default());
        }
        &mut self.truths[i]
    }

    /// The ground-truth tumor above the planned kerf floor of every cut done (% of the tumor):
    /// what the plans, executed exactly, remove. `None` before the first cut.
    pub fn planned_removal_pct(&self) -> Option<f64> {
        if self.executed.is_empty() {
            return None;
        }
        let floor = KerfFloor::of_paths(&self.executed, self.kerf_radius_m, FLOOR_CELL_M);
        Some(
            self.backend
                .with_cell(|c| c.tissue().tumor_above_pct(&|x, y| floor.z_at(x, y))),
        )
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
        self.pending = Some(path.clone());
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
        let goal = self.goal;
        self.executed.extend(self.pending.take());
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
