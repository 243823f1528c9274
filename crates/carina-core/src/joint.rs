//! Joint states, joint limits and time-parameterized joint trajectories.

use crate::{CoreError, Pose, Result};
use serde::{Deserialize, Serialize};

/// Where the cell's robots stand at one instant: both arms' joints, the electrode tip and the
/// gripper stage (what a recording draws the robots from).
#[derive(Debug, Clone, PartialEq)]
pub struct CellPose {
    /// Joint positions of the UR10e (rad).
    pub ur10e_q_rad: Vec<f64>,
    /// Joint positions of the UR5 (rad).
    pub ur5_q_rad: Vec<f64>,
    /// The electrode tip (world; on the sim, bending included).
    pub world_from_tool_tip: Pose,
    /// The gripper stage position (m).
    pub gripper_q_m: f64,
}

/// Measured joint positions and velocities of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Joint positions (rad).
    pub positions_rad: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities_rad_per_s: Vec<f64>,
    /// Time of the measurement (s) on the backend's clock.
    pub timestamp_s: f64,
}

impl JointState {
    /// The fastest joint's speed, `max |q̇_i|` (rad/s; 0 for no joints).
    pub fn fastest_rad_per_s(&self) -> f64 {
        self.velocities_rad_per_s
            .iter()
            .fold(0.0, |m, v| m.max(v.abs()))
    }

    /// A state at rest at the given positions.
    pub fn at_rest(positions_rad: Vec<f64>, timestamp_s: f64) -> Self {
        let n = positions_rad.len();
        Self {
            positions_rad,
            velocities_rad_per_s: vec![0.0; n],
            timestamp_s,
        }
    }
}

/// Position, velocity and acceleration limits of an arm's joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Joint names, in order.
    pub names: Vec<String>,
    /// Lower position limits (rad).
    pub lower_rad: Vec<f64>,
    /// Upper position limits (rad).
    pub upper_rad: Vec<f64>,
    /// Velocity limits (rad/s, symmetric).
    pub max_velocity_rad_per_s: Vec<f64>,
    /// Acceleration limits (rad/s², symmetric).
    pub max_acceleration_rad_per_s2: Vec<f64>,
    /// Effort limits (N·m).
    pub max_effort_nm: Vec<f64>,
}

impl JointLimits {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// Checks the table is consistent (same lengths, lower < upper, positive rates).
    pub fn validate(&self) -> Result<()> {
        let n = self.names.len();
        for (what, len) in [
            ("JointLimits.lower_rad", self.lower_rad.len()),
            ("JointLimits.upper_rad", self.upper_rad.len()),
            (
                "JointLimits.max_velocity_rad_per_s",
                self.max_velocity_rad_per_s.len(),
            ),
            (
                "JointLimits.max_acceleration_rad_per_s2",
                self.max_acceleration_rad_per_s2.len(),
            ),
            ("JointLimits.max_effort_nm", self.max_effort_nm.len()),
        ] {
            if len != n {
                return Err(CoreError::SizeMismatch {
                    what,
                    expected: n,
                    actual: len,
                });
            }
        }
        for i in 0..n {
            if !(self.lower_rad[i] < self.upper_rad[i]) {
                return Err(CoreError::invalid(
                    "JointLimits",
                    &self.names[i],
                    "lower limit must be below upper",
                ));
            }
            if !(self.max_velocity_rad_per_s[i] > 0.0 && self.max_acceleration_rad_per_s2[i] > 0.0)
            {
                return Err(CoreError::invalid(
                    "JointLimits",
                    &self.names[i],
                    "velocity/acceleration limits must be > 0",
                ));
            }
        }
        Ok(())
    }

    /// Index and name of the first joint whose position is outside its limits.
    pub fn position_violation(&self, q_rad: &[f64]) -> Option<(usize, &str)> {
        q_rad
            .iter()
            .enumerate()
            .find(|(i, q)| !q.is_finite() || **q < self.lower_rad[*i] || **q > self.upper_rad[*i])
            .map(|(i, _)| (i, self.names[i].as_str()))
    }
}

/// One sample of a joint trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Time from the start of the trajectory (s).
    pub time_from_start_s: f64,
    /// Joint positions (rad).
    pub positions_rad: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities_rad_per_s: Vec<f64>,
}

/// A time-parameterized joint trajectory; the backend interpolates between samples.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trajectory {
    /// Samples in increasing time order.
    pub points: Vec<TrajectoryPoint>,
}

impl Trajectory {
    /// Total duration (s).
    pub fn duration_s(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.time_from_start_s)
    }

    /// Checks the samples: non-empty, `dof` joints each, finite values, strictly increasing time
    /// starting at 0.
    pub fn validate(&self, dof: usize) -> Result<()> {
        let ctx = "Trajectory";
        let Some(first) = self.points.first() else {
            return Err(CoreError::invalid(ctx, "points", "trajectory is empty"));
        };
        if first.time_from_start_s != 0.0 {
            return Err(CoreError::invalid(
                ctx,
                "points[0].time_from_start_s",
                "must be 0",
            ));
        }
        let mut last_t = -1.0;
        for (i, p) in self.points.iter().enumerate() {
            if p.positions_rad.len() != dof || p.velocities_rad_per_s.len() != dof {
                return Err(CoreError::invalid(
                    ctx,
                    format!("points[{i}]"),
                    format!("expected {dof} joints"),
                ));
            }
            if !p.time_from_start_s.is_finite() || p.time_from_start_s <= last_t {
                return Err(CoreError::invalid(
                    ctx,
                    format!("points[{i}].time_from_start_s"),
                    "time must increase strictly",
                ));
            }
            if p.positions_rad
                .iter()
                .chain(&p.velocities_rad_per_s)
                .any(|v| !v.is_finite())
            {
                return Err(CoreError::invalid(
                    ctx,
                    format!("points[{i}]"),
                    "non-finite joint value",
                ));
            }
            last_t = p.time_from_start_s;
        }
        Ok(())
    }

    /// Appends `next` after this trajectory. `next` must start where this one ends (within
    /// `tolerance_rad`); its first sample is merged with this one's last.
    pub fn append(&mut self, next: &Trajectory, tolerance_rad: f64) -> Result<()> {
        let Some(first) = next.points.first() else {
            return Ok(());
        };
        let Some(last) = self.points.last() else {
            self.points = next.points.clone();
            return Ok(());
        };
        let gap = last
            .positions_rad
            .iter()
            .zip(&first.positions_rad)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if last.positions_rad.len() != first.positions_rad.len() || gap > tolerance_rad {
            return Err(CoreError::invalid(
                "Trajectory::append",
                "points[0]",
                format!("next trajectory starts {gap:.3e} rad away from the end of this one"),
            ));
        }
        let t0 = last.time_from_start_s - first.time_from_start_s;
        self.points
            .extend(next.points.iter().skip(1).map(|p| TrajectoryPoint {
                time_from_start_s: p.time_from_start_s + t0,
                ..p.clone()
            }));
        Ok(())
    }

    /// Joint positions at time `t_s`, linearly interpolated (clamped to the ends).
    pub fn sample_positions(&self, t_s: f64) -> Option<Vec<f64>> {
        self.sample_state(t_s).map(|(q, _)| q)
    }

    /// Joint positions and velocities at time `t_s`, linearly interpolated between samples.
    /// Before the start: the first sample; after the end: the last positions at rest.
    pub fn sample_state(&self, t_s: f64) -> Option<(Vec<f64>, Vec<f64>)> {
        let first = self.points.first()?;
        if t_s <= first.time_from_start_s {
            return Some((
                first.positions_rad.clone(),
                first.velocities_rad_per_s.clone(),
            ));
        }
        let idx = self.points.partition_point(|p| p.time_from_start_s <= t_s);
        if idx >= self.points.len() {
            return self
                .points
                .last()
                .map(|p| (p.positions_rad.clone(), vec![0.0; p.positions_rad.len()]));
        }
        let (a, b) = (&self.points[idx - 1], &self.points[idx]);
        let s = (t_s - a.time_from_start_s) / (b.time_from_start_s - a.time_from_start_s);
        let lerp = |x: &[f64], y: &[f64]| -> Vec<f64> {
            x.iter().zip(y).map(|(u, v)| u + s * (v - u)).collect()
        };
        Some((
            lerp(&a.positions_rad, &b.positions_rad),
            lerp(&a.velocities_rad_per_s, &b.velocities_rad_per_s),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj() -> Trajectory {
        Trajectory {
            points: vec![
                TrajectoryPoint {
                    time_from_start_s: 0.0,
                    positions_rad: vec![0.0],
                    velocities_rad_per_s: vec![0.0],
                },
                TrajectoryPoint {
                    time_from_start_s: 1.0,
                    positions_rad: vec![1.0],
                    velocities_rad_per_s: vec![0.0],
                },
            ],
        }
    }

    #[test]
    fn sampling_interpolates_and_clamps() {
        let t = traj();
        assert_eq!(t.sample_positions(0.25).unwrap(), vec![0.25]);
        assert_eq!(t.sample_positions(5.0).unwrap(), vec![1.0]);
        assert_eq!(t.sample_positions(-1.0).unwrap(), vec![0.0]);
    }

    #[test]
    fn append_shifts_time_and_checks_continuity() {
        let mut t = traj();
        let mut back = traj();
        back.points.reverse();
        back.points[0].time_from_start_s = 0.0;
        back.points[1].time_from_start_s = 2.0;
        t.append(&back, 1e-9).unwrap();
        assert_eq!(t.points.len(), 3);
        assert_eq!(t.duration_s(), 3.0);
        assert_eq!(t.sample_positions(2.0).unwrap(), vec![0.5]);
        t.validate(1).unwrap();
        assert!(t.clone().append(&back, 1e-9).is_err());
    }

    #[test]
    fn validation_names_the_bad_sample() {
        let mut t = traj();
        t.points[1].time_from_start_s = 0.0;
        let e = t.validate(1).unwrap_err().to_string();
        assert!(e.contains("points[1].time_from_start_s"), "{e}");
        assert!(traj().validate(2).is_err());
        assert!(traj().validate(1).is_ok());
    }
}
