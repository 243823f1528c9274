//! The recorder as the workflow's observer.

use crate::paths;
use crate::recorder::Recorder;
use carina_core::{LabeledBox, RgbdFrame};
use carina_hal::Clock;
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_surface::FittedSurface;
use carina_workflow::{CycleRecord, Observer, Stage, ToolCheckRecord};

impl Recorder {
    /// Keeps the first error of a hook (hooks cannot return one); [`Recorder::finish`] reports it.
    fn keep(&self, r: crate::Result<()>) {
        if let Err(e) = r {
            self.with(|st, _| st.keep(e));
        }
    }

    /// Logs a finished cycle's scalars (`metrics/…`, millimetres and seconds as named) and a
    /// summary line in the event log.
    pub fn log_cycle_record(&self, r: &CycleRecord) {
        self.set_cycle(r.cycle);
        let mm = |m: f64| m * 1e3;
        let mut scalars = vec![
            ("surface_fit_rmse_mm", mm(r.surface_fit_rmse_m)),
            ("energized_s", r.energized_s),
            ("cut_x_mm", mm(r.cut_x_m)),
            ("cut_length_mm", mm(r.cut_length_m)),
            ("trachea_points", r.trachea_points as f64),
            ("tumor_points", r.tumor_points as f64),
            ("images", f64::from(r.images)),
            ("interventions", f64::from(r.interventions())),
        ];
        if let Some(s) = r.self_supervision_rmse_m {
            scalars.push(("self_supervision_rmse_mm", mm(s)));
        }
        if let Some(e) = r.executed_cut {
            scalars.push(("executed_cut_rmse_mm", mm(e.rmse_m)));
        }
        for (name, v) in scalars {
            self.log_metric(name, v);
        }
        let ss = r
            .self_supervision_rmse_m
            .map_or("n/a".to_owned(), |v| format!("{:.2} mm", v * 1e3));
        let executed = r.executed_cut.map_or("n/a".to_owned(), |e| {
            format!(
                "{:.2} mm RMS, {:+.2} mm median{}",
                e.rmse_m * 1e3,
                e.median_m * 1e3,
                if r.executed_cut_flagged {
                    " (flagged)"
                } else {
                    ""
                }
            )
        });
        let text = format!(
            "cycle {} done: cut at x = {:+.1} mm, {:.1} mm long, fit RMSE {:.2} mm, self-supervision RMSE {ss}{}, last cut re-imaged vs planned {executed}, energized {:.1} s, {} interventions",
            r.cycle + 1,
            r.cut_x_m * 1e3,
            r.cut_length_m * 1e3,
            r.surface_fit_rmse_m * 1e3,
            if r.self_supervision_flagged {
                " (flagged)"
            } else {
                ""
            },
            r.energized_s,
            r.interventions()
        );
        self.log_event(&text);
    }
}

impl Observer for Recorder {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.set_cycle(cycle);
        self.log_text(
            paths::LOG_STAGES,
            "INFO",
            &format!("cycle {}: {}", cycle + 1, stage.name()),
        );
    }

    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        self.set_cycle(cycle);
        let r = self.log_capture(frame);
        self.keep(r);
        if image > 0 {
            self.log_event(&format!(
                "cycle {}: re-imaged (snapshot {})",
                cycle + 1,
                image + 1
            ));
        }
    }

    fn segmented(&mut self, cycle: u32, boxes: &[LabeledBox], segmentation: &Segmentation) {
        self.set_cycle(cycle);
        self.log_boxes(boxes);
        let r = self.log_segmentation(segmentation);
        self.keep(r);
    }

    fn planned(
        &mut self,
        cycle: u32,
        surface: &FittedSurface,
        path: &PlannedPath,
        predicted_next: Option<&PlannedPath>,
    ) {
        self.set_cycle(cycle);
        self.log_surface(surface);
        self.log_paths(path, predicted_next);
    }

    fn tool_checked(&mut self, cycle: u32, frame: &RgbdFrame, check: &ToolCheckRecord) {
        let r = self.log_tool_check(cycle, frame, check);
        self.keep(r);
    }

    fn cycle_done(&mut self, record: &CycleRecord) {
        self.log_cycle_record(record);
    }
}

/// The recorder as an observer whose events are stamped with a backend's clock: each hook sets
/// [`crate::SIM_TIME`] to `clock.now()` and then logs as the [`Recorder`]'s own hooks do. The
/// workflow's events carry no time, so this is how a run's recording follows the simulated
/// clock (or the cell's wall clock on hardware).
pub struct Clocked<'c> {
    recorder: Recorder,
    clock: &'c dyn Clock,
}

impl Recorder {
    /// An observer logging into this recording (a clone) at the times `clock` says.
    pub fn clocked<'c>(&self, clock: &'c dyn Clock) -> Clocked<'c> {
        Clocked {
            recorder: self.clone(),
            clock,
        }
    }
}

impl Clocked<'_> {
    fn tick(&mut self) -> &mut Recorder {
        self.recorder.set_sim_time_s(self.clock.now().as_secs_f64());
        &mut self.recorder
    }
}

impl Observer for Clocked<'_> {
    fn stage(&mut self, cycle: u32, stage: Stage) {
        self.tick().stage(cycle, stage);
    }

    fn captured(&mut self, cycle: u32, image: u32, frame: &RgbdFrame) {
        self.tick().captured(cycle, image, frame);
    }

    fn segmented(&mut self, cycle: u32, boxes: &[LabeledBox], segmentation: &Segmentation) {
        self.tick().segmented(cycle, boxes, segmentation);
    }

    fn planned(
        &mut self,
        cycle: u32,
        surface: &FittedSurface,
        path: &PlannedPath,
        predicted_next: Option<&PlannedPath>,
    ) {
        self.tick().planned(cycle, surface, path, predicted_next);
    }

    fn tool_checked(&mut self, cycle: u32, frame: &RgbdFrame, check: &ToolCheckRecord) {
        self.tick().tool_checked(cycle, frame, check);
    }

    fn cycle_done(&mut self, record: &CycleRecord) {
        self.tick().cycle_done(record);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::time::Duration;

    /// A clock that reads what the test sets.
    struct FakeClock(Mutex<Duration>);

    impl Clock for FakeClock {
        fn now(&self) -> Duration {
            *self.0.lock().unwrap()
        }
        fn sleep(&self, d: Duration) {
            *self.0.lock().unwrap() += d;
        }
    }

    #[test]
    fn clocked_hooks_log_at_the_clock_time() {
        let dir = tempfile::tempdir().unwrap();
        let r = Recorder::to_file(dir.path().join("c.rrd")).unwrap();
        let clock = FakeClock(Mutex::new(Duration::from_millis(2500)));
        let mut obs = r.clocked(&clock);
        obs.stage(1, Stage::Imaging);
        assert_eq!(r.sim_time_s(), 2.5);
        clock.sleep(Duration::from_secs(1));
        obs.stage(1, Stage::Segmentation);
        assert_eq!(r.sim_time_s(), 3.5);
        r.finish().unwrap();
        assert_eq!(r.rows().get(paths::LOG_STAGES), Some(&2));
    }
}
