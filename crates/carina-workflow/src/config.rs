//! The procedure's parameters, as the workflow believes them.

use crate::{Result, WorkflowError};
use carina_core::KerfModel;
use carina_core::scene::{CauteryConfig, PlannerConfig, SupervisorConfig};
use std::time::Duration;

/// Gap kept between the first pass's kerf and the gripper's jaws (m): the kerf radius is a
/// model and the jaws' placement is known to the half millimetre.
pub const JAW_SAFETY_M: f64 = 0.0005;

/// Everything the procedure needs besides the devices and the cell model.
#[derive(Debug, Clone)]
pub struct ProcedureConfig {
    /// Cut paths, offset, pitch, surface model.
    pub planner: PlannerConfig,
    /// Detection-score and self-supervision thresholds.
    pub supervisor: SupervisorConfig,
    /// Cautery power during a cut (W).
    pub power_w: f64,
    /// Tool speed along the cut (m/s).
    pub speed_m_per_s: f64,
    /// The cautery's kerf parameters (electrode, active length, tissue response): with the
    /// power and speed they give the kerf radius the planner keeps clear of the wall.
    pub cautery: CauteryConfig,
    /// How far the gripper tensions the tumor after each cut (m).
    pub tension_per_cut_m: f64,
    /// How many times one cycle may re-image after a rejection before the procedure stops.
    pub max_reimages: u32,
    /// Extra distance the first cut keeps from the perceived gripper-side (+x) end of the tumor,
    /// on top of the planner's jaw clearance: the segmented tumor bleeds past its true edge
    /// (2 mm measured on model_1's first snapshot), and the jaws sit at the true edge (m).
    pub gripper_margin_m: f64,
    /// Where the gripper's jaws hold the tumor along the airway (trachea-frame x of the grip
    /// point, m), when the cell knows it: the first cut then also stays the planner's jaw
    /// clearance inside `grip − 1 mm`, whatever perception says (a tumor lobe may reach past
    /// the jaws, so its perceived end is no guide to where they are).
    pub grip_x_m: Option<f64>,
    /// How far the jaws reach along the airway either side of the grip point (m; the
    /// gripper's 6 mm jaws): with `grip_x_m` known, the first pass's kerf stops
    /// [`JAW_SAFETY_M`] short of the jaws' −x face.
    pub jaw_half_length_m: f64,
    /// Extra time a motion may take past its planned duration before it is a fault.
    pub motion_margin: Duration,
}

impl ProcedureConfig {
    /// The procedure of a cell's configuration sections — a scene's or a `cell.toml`'s, which
    /// share these three types — the one constructor both trial backends use: the planner and
    /// supervisor settings as given, the cut power and speed from the cautery, the tension per
    /// cut from the planner. Everything else (re-image budget, gripper margin, motion margin)
    /// is the default of [`ProcedureConfig::new`], and `grip_x_m` is left for the cell to set.
    pub fn from_sections(
        planner: &PlannerConfig,
        supervisor: &SupervisorConfig,
        cautery: &CauteryConfig,
    ) -> Self {
        Self {
            power_w: cautery.power_w,
            speed_m_per_s: cautery.speed_m_per_s,
            cautery: *cautery,
            tension_per_cut_m: planner.tension_per_cut_m,
            ..Self::new(planner.clone(), *supervisor)
        }
    }

    /// Paper defaults (24 W, 2 mm/s) around the given planner and supervisor settings; the
    /// tension per cut is the planner's.
    pub fn new(planner: PlannerConfig, supervisor: SupervisorConfig) -> Self {
        Self {
            tension_per_cut_m: planner.tension_per_cut_m,
            planner,
            supervisor,
            power_w: 24.0,
            speed_m_per_s: 0.002,
            cautery: CauteryConfig::default(),
            max_reimages: 2,
            gripper_margin_m: 0.002,
            grip_x_m: None,
            jaw_half_length_m: 0.003,
            motion_margin: Duration::from_secs(5),
        }
    }

    /// The kerf the planner keeps clear of the wall: the cautery's at the cut's power and
    /// speed.
    pub fn kerf(&self) -> KerfModel {
        KerfModel::new(self.power_w, self.speed_m_per_s, &self.cautery)
    }

    /// Checks the ranges the procedure relies on.
    pub fn validate(&self) -> Result<()> {
        let err = |field, message: &str| {
            Err(WorkflowError::Config {
                field,
                message: message.into(),
            })
        };
        if !(self.power_w.is_finite() && self.power_w > 0.0) {
            return err("power_w", "must be finite and > 0");
        }
        if !(self.speed_m_per_s.is_finite() && self.speed_m_per_s > 0.0) {
            return err("speed_m_per_s", "must be finite and > 0");
        }
        if !(self.tension_per_cut_m.is_finite() && self.tension_per_cut_m >= 0.0) {
            return err("tension_per_cut_m", "must be finite and ≥ 0");
        }
        if !(self.jaw_half_length_m.is_finite() && self.jaw_half_length_m >= 0.0) {
            return err("jaw_half_length_m", "must be finite and ≥ 0");
        }
        if !(self.gripper_margin_m.is_finite() && self.gripper_margin_m >= 0.0) {
            return err("gripper_margin_m", "must be finite and ≥ 0");
        }
        if self.planner.cuts == 0 {
            return err("planner.cuts", "must be ≥ 1");
        }
        if !(0.0..=1.0).contains(&self.supervisor.detection_score_threshold) {
            return err("supervisor.detection_score_threshold", "must be in [0, 1]");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_sections_takes_power_and_speed_from_the_cautery_and_tension_from_the_planner() {
        let planner = PlannerConfig {
            tension_per_cut_m: 0.004,
            ..PlannerConfig::default()
        };
        let cautery = CauteryConfig {
            power_w: 30.0,
            speed_m_per_s: 0.0015,
            ..CauteryConfig::default()
        };
        let c = ProcedureConfig::from_sections(&planner, &SupervisorConfig::default(), &cautery);
        assert_eq!(c.power_w, 30.0);
        assert_eq!(c.speed_m_per_s, 0.0015);
        assert_eq!(c.tension_per_cut_m, 0.004);
        assert_eq!(c.planner, planner);
        assert_eq!(c.grip_x_m, None);
        c.validate().unwrap();
        // The defaults of the sections are the paper's, as `new` has them.
        let d = ProcedureConfig::from_sections(
            &PlannerConfig::default(),
            &SupervisorConfig::default(),
            &CauteryConfig::default(),
        );
        let n = ProcedureConfig::new(PlannerConfig::default(), SupervisorConfig::default());
        assert_eq!(
            (d.power_w, d.speed_m_per_s, d.tension_per_cut_m),
            (n.power_w, n.speed_m_per_s, n.tension_per_cut_m)
        );
    }
}
