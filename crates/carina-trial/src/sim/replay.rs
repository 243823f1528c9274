//! The planned removal: the plan executed exactly on the true tissue.
//!
//! A copy of the pre-procedure tissue model is cut along each cycle's planned tip path at the
//! planned power, speed and tool orientation, with no execution, calibration or perception
//! error and no retraction; the tumor it removes (in the kerfs, or freed from every anchor by
//! the bond and tear rules of `carina-tissue`) is counted as the run's removal is
//! ([`TissueModel::tumor_removed_pct`]). What the plan must leave behind — the tumor within the
//! clearance, a stem bonded under the jaws — is then left behind by both figures, and their
//! difference is what the execution changed.

use carina_core::scene::CauteryConfig;
use carina_planner::{PlannedPath, trachea_from_tool_rotation};
use carina_tissue::TissueModel;
use nalgebra::Vector3;

/// The copy of the tissue the planned cuts are swept through.
pub struct PlanReplay {
    tissue: TissueModel,
    cautery: CauteryConfig,
    power_w: f64,
    speed_m_per_s: f64,
    /// From the tip toward the handle, in the trachea frame.
    electrode_axis: Vector3<f64>,
    paths: usize,
}

impl PlanReplay {
    /// A replay on `pristine` (the tissue before any cut) of cuts at `power_w` and
    /// `speed_m_per_s` with the tool pitched by `pitch_rad`.
    pub fn new(
        pristine: TissueModel,
        cautery: CauteryConfig,
        power_w: f64,
        speed_m_per_s: f64,
        pitch_rad: f64,
    ) -> Self {
        Self {
            tissue: pristine,
            cautery,
            power_w,
            speed_m_per_s,
            electrode_axis: trachea_from_tool_rotation(pitch_rad) * -Vector3::z(),
            paths: 0,
        }
    }

    /// Sweeps one planned path (its tips in the trachea frame, in order).
    pub fn cut(&mut self, path: &PlannedPath) -> carina_tissue::Result<()> {
        self.tissue.begin_cut();
        for w in path.points_in_trachea.windows(2) {
            self.tissue.ablate_segment(
                w[0],
                w[1],
                self.electrode_axis,
                self.power_w,
                self.speed_m_per_s,
                &self.cautery,
            )?;
        }
        self.tissue.flush_ablation();
        self.paths += 1;
        Ok(())
    }

    /// The tumor removed by the paths swept so far (% of the tumor); `None` before the first.
    pub fn removed_pct(&self) -> Option<f64> {
        (self.paths > 0).then(|| self.tissue.tumor_removed_pct())
    }
}
