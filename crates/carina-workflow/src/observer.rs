//! Hooks through which a caller sees the procedure as it runs (logging, ground-truth checks in
//! simulation, writing captures). They observe; they cannot change what the workflow decides.

use crate::record::CycleRecord;
use crate::state::Stage;
use carina_core::{LabeledBox, RgbdFrame};
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_surface::FittedSurface;

/// Called as the procedure runs; every method defaults to doing nothing.
pub trait Observer {
    /// A stage begins.
    fn stage(&mut self, _cycle: u32, _stage: Stage) {}
    /// A snapshot was taken (`image` counts the snapshots of this cycle from 0).
    fn captured(&mut self, _cycle: u32, _image: u32, _frame: &RgbdFrame) {}
    /// Segmentation finished with these boxes.
    fn segmented(&mut self, _cycle: u32, _boxes: &[LabeledBox], _segmentation: &Segmentation) {}
    /// The surface was fitted and the cut (and the next one's prediction) planned.
    fn planned(
        &mut self,
        _cycle: u32,
        _surface: &FittedSurface,
        _path: &PlannedPath,
        _predicted_next: Option<&PlannedPath>,
    ) {
    }
    /// A cycle ended with its cut made.
    fn cycle_done(&mut self, _record: &CycleRecord) {}
}

/// Observes nothing.
#[derive(Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// Prints one progress line per stage on standard error.
#[derive(Debug, Default)]
pub struct Progress {
    /// Cuts planned (for the `i/n` counter).
    pub cuts: u32,
}

impl Observer for Progress {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        eprintln!("  cycle {}/{}: {}", cycle + 1, self.cuts, stage.name());
    }
    fn cycle_done(&mut self, r: &CycleRecord) {
        eprintln!(
            "  cycle {}/{} done: cut at x = {:+.1} mm, {:.1} mm long, surface-fit RMSE {:.2} mm, self-supervision RMSE {}, energized {:.1} s",
            r.cycle + 1,
            self.cuts,
            r.cut_x_m * 1e3,
            r.cut_length_m * 1e3,
            r.surface_fit_rmse_m * 1e3,
            r.self_supervision_rmse_m
                .map_or("n/a".into(), |v| format!("{:.2} mm", v * 1e3)),
            r.energized_s
        );
    }
}
