//! Cartesian straight-line tool motion at a commanded speed, converted to joints by IK.

use super::joint::check_velocities;
use super::sample_times;
use crate::arm::ArmModel;
use crate::{KinematicsError, Result};
use carina_core::pose::pose_distance;
use carina_core::{Pose, Trajectory, TrajectoryPoint};
use nalgebra::{Translation3, UnitQuaternion, Vector6};
use serde::{Deserialize, Serialize};

/// Parameters of a Cartesian straight line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CartesianLineSpec {
    /// Constant tcp speed along the line (m/s), e.g. 0.002 for cutting.
    pub speed_m_per_s: f64,
    /// Orientation rate cap (rad/s); the duration is the longer of length/speed and
    /// angle/this rate.
    pub max_angular_speed_rad_per_s: f64,
    /// Sample period (s).
    pub dt_s: f64,
    /// Largest joint change between consecutive samples (rad) before the line is rejected as a
    /// branch jump.
    pub max_joint_step_rad: f64,
}

impl Default for CartesianLineSpec {
    /// 2 mm/s, 0.2 rad/s, 8 ms (125 Hz), 0.1 rad per sample.
    fn default() -> Self {
        Self {
            speed_m_per_s: 0.002,
            max_angular_speed_rad_per_s: 0.2,
            dt_s: 0.008,
            max_joint_step_rad: 0.1,
        }
    }
}

/// A tcp straight line from `base_from_tcp_start` to `base_from_tcp_end` at constant speed with
/// the orientation interpolated along the shortest rotation (slerp), as a joint trajectory.
///
/// `q_start` must realize the start pose (within 1e-6 m / 1e-6 rad); every sample is the IK
/// solution nearest to the previous one. The tcp moves at the commanded constant velocity from
/// the first sample to the last (no ramps: approach and leave with a joint trajectory). Joint
/// velocities are `J⁻¹ · twist` at each sample. Fails, naming the sample and joint, if a sample is
/// unreachable or outside the joint limits, the joints jump by more than `max_joint_step_rad`
/// (branch change), a finite-difference or Jacobian joint velocity exceeds its limit, or the
/// Jacobian is singular.
pub fn cartesian_line(
    arm: &ArmModel,
    base_from_tcp_start: &Pose,
    base_from_tcp_end: &Pose,
    q_start: &[f64; 6],
    spec: &CartesianLineSpec,
) -> Result<Trajectory> {
    const CTX: &str = "cartesian_line";
    for (field, v) in [
        ("speed_m_per_s", spec.speed_m_per_s),
        (
            "max_angular_speed_rad_per_s",
            spec.max_angular_speed_rad_per_s,
        ),
        ("max_joint_step_rad", spec.max_joint_step_rad),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(KinematicsError::invalid(
                CTX,
                field,
                format!("{v} must be finite and > 0"),
            ));
        }
    }
    let (dt0, dr0) = pose_distance(&arm.fk(q_start), base_from_tcp_start);
    if !(dt0 < 1e-6 && dr0 < 1e-6) {
        return Err(KinematicsError::invalid(
            CTX,
            "q_start",
            format!("does not realize the start pose (off by {dt0:.3e} m / {dr0:.3e} rad)"),
        ));
    }
    let (pa, pb) = (
        base_from_tcp_start.translation.vector,
        base_from_tcp_end.translation.vector,
    );
    let (ra, rb) = (base_from_tcp_start.rotation, base_from_tcp_end.rotation);
    let rot_vec = (rb * ra.inverse()).scaled_axis();
    let length_m = (pb - pa).norm();
    let duration_s =
        (length_m / spec.speed_m_per_s).max(rot_vec.norm() / spec.max_angular_speed_rad_per_s);
    if !duration_s.is_finite() {
        return Err(KinematicsError::invalid(
            CTX,
            "base_from_tcp_end",
            "pose is not finite",
        ));
    }
    let times = sample_times(CTX, duration_s, spec.dt_s)?;
    let twist = if duration_s > 0.0 {
        let v = (pb - pa) / duration_s;
        let w = rot_vec / duration_s;
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    } else {
        Vector6::zeros()
    };
    let limits = arm.limits();
    let names = arm.joint_names();
    let fail =
        |sample: usize, t: f64, joint: &str, message: String| KinematicsError::TrajectoryLimit {
            context: CTX.into(),
            sample,
            time_s: t,
            joint: joint.to_owned(),
            message,
        };
    let mut points: Vec<TrajectoryPoint> = Vec::with_capacity(times.len());
    let mut prev = *q_start;
    let mut prev_t = 0.0;
    for (i, &t) in times.iter().enumerate() {
        let s = if duration_s > 0.0 {
            t / duration_s
        } else {
            1.0
        };
        let pose = Pose::from_parts(
            Translation3::from(pa + s * (pb - pa)),
            UnitQuaternion::from_scaled_axis(rot_vec * s) * ra,
        );
        let q = arm
            .ik_nearest(&pose, &prev)
            .map_err(|e| fail(i, t, "-", e.to_string()))?;
        for j in 0..6 {
            let step = (q[j] - prev[j]).abs();
            if step > spec.max_joint_step_rad {
                return Err(fail(
                    i,
                    t,
                    &names[j],
                    format!(
                        "branch jump: moved {step:.4} rad in one sample (max {})",
                        spec.max_joint_step_rad
                    ),
                ));
            }
            let vmax = limits.max_velocity_rad_per_s[j];
            if i > 0 && step / (t - prev_t) > vmax * (1.0 + 1e-9) {
                return Err(fail(
                    i,
                    t,
                    &names[j],
                    format!(
                        "velocity {:.6} rad/s exceeds the limit {vmax:.6} rad/s",
                        step / (t - prev_t)
                    ),
                ));
            }
        }
        let jac = arm.jacobian_tcp(&q)?;
        let qd = if twist.norm() == 0.0 {
            Vector6::zeros()
        } else {
            jac.lu()
                .solve(&twist)
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .ok_or_else(|| {
                    fail(
                        i,
                        t,
                        "-",
                        "Jacobian is singular: the line passes through a singular configuration"
                            .into(),
                    )
                })?
        };
        points.push(TrajectoryPoint {
            time_from_start_s: t,
            positions_rad: q.to_vec(),
            velocities_rad_per_s: qd.iter().copied().collect(),
        });
        prev = q;
        prev_t = t;
    }
    let traj = Trajectory { points };
    traj.validate(6)?;
    check_velocities(CTX, &traj, limits)?;
    Ok(traj)
}
