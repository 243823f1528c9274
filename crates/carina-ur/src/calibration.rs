//! Which kinematics calibration the host uses for an arm, and the connect-time check that it
//! is the controller's.
//!
//! The controller reports `actual_TCP_pose`, its own FK of `actual_q` (its calibration) with
//! its tool offset `tcp_offset`. The host's FK of the same `actual_q`, flange times that tool
//! offset, must land on it: beyond [`MAX_TCP_DISAGREEMENT_M`] the host would plan with a tip
//! that is not where the controller puts it, and the backend refuses to start.

use crate::config::{CalibrationChoice, ControllerConfig};
use crate::primary::read_kinematics_info;
use crate::robot::RobotState;
use crate::{Result, UrError};
use carina_core::pose::pose_distance;
use carina_kinematics::calibration::flange_shift_m;
use carina_kinematics::{ArmCalibration, ArmModel};
use std::time::Duration;

/// Largest distance (m) between the host's FK of `actual_q` and the controller's
/// `actual_TCP_pose` the backend starts with: a tenth of the 1 mm clearance the planner keeps
/// from the wall, and ten times the 1e-5 m the controller rounds nothing to (RTDE sends
/// doubles).
pub const MAX_TCP_DISAGREEMENT_M: f64 = 1e-4;

/// `nominal` with the calibration `robot.calibration` asks for (read from the controller's
/// primary interface within `timeout`, or from a file); `nominal` itself for `"nominal"`.
pub fn calibrated_model(
    name: &str,
    robot: &ControllerConfig,
    nominal: &ArmModel,
    timeout: Duration,
) -> Result<ArmModel> {
    let refused = |e: carina_kinematics::KinematicsError| {
        UrError::Refused(format!("{name}: kinematics calibration: {e}"))
    };
    match &robot.calibration {
        CalibrationChoice::Nominal => Ok(nominal.nominal()),
        CalibrationChoice::File(path) => nominal
            .with_calibration(ArmCalibration::from_yaml_file(path).map_err(refused)?)
            .map_err(refused),
        CalibrationChoice::Controller => {
            let info = read_kinematics_info(robot.primary_addr(), timeout).map_err(|e| {
                UrError::Refused(format!(
                    "{name}: reading the kinematics calibration from the controller ({e}); set \
                     calibration = {{ file = \"…yaml\" }} in [robots.{name}] to give it from a file"
                ))
            })?;
            nominal
                .with_dh_calibration(&info.dh, info.checksum)
                .map_err(refused)
        }
    }
}

/// How far the host's FK of `state.actual_q` (flange · `tcp_offset`) is from the controller's
/// `actual_TCP_pose`: (m, rad).
pub fn tcp_disagreement(model: &ArmModel, state: &RobotState) -> (f64, f64) {
    let host = model.fk_flange(&state.actual_q) * state.tcp_offset.to_isometry();
    pose_distance(&host, &state.actual_tcp_pose.to_isometry())
}

/// [`tcp_disagreement`] within [`MAX_TCP_DISAGREEMENT_M`], or a refusal saying by how much and
/// with which calibration.
pub fn check_agreement(name: &str, model: &ArmModel, state: &RobotState) -> Result<(f64, f64)> {
    let (dt, dr) = tcp_disagreement(model, state);
    if !(dt <= MAX_TCP_DISAGREEMENT_M) {
        return Err(UrError::Refused(format!(
            "{name}: the host's FK of actual_q is {:.3} mm ({:.3} mrad) from the controller's \
             actual_TCP_pose (at most {:.1} mm): calibration in use: {}",
            dt * 1e3,
            dr * 1e3,
            MAX_TCP_DISAGREEMENT_M * 1e3,
            describe(model)
        )));
    }
    Ok((dt, dr))
}

/// The calibration in use, in words, and how far it moves the flange from the nominal arm.
pub fn describe(model: &ArmModel) -> String {
    match model.calibration() {
        None => "nominal (the URDF's table)".into(),
        Some(c) => format!(
            "{} (moves the flange up to {:.3} mm from the nominal arm)",
            c.source,
            flange_shift_m(model.nominal().chain(), model.chain()) * 1e3
        ),
    }
}
