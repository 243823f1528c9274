//! Joint-space trajectories through waypoints with velocity and acceleration limits.

use super::sample_times;
use crate::{KinematicsError, Result};
use carina_core::{JointLimits, Trajectory, TrajectoryPoint};

/// Time-optimal rest-to-rest trapezoid of a path parameter `s ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentProfile {
    /// Acceleration of `s` (1/s²).
    pub accel: f64,
    /// Peak rate of `s` (1/s).
    pub peak_rate: f64,
    /// Acceleration (= deceleration) time (s).
    pub ramp_s: f64,
    /// Total duration (s).
    pub duration_s: f64,
}

impl SegmentProfile {
    /// The fastest trapezoid for `s` with `ṡ ≤ max_rate`, `|s̈| ≤ max_accel` (both > 0, finite).
    pub fn new(max_rate: f64, max_accel: f64) -> Self {
        if max_rate * max_rate / max_accel >= 1.0 {
            // Triangular: the peak rate is never reached.
            let ramp_s = (1.0 / max_accel).sqrt();
            Self {
                accel: max_accel,
                peak_rate: max_accel * ramp_s,
                ramp_s,
                duration_s: 2.0 * ramp_s,
            }
        } else {
            let ramp_s = max_rate / max_accel;
            Self {
                accel: max_accel,
                peak_rate: max_rate,
                ramp_s,
                duration_s: 1.0 / max_rate + ramp_s,
            }
        }
    }

    /// `(s, ṡ)` at time `t` (clamped to `[0, duration]`).
    pub fn at(&self, t: f64) -> (f64, f64) {
        let t = t.clamp(0.0, self.duration_s);
        let (a, ta, tt) = (self.accel, self.ramp_s, self.duration_s);
        if t < ta {
            (0.5 * a * t * t, a * t)
        } else if t <= tt - ta {
            (
                0.5 * a * ta * ta + self.peak_rate * (t - ta),
                self.peak_rate,
            )
        } else {
            let r = tt - t;
            (1.0 - 0.5 * a * r * r, a * r)
        }
    }
}

/// A joint trajectory through `waypoints`, sampled every `dt_s` (plus the exact end time).
///
/// Each segment is a straight line in joint space traversed rest-to-rest with one trapezoidal
/// profile shared by all joints, scaled so that every joint stays within its velocity and
/// acceleration limit and the slowest joint saturates (time-optimal for that line). The arm
/// stops at every waypoint. Waypoints must be within the position limits (then the whole path
/// is, the limit box being convex). The result is checked against the velocity limits and
/// `Trajectory::validate` before it is returned.
pub fn joint_trajectory(
    waypoints: &[Vec<f64>],
    limits: &JointLimits,
    dt_s: f64,
) -> Result<Trajectory> {
    const CTX: &str = "joint_trajectory";
    limits.validate()?;
    let n = limits.dof();
    if waypoints.is_empty() {
        return Err(KinematicsError::invalid(
            CTX,
            "waypoints",
            "need at least one waypoint",
        ));
    }
    for (w, q) in waypoints.iter().enumerate() {
        if q.len() != n {
            return Err(KinematicsError::DofMismatch {
                context: format!("{CTX}: waypoints[{w}]"),
                expected: n,
                actual: q.len(),
            });
        }
        if let Some((j, name)) = limits.position_violation(q) {
            return Err(KinematicsError::TrajectoryLimit {
                context: CTX.into(),
                sample: w,
                time_s: f64::NAN,
                joint: name.to_owned(),
                message: format!(
                    "waypoint position {} rad is outside [{}, {}] or not finite",
                    q[j], limits.lower_rad[j], limits.upper_rad[j]
                ),
            });
        }
    }
    for j in 0..n {
        if !(limits.max_velocity_rad_per_s[j].is_finite()
            && limits.max_acceleration_rad_per_s2[j].is_finite())
        {
            return Err(KinematicsError::invalid(
                CTX,
                format!("limits of `{}`", limits.names[j]),
                "velocity/acceleration limits must be finite",
            ));
        }
    }
    // Segments: (start time, start q, delta, profile); zero-length segments are dropped.
    let mut segments: Vec<(f64, &[f64], Vec<f64>, SegmentProfile)> = Vec::new();
    let mut t0 = 0.0;
    for pair in waypoints.windows(2) {
        let delta: Vec<f64> = pair[0].iter().zip(&pair[1]).map(|(a, b)| b - a).collect();
        let mut max_rate = f64::INFINITY;
        let mut max_accel = f64::INFINITY;
        for (j, d) in delta.iter().enumerate() {
            let d = d.abs();
            if d > 0.0 {
                max_rate = max_rate.min(limits.max_velocity_rad_per_s[j] / d);
                max_accel = max_accel.min(limits.max_acceleration_rad_per_s2[j] / d);
            }
        }
        if !max_rate.is_finite() {
            continue;
        }
        let profile = SegmentProfile::new(max_rate, max_accel);
        segments.push((t0, pair[0].as_slice(), delta, profile));
        t0 += profile.duration_s;
    }
    let times = sample_times(CTX, t0, dt_s)?;
    let last = &waypoints[waypoints.len() - 1];
    let mut points = Vec::with_capacity(times.len());
    for &t in &times {
        let k = segments.partition_point(|s| s.0 <= t).saturating_sub(1);
        let (positions_rad, velocities_rad_per_s) = match segments.get(k) {
            Some((ts, q0, delta, prof)) if t < t0 => {
                let (s, sd) = prof.at(t - ts);
                (
                    q0.iter().zip(delta).map(|(q, d)| q + s * d).collect(),
                    delta.iter().map(|d| sd * d).collect(),
                )
            }
            _ => (last.clone(), vec![0.0; n]),
        };
        points.push(TrajectoryPoint {
            time_from_start_s: t,
            positions_rad,
            velocities_rad_per_s,
        });
    }
    let traj = Trajectory { points };
    traj.validate(n)?;
    check_velocities(CTX, &traj, limits)?;
    Ok(traj)
}

/// Errors if a sample's velocity exceeds its joint's limit (relative slack 1e-9).
pub(crate) fn check_velocities(
    context: &str,
    traj: &Trajectory,
    limits: &JointLimits,
) -> Result<()> {
    for (i, p) in traj.points.iter().enumerate() {
        for (j, v) in p.velocities_rad_per_s.iter().enumerate() {
            let vmax = limits.max_velocity_rad_per_s[j];
            if v.abs() > vmax * (1.0 + 1e-9) {
                return Err(KinematicsError::TrajectoryLimit {
                    context: context.into(),
                    sample: i,
                    time_s: p.time_from_start_s,
                    joint: limits.names[j].clone(),
                    message: format!("velocity {v:.6} rad/s exceeds the limit {vmax:.6} rad/s"),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_one_with_zero_end_rate() {
        for (v, a) in [(1.0, 1.0), (10.0, 1.0), (0.5, 4.0)] {
            let p = SegmentProfile::new(v, a);
            let (s, sd) = p.at(p.duration_s);
            assert!((s - 1.0).abs() < 1e-12 && sd.abs() < 1e-12);
            assert!(p.peak_rate <= v * (1.0 + 1e-12));
            let (s_mid, _) = p.at(0.5 * p.duration_s);
            assert!((s_mid - 0.5).abs() < 1e-12);
        }
    }
}
