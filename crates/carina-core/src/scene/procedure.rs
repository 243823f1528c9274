//! Scene tables for the cautery, the planner, the supervisor and injected errors.

use super::{at_most, finite, non_negative, positive};
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// The monopolar electrocautery and its tissue-ablation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CauteryConfig {
    /// Generator power while cutting (W).
    pub power_w: f64,
    /// Tool speed along a cut (m/s).
    pub speed_m_per_s: f64,
    /// Electrode (blade/needle) radius (m).
    pub electrode_radius_m: f64,
    /// Energy per unit volume that vaporizes tissue (J/m³); sets cut width/depth.
    pub vaporization_energy_j_per_m3: f64,
    /// Fraction of the delivered energy spent on vaporization (rest heats the margin).
    pub efficiency: f64,
    /// Char thickness per unit linear energy density (m per J/m).
    pub char_m_per_j_per_m: f64,
    /// Length of the energized electrode segment, measured from the tip back along the
    /// electrode axis, that cuts tissue (m); 0 = the tip alone.
    pub active_length_m: f64,
}

impl Default for CauteryConfig {
    fn default() -> Self {
        Self {
            power_w: 24.0,
            speed_m_per_s: 0.002,
            electrode_radius_m: 0.0004,
            vaporization_energy_j_per_m3: 2.6e9,
            efficiency: 0.5,
            char_m_per_j_per_m: 2.5e-8,
            active_length_m: 0.005,
        }
    }
}

impl CauteryConfig {
    /// Checks value ranges; the error names `ctx` and the field.
    pub fn validate(&self, ctx: &str) -> Result<()> {
        non_negative(ctx, "cautery.power_w", self.power_w)?;
        at_most(ctx, "cautery.power_w", self.power_w, 300.0, "300 W")?;
        positive(ctx, "cautery.speed_m_per_s", self.speed_m_per_s)?;
        if self.speed_m_per_s > 0.05 {
            return Err(CoreError::invalid(
                ctx,
                "cautery.speed_m_per_s",
                "cut speed must be ≤ 50 mm/s",
            ));
        }
        positive(ctx, "cautery.electrode_radius_m", self.electrode_radius_m)?;
        positive(
            ctx,
            "cautery.vaporization_energy_j_per_m3",
            self.vaporization_energy_j_per_m3,
        )?;
        positive(ctx, "cautery.efficiency", self.efficiency)?;
        at_most(ctx, "cautery.efficiency", self.efficiency, 1.0, "1")?;
        non_negative(ctx, "cautery.char_m_per_j_per_m", self.char_m_per_j_per_m)?;
        non_negative(ctx, "cautery.active_length_m", self.active_length_m)?;
        at_most(
            ctx,
            "cautery.active_length_m",
            self.active_length_m,
            0.05,
            "50 mm",
        )?;
        Ok(())
    }
}

/// Cut-path planning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Number of cut paths across the tumor.
    pub cuts: u32,
    /// Height of the path above the fitted trachea surface (m).
    pub offset_m: f64,
    /// Tool pitch (rad); the paper's demonstrations give 28.3°.
    pub pitch_rad: f64,
    /// Surface model name (`poly55`, `poly33`, …).
    pub surface_model: String,
    /// Use the outlier-resistant surface fit.
    pub robust_fit: bool,
    /// How far the gripper tensions the tumor after each cut (m); 0 = no tension.
    pub tension_per_cut_m: f64,
    /// The pull the gripper holds on the severed tumor once it has tensioned (N). The
    /// paper's passive laparoscopic gripper is moved by hand; 1 N is the order of the traction
    /// a grasper puts on soft tissue without tearing it out of the jaws. The tissue model
    /// tears a flap free when its remaining bond cannot carry this pull
    /// (`tissue.tensile_strength_pa`); 0 = the flap comes away only when cut free.
    pub tension_force_n: f64,
    /// Highest ridge allowed between the kerf floors of neighbouring passes (m): it sets the
    /// pass spacing `2·√(2·r_k·h − h²)`. The ridges are tumor the cut leaves above the goal, so
    /// the default (0.1 mm) keeps them an order of magnitude under the paper's 1 mm clearance.
    pub scallop_height_m: f64,
    /// When the workflow images the electrode to measure where its tip really is.
    pub tool_check: ToolCheckMode,
    /// Correct every following path by the offset the tool check measured (`false`: measure
    /// and report only, to see what the errors do uncorrected).
    pub tool_correction: bool,
}

/// When the tool check runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolCheckMode {
    /// Never (the plan trusts the calibration and the tool as built).
    Off,
    /// Once, before the first cut, and again before any cut whose snapshot shows the last
    /// cut executed off its plan (`supervisor.executed_cut_threshold_m`).
    #[default]
    FirstCycle,
    /// Before every cut (each check measures what the correction so far leaves).
    EveryCycle,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            cuts: 6,
            offset_m: 0.001,
            pitch_rad: 28.3_f64.to_radians(),
            surface_model: "poly55".into(),
            robust_fit: true,
            tension_per_cut_m: 0.003,
            tension_force_n: 1.0,
            scallop_height_m: 1e-4,
            tool_check: ToolCheckMode::FirstCycle,
            tool_correction: true,
        }
    }
}

impl PlannerConfig {
    /// Checks the ranges; `ctx` (the file) is named in errors.
    pub fn validate(&self, ctx: &str) -> Result<()> {
        if self.cuts == 0 || self.cuts > 50 {
            return Err(CoreError::invalid(ctx, "planner.cuts", "must be in 1..=50"));
        }
        // A path below the fitted surface cuts into the trachea wall (issue #13).
        non_negative(ctx, "planner.offset_m", self.offset_m)?;
        positive(ctx, "planner.scallop_height_m", self.scallop_height_m)?;
        at_most(
            ctx,
            "planner.scallop_height_m",
            self.scallop_height_m,
            0.002,
            "2 mm",
        )?;
        if self.pitch_rad.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(CoreError::invalid(
                ctx,
                "planner.pitch_rad",
                "must be within ±90°",
            ));
        }
        let ok = self
            .surface_model
            .strip_prefix("poly")
            .is_some_and(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()));
        if !ok {
            return Err(CoreError::invalid(
                ctx,
                "planner.surface_model",
                format!("unknown model `{}` (expected polyMN)", self.surface_model),
            ));
        }
        non_negative(ctx, "planner.tension_per_cut_m", self.tension_per_cut_m)?;
        non_negative(ctx, "planner.tension_force_n", self.tension_force_n)?;
        at_most(
            ctx,
            "planner.tension_force_n",
            self.tension_force_n,
            50.0,
            "50 N",
        )?;
        Ok(())
    }
}

/// How the supervisor answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupervisorPolicy {
    /// Simulated expert: approves within thresholds, supplies ground-truth boxes otherwise.
    #[default]
    Auto,
    /// Ask a person on the terminal (required on real hardware).
    Interactive,
}

/// Supervisor policy and thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorConfig {
    /// Policy.
    pub policy: SupervisorPolicy,
    /// Detections scoring below this are handed to the supervisor (paper: 0.70).
    pub detection_score_threshold: f64,
    /// Self-supervision RMSE below which a cut is approved automatically (m).
    pub self_supervision_threshold_m: f64,
    /// An executed cut whose re-imaged kerf lies this far (RMS) or farther from the kerf
    /// surface it was planned to leave is flagged, and the tool is checked again before the
    /// next cut (m): half the paper's 1 mm clearance, so that a cut flagged has used at most
    /// half the margin that keeps the wall intact.
    pub executed_cut_threshold_m: f64,
    /// A tool check measuring a tip offset longer than this stops the procedure for a person
    /// to decide (m): the paper's 1 mm clearance twice over, so that an error the correction
    /// is not meant for never reaches the tissue unseen.
    pub tool_offset_limit_m: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        Self {
            policy: SupervisorPolicy::Auto,
            detection_score_threshold: 0.70,
            self_supervision_threshold_m: 0.002,
            executed_cut_threshold_m: 0.0005,
            tool_offset_limit_m: 0.002,
        }
    }
}

impl SupervisorConfig {
    /// Checks the ranges; `ctx` (the file) is named in errors.
    pub fn validate(&self, ctx: &str) -> Result<()> {
        if !(0.0..=1.0).contains(&self.detection_score_threshold) {
            return Err(CoreError::invalid(
                ctx,
                "supervisor.detection_score_threshold",
                "must be in [0, 1]",
            ));
        }
        positive(
            ctx,
            "supervisor.self_supervision_threshold_m",
            self.self_supervision_threshold_m,
        )?;
        positive(
            ctx,
            "supervisor.executed_cut_threshold_m",
            self.executed_cut_threshold_m,
        )?;
        positive(
            ctx,
            "supervisor.tool_offset_limit_m",
            self.tool_offset_limit_m,
        )?;
        at_most(
            ctx,
            "supervisor.tool_offset_limit_m",
            self.tool_offset_limit_m,
            0.02,
            "20 mm",
        )
    }
}

/// An error on a rigid transform: translation (m) and rotation vector (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseError {
    /// Translation error (m).
    pub translation_m: [f64; 3],
    /// Rotation error as a rotation vector (rad).
    pub rotation_rad: [f64; 3],
}

impl PoseError {
    /// The error as a pose `true_from_estimated`.
    pub fn to_pose(&self) -> crate::Pose {
        crate::UrPose([
            self.translation_m[0],
            self.translation_m[1],
            self.translation_m[2],
            self.rotation_rad[0],
            self.rotation_rad[1],
            self.rotation_rad[2],
        ])
        .to_isometry()
    }

    /// True when the error is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.translation_m == [0.0; 3] && self.rotation_rad == [0.0; 3]
    }
}

/// Errors injected into a simulated trial; all zero by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InjectedErrors {
    /// Hand-eye calibration error (UR5 flange → camera).
    pub hand_eye: PoseError,
    /// UR5 ↔ UR10e base registration error.
    pub ur5_from_ur10e: PoseError,
    /// Fixed lateral deflection of the electrode tip (m).
    pub tool_bend_m: f64,
    /// Tip deflection per newton of lateral load (m/N).
    pub tool_compliance_m_per_n: f64,
    /// Joint encoder noise standard deviation (rad).
    pub encoder_noise_rad: f64,
}

impl InjectedErrors {
    pub(crate) fn validate(&self, ctx: &str) -> Result<()> {
        finite(
            ctx,
            "errors.hand_eye.translation_m",
            &self.hand_eye.translation_m,
        )?;
        finite(
            ctx,
            "errors.hand_eye.rotation_rad",
            &self.hand_eye.rotation_rad,
        )?;
        finite(
            ctx,
            "errors.ur5_from_ur10e.translation_m",
            &self.ur5_from_ur10e.translation_m,
        )?;
        finite(
            ctx,
            "errors.ur5_from_ur10e.rotation_rad",
            &self.ur5_from_ur10e.rotation_rad,
        )?;
        finite(ctx, "errors.tool_bend_m", &[self.tool_bend_m])?;
        non_negative(
            ctx,
            "errors.tool_compliance_m_per_n",
            self.tool_compliance_m_per_n,
        )?;
        non_negative(ctx, "errors.encoder_noise_rad", self.encoder_noise_rad)
    }
}
