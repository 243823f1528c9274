//! Range checks of a parsed `cell.toml`; every error names the file and the field.

use super::{CellConfig, GripperConfig};
use crate::{Result, UrError};
use carina_core::CoreError;
use carina_core::scene::SupervisorPolicy;
use std::path::Path;

impl CellConfig {
    pub(super) fn validate(&self, path: &Path) -> Result<()> {
        let err = |field: &str, message: String| UrError::Config {
            path: path.to_path_buf(),
            field: field.into(),
            message,
        };
        // The shared sections are checked by their own validators, exactly as in a scene.
        let ctx = path.display().to_string();
        let core = |e: CoreError| match e {
            CoreError::Invalid(i) => err(&i.field, i.message),
            other => err("<root>", other.to_string()),
        };
        self.cautery.validate(&ctx).map_err(core)?;
        self.planner.validate(&ctx).map_err(core)?;
        self.supervisor.validate(&ctx).map_err(core)?;
        if self.supervisor.policy != SupervisorPolicy::Interactive {
            return Err(err(
                "supervisor.policy",
                "must be \"interactive\": real hardware needs a person to approve every segmentation and cut".into(),
            ));
        }

        let s = &self.safety;
        for (f, v) in [
            (
                "safety.max_joint_speed_rad_per_s",
                s.max_joint_speed_rad_per_s,
            ),
            ("safety.max_tool_speed_m_per_s", s.max_tool_speed_m_per_s),
            ("safety.max_cut_speed_m_per_s", s.max_cut_speed_m_per_s),
            // The generator's panel power: the only non-zero power the cell commands.
            ("cautery.power_w", self.cautery.power_w),
            ("camera.timeout_s", self.camera.timeout_s),
            ("camera.scale", self.camera.scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(f, format!("must be finite and > 0, got {v}")));
            }
        }
        if s.max_cut_speed_m_per_s > s.max_tool_speed_m_per_s {
            return Err(err(
                "safety.max_cut_speed_m_per_s",
                "must not exceed safety.max_tool_speed_m_per_s".into(),
            ));
        }
        if self.cautery.speed_m_per_s > s.max_cut_speed_m_per_s {
            return Err(err(
                "cautery.speed_m_per_s",
                format!(
                    "must be at most safety.max_cut_speed_m_per_s = {}, got {}",
                    s.max_cut_speed_m_per_s, self.cautery.speed_m_per_s
                ),
            ));
        }
        if s.watchdog_ms == 0 || s.watchdog_ms > 1000 {
            return Err(err(
                "safety.watchdog_ms",
                format!("must be in 1..=1000, got {}", s.watchdog_ms),
            ));
        }
        if s.state_timeout_ms == 0 || s.state_timeout_ms > 1000 {
            return Err(err(
                "safety.state_timeout_ms",
                format!("must be in 1..=1000, got {}", s.state_timeout_ms),
            ));
        }
        for i in 0..3 {
            if !(s.workspace_min_m[i].is_finite()
                && s.workspace_max_m[i].is_finite()
                && s.workspace_min_m[i] < s.workspace_max_m[i])
            {
                return Err(err(
                    "safety.workspace_min_m",
                    format!("axis {i}: min must be finite and below max"),
                ));
            }
        }

        let outputs = [
            ("outputs.cautery.index", Some(self.outputs.cautery)),
            (
                "gripper.output.index",
                match &self.gripper {
                    GripperConfig::DigitalOutput { output, .. } => Some(*output),
                    GripperConfig::Manual { .. } | GripperConfig::Command { .. } => None,
                },
            ),
        ];
        for (f, o) in outputs {
            if let Some(o) = o
                && o.index > 7
            {
                return Err(err(f, format!("must be 0..=7, got {}", o.index)));
            }
        }
        match &self.gripper {
            GripperConfig::DigitalOutput { output, stroke_m } => {
                if *output == self.outputs.cautery {
                    return Err(err(
                        "gripper.output",
                        "must differ from outputs.cautery".into(),
                    ));
                }
                if !(stroke_m.is_finite() && *stroke_m > 0.0) {
                    return Err(err(
                        "gripper.stroke_m",
                        format!("must be > 0, got {stroke_m}"),
                    ));
                }
            }
            GripperConfig::Manual { max_retraction_m } => {
                if !(max_retraction_m.is_finite() && *max_retraction_m > 0.0) {
                    return Err(err("gripper.max_retraction_m", "must be > 0".into()));
                }
            }
            GripperConfig::Command {
                command,
                max_retraction_m,
                timeout_s,
            } => {
                if command.first().is_none_or(|p| p.trim().is_empty()) {
                    return Err(err(
                        "gripper.command",
                        "must name the program that moves the stage".into(),
                    ));
                }
                if !command.iter().any(|a| a.contains("{retraction_m}")) {
                    return Err(err(
                        "gripper.command",
                        "must pass the new position: no argument holds {retraction_m}".into(),
                    ));
                }
                if !(max_retraction_m.is_finite() && *max_retraction_m > 0.0) {
                    return Err(err("gripper.max_retraction_m", "must be > 0".into()));
                }
                if !(timeout_s.is_finite() && *timeout_s > 0.0) {
                    return Err(err(
                        "gripper.timeout_s",
                        format!("must be > 0, got {timeout_s}"),
                    ));
                }
            }
        }

        for (name, r) in [
            ("robots.ur10e", &self.robots.ur10e),
            ("robots.ur5", &self.robots.ur5),
        ] {
            if r.home_q_rad.iter().any(|v| !v.is_finite()) {
                return Err(err(&format!("{name}.home_q_rad"), "must be finite".into()));
            }
        }
        if let Some(p) = &self.procedure
            && let Some(g) = p.grip_x_m
            && !g.is_finite()
        {
            return Err(err(
                "procedure.grip_x_m",
                format!("must be finite, got {g}"),
            ));
        }
        if let Some(p) = &self.procedure {
            match (&p.gripper_urdf, &p.gripper_pose) {
                (Some(_), None) => {
                    return Err(err(
                        "procedure.gripper_pose",
                        "is needed with procedure.gripper_urdf (where the gripper stands)".into(),
                    ));
                }
                (None, Some(_)) => {
                    return Err(err(
                        "procedure.gripper_urdf",
                        "is needed with procedure.gripper_pose".into(),
                    ));
                }
                (_, Some(pose)) => {
                    if pose
                        .xyz_m
                        .iter()
                        .chain(&pose.rpy_rad)
                        .any(|v| !v.is_finite())
                    {
                        return Err(err("procedure.gripper_pose", "must be finite".into()));
                    }
                }
                (None, None) => {}
            }
        }
        Ok(())
    }
}
