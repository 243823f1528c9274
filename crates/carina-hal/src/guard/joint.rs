//! The joint-limit rule: positions and velocities (stated and implied by the samples).

use super::{Guarded, LIMIT_SLACK, TrajectoryCheck};
use crate::traits::Arm;
use crate::{HalError, Result};
use carina_core::{JointLimits, Trajectory};

/// Refuses trajectories outside joint position or velocity limits (stated velocities and
/// velocities implied by consecutive samples).
pub type JointLimitGuard<A> = Guarded<A, JointLimitCheck>;

/// The rule of [`JointLimitGuard`]; the guarded arm reports these limits.
#[derive(Debug, Clone)]
pub struct JointLimitCheck {
    limits: JointLimits,
}

impl TrajectoryCheck for JointLimitCheck {
    fn check(&self, trajectory: &Trajectory) -> Result<()> {
        check_joint_limits(&self.limits, trajectory)
    }
    fn joint_limits(&self) -> Option<JointLimits> {
        Some(self.limits.clone())
    }
}

impl<A: Arm> JointLimitGuard<A> {
    /// Guards `inner` with its own reported limits.
    pub fn new(inner: A) -> Self {
        let limits = inner.joint_limits();
        Self::with_limits(inner, limits)
    }

    /// Guards `inner` with tighter limits (e.g. a procedure's own velocity cap).
    pub fn with_limits(inner: A, limits: JointLimits) -> Self {
        Self::from_parts(inner, JointLimitCheck { limits })
    }
}

/// Checks every sample of `trajectory` against `limits`.
pub fn check_joint_limits(limits: &JointLimits, trajectory: &Trajectory) -> Result<()> {
    trajectory.validate(limits.dof())?;
    for (s, p) in trajectory.points.iter().enumerate() {
        for (j, &q) in p.positions_rad.iter().enumerate() {
            let (lo, hi) = (limits.lower_rad[j], limits.upper_rad[j]);
            if q < lo - LIMIT_SLACK * lo.abs().max(1.0) || q > hi + LIMIT_SLACK * hi.abs().max(1.0)
            {
                return Err(HalError::JointPositionLimit {
                    sample: s,
                    joint: limits.names[j].clone(),
                    value_rad: q,
                    lower_rad: lo,
                    upper_rad: hi,
                });
            }
            let v = p.velocities_rad_per_s[j];
            velocity_ok(limits, s, j, v)?;
        }
        if s > 0 {
            let prev = &trajectory.points[s - 1];
            let dt = p.time_from_start_s - prev.time_from_start_s;
            for j in 0..limits.dof() {
                let v = (p.positions_rad[j] - prev.positions_rad[j]) / dt;
                velocity_ok(limits, s, j, v)?;
            }
        }
    }
    Ok(())
}

fn velocity_ok(limits: &JointLimits, sample: usize, j: usize, v: f64) -> Result<()> {
    let lim = limits.max_velocity_rad_per_s[j];
    if v.abs() > lim * (1.0 + 1e-6) {
        return Err(HalError::JointVelocityLimit {
            sample,
            joint: limits.names[j].clone(),
            value_rad_per_s: v,
            limit_rad_per_s: lim,
        });
    }
    Ok(())
}
