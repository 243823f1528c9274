//! Hooks through which a caller sees the procedure as it runs (logging, ground-truth checks in
//! simulation, writing captures). They observe; they cannot change what the workflow decides.

use crate::record::{CycleRecord, ToolCheckRecord};
use crate::state::Stage;
use carina_core::io::capture::{CapturePaths, write_capture};
use carina_core::{LabeledBox, RgbdFrame};
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_surface::FittedSurface;
use std::path::PathBuf;

/// Called as the procedure runs; every method defaults to doing nothing.
pub trait Observer {
    /// A stage begins.
    fn stage(&mut self, _cycle: u32, _stage: Stage) {}
    /// A snapshot was taken (`image` counts the snapshots of this cycle from 0).
    fn captured(&mut self, _cycle: u32, _image: u32, _frame: &RgbdFrame) {}
    /// The detector returned `detections` (at most one box per class, its own boxes and
    /// scores) for the snapshot just captured, before the supervisor reviews them.
    fn detected(&mut self, _cycle: u32, _detections: &[LabeledBox]) {}
    /// Segmentation finished with these boxes (the supervisor's where it replaced the
    /// detector's).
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
    /// A tool check measured the tip in `frame`, with the electrode still held where it
    /// was seen.
    fn tool_checked(&mut self, _cycle: u32, _frame: &RgbdFrame, _check: &ToolCheckRecord) {}
    /// A cycle ended with its cut made.
    fn cycle_done(&mut self, _record: &CycleRecord) {}
}

/// Observes nothing.
#[derive(Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// Several observers seen as one: every event goes to each of them, in list order. A run
/// composes what it needs (progress, capture writer, ground-truth checks, a recorder, a web
/// console) by listing them, with no forwarding code of its own.
#[derive(Default)]
pub struct Observers<'o>(pub Vec<&'o mut dyn Observer>);

impl<'o> Observers<'o> {
    /// An empty list.
    pub fn new() -> Self {
        Self(Vec::new())
    }

    /// Appends `observer`.
    pub fn with(mut self, observer: &'o mut dyn Observer) -> Self {
        self.0.push(observer);
        self
    }
}

impl Observer for Observers<'_> {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.0.iter_mut().for_each(|o| o.stage(cycle, stage));
    }
    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        self.0
            .iter_mut()
            .for_each(|o| o.captured(cycle, image, frame));
    }
    fn detected(&mut self, cycle: u32, detections: &[LabeledBox]) {
        self.0
            .iter_mut()
            .for_each(|o| o.detected(cycle, detections));
    }
    fn segmented(&mut self, cycle: u32, boxes: &[LabeledBox], segmentation: &Segmentation) {
        self.0
            .iter_mut()
            .for_each(|o| o.segmented(cycle, boxes, segmentation));
    }
    fn planned(
        &mut self,
        cycle: u32,
        surface: &FittedSurface,
        path: &PlannedPath,
        predicted_next: Option<&PlannedPath>,
    ) {
        self.0
            .iter_mut()
            .for_each(|o| o.planned(cycle, surface, path, predicted_next));
    }
    fn tool_checked(&mut self, cycle: u32, frame: &RgbdFrame, check: &ToolCheckRecord) {
        self.0
            .iter_mut()
            .for_each(|o| o.tool_checked(cycle, frame, check));
    }
    fn cycle_done(&mut self, record: &CycleRecord) {
        self.0.iter_mut().for_each(|o| o.cycle_done(record));
    }
}

/// Keeps what a run has done so far — the completed cycles and the stage now running — so that
/// a caller can still write an honest record if the procedure never returns its report (a
/// panic inside a stage): see [`RecordKeeper::report_after_panic`].
#[derive(Debug, Default)]
pub struct RecordKeeper {
    /// The completed cycles, in order.
    pub cycles: Vec<CycleRecord>,
    /// The cycle and stage last entered.
    pub current: Option<(u32, Stage)>,
}

impl RecordKeeper {
    /// The report of a run that panicked with `message`: the completed cycles, ended
    /// [`crate::Ended::Faulted`] in the stage last entered.
    pub fn report_after_panic(&self, message: &str) -> crate::Report {
        let (cycle, stage) = self.current.unwrap_or((0, Stage::Imaging));
        crate::Report {
            cycles: self.cycles.clone(),
            unfinished: None,
            ended: crate::Ended::Faulted {
                cycle,
                stage,
                error: format!("internal error (panic): {message}"),
            },
            schedule_x_m: Vec::new(),
            tumor_length_m: None,
            tip_correction_world_m: [0.0; 3],
        }
    }
}

impl Observer for RecordKeeper {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.current = Some((cycle, stage));
    }
    fn cycle_done(&mut self, record: &CycleRecord) {
        self.cycles.push(record.clone());
    }
}

/// The text of a caught panic's payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with no message".into())
}

/// Keeps every snapshot the workflow took as `cycle_<c>_<i>.*` in a folder (colour and depth
/// PNG, organized PCD + PLY, intrinsics and pose JSON), so nothing a decision was based on is
/// lost. The first write error is kept in [`CaptureWriter::error`]; later captures are still
/// attempted.
#[derive(Debug)]
pub struct CaptureWriter {
    /// The folder.
    pub dir: PathBuf,
    /// Print one line per saved capture on standard error.
    pub verbose: bool,
    /// The first write error, if any.
    pub error: Option<String>,
}

impl CaptureWriter {
    /// Writes into `dir` (which must exist).
    pub fn new(dir: impl Into<PathBuf>, verbose: bool) -> Self {
        Self {
            dir: dir.into(),
            verbose,
            error: None,
        }
    }
}

impl Observer for CaptureWriter {
    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        let paths = CapturePaths::new(&self.dir, format!("cycle_{cycle}_{image}"));
        match write_capture(&paths, frame, None) {
            Ok(()) if self.verbose => {
                eprintln!("      capture saved: {}", paths.color_png().display());
            }
            Ok(()) => {}
            Err(e) => {
                self.error.get_or_insert(format!("writing a capture: {e}"));
            }
        }
    }
}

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
            "  cycle {}/{} done: cut at x = {:+.1} mm, {:.1} mm long, surface-fit RMSE {:.2} mm, self-supervision RMSE {}, last cut re-imaged vs planned {}, energized {:.1} s",
            r.cycle + 1,
            self.cuts,
            r.cut_x_m * 1e3,
            r.cut_length_m * 1e3,
            r.surface_fit_rmse_m * 1e3,
            r.self_supervision_rmse_m
                .map_or("n/a".into(), |v| format!("{:.2} mm", v * 1e3)),
            r.executed_cut.map_or("n/a".into(), |e| format!(
                "{:.2} mm RMS ({:+.2} mm median, {} points{})",
                e.rmse_m * 1e3,
                e.median_m * 1e3,
                e.points,
                if r.executed_cut_flagged {
                    ", FLAGGED"
                } else {
                    ""
                }
            )),
            r.energized_s
        );
    }
}
