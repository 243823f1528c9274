//! Command checks every backend applies before acting on a command — the dummies, the
//! simulated cell and the UR cell alike — so they refuse the same commands with the same
//! errors.

use crate::{HalError, Result};
use carina_core::{JointLimits, Trajectory};

/// Checks that a trajectory starts at `q_rad` within `tolerance_rad`; the error names the
/// joint farthest away.
pub fn check_start(
    limits: &JointLimits,
    trajectory: &Trajectory,
    q_rad: &[f64],
    tolerance_rad: f64,
) -> Result<()> {
    let first = &trajectory.points[0].positions_rad;
    let (joint, distance_rad) = first
        .iter()
        .zip(q_rad)
        .enumerate()
        .map(|(i, (a, b))| (i, (a - b).abs()))
        .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    if distance_rad > tolerance_rad {
        return Err(HalError::StartMismatch {
            joint: limits.names[joint].clone(),
            distance_rad,
            tolerance_rad,
        });
    }
    Ok(())
}

/// Checks a power command against `[0, max_power_w]`.
pub fn check_power(power_w: f64, max_power_w: f64) -> Result<()> {
    if !(power_w.is_finite() && (0.0..=max_power_w).contains(&power_w)) {
        return Err(HalError::OutOfRange(format!(
            "cautery power {power_w} W outside [0, {max_power_w}] W"
        )));
    }
    Ok(())
}

/// Checks a retraction command keeps the gripper within `[0, max_m]`; returns the new value.
pub fn check_retraction(current_m: f64, distance_m: f64, max_m: f64) -> Result<f64> {
    let next = current_m + distance_m;
    if !(distance_m.is_finite() && (0.0..=max_m).contains(&next)) {
        return Err(HalError::OutOfRange(format!(
            "gripper retraction to {next} m outside [0, {max_m}] m"
        )));
    }
    Ok(next)
}
