//! Keeps the page current as the procedure runs.

use crate::image::overlay_png;
use crate::state::{CutDone, ProfilePoint, Shared};
use carina_core::{LabeledBox, RgbdFrame};
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_surface::FittedSurface;
use carina_workflow::{CycleRecord, Observer, Stage, ToolCheckRecord};
use std::sync::Arc;

/// The console as one of the run's observers.
pub struct ConsoleObserver {
    shared: Arc<Shared>,
}

impl ConsoleObserver {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

impl Observer for ConsoleObserver {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.shared.update(|s| {
            s.stage = Some(stage);
            s.cycle = cycle;
        });
    }

    fn captured(&mut self, _cycle: u32, _image: u32, frame: &RgbdFrame) {
        self.shared.show_capture(frame, &[]);
    }

    fn segmented(&mut self, _cycle: u32, boxes: &[LabeledBox], seg: &Segmentation) {
        let overlay = overlay_png(&seg.trachea_mask, &seg.tumor_mask);
        self.shared.update(|s| {
            s.images.seq += 1;
            s.images.overlay_png = overlay;
            s.boxes = boxes.to_vec();
        });
    }

    fn planned(
        &mut self,
        _cycle: u32,
        surface: &FittedSurface,
        path: &PlannedPath,
        _predicted_next: Option<&PlannedPath>,
    ) {
        let profile = path
            .points_in_trachea
            .iter()
            .map(|p| ProfilePoint {
                y_mm: p.y * 1e3,
                path_z_mm: p.z * 1e3,
                surface_z_mm: surface.eval(p.x, p.y) * 1e3,
            })
            .collect();
        self.shared.update(|s| s.profile = profile);
    }

    /// The tool check's capture is not shown in place of the one the cut is planned on (its
    /// masks and path belong to that one); its offset is shown in the tool-check review.
    fn tool_checked(&mut self, _cycle: u32, _frame: &RgbdFrame, _check: &ToolCheckRecord) {}

    fn cycle_done(&mut self, r: &CycleRecord) {
        let cut = CutDone {
            cycle: r.cycle,
            x_mm: r.cut_x_m * 1e3,
            length_mm: r.cut_length_m * 1e3,
            self_supervision_rmse_mm: r.self_supervision_rmse_m.map(|v| v * 1e3),
            images: r.images,
            boxes_from_supervisor: r.boxes_from_supervisor,
        };
        self.shared.update(|s| s.cuts.push(cut));
    }
}
