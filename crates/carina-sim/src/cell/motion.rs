//! Trajectory execution of one arm: the active motion, its status, the servo set-points.

use carina_core::{JointLimits, Trajectory};
use carina_hal::motion::MotionTracker;
use carina_hal::{MotionId, MotionStatus};

/// How close (rad) every joint must be to the final sample before a motion counts as done.
pub const SETTLE_TOLERANCE_RAD: f64 = 2e-4;
/// How long (s) after its duration a motion may take to settle before it faults.
pub const SETTLE_TIMEOUT_S: f64 = 2.0;
/// Joint velocity above this multiple of the limit is a fault.
pub const VELOCITY_FAULT_FACTOR: f64 = 1.2;

/// A trajectory being executed; `start` is the physics step at which it started (its t = 0).
pub type Motion = carina_hal::motion::Motion<u64>;

/// What an arm is doing.
#[derive(Debug, Clone)]
pub struct ArmMotion {
    /// Its motions (hal's bookkeeping: the latest one, ids, superseded ones read `Stopped`).
    pub motions: MotionTracker<u64>,
    /// Hold position when no motion runs.
    pub hold_q: Vec<f64>,
    /// The hold's velocity feed-forward: zero at rest, a servo command's velocity while
    /// servoing ([`crate::SimCell::servo`]).
    pub hold_qd: Vec<f64>,
    /// Active fault, if any (the arm holds still and refuses motions until cleared).
    pub fault: Option<String>,
}

impl ArmMotion {
    /// An idle arm holding `q`.
    pub fn new(q: Vec<f64>) -> Self {
        Self {
            motions: MotionTracker::new(),
            hold_qd: vec![0.0; q.len()],
            hold_q: q,
            fault: None,
        }
    }

    /// Status of motion `id`, or `None` when the id was never issued.
    pub fn status(&self, id: MotionId) -> Option<MotionStatus> {
        self.motions.status(id)
    }

    /// Starts a motion at `step` (supersedes a running one).
    pub fn start(&mut self, trajectory: Trajectory, step: u64) -> MotionId {
        self.motions.start(trajectory, step)
    }

    /// Stops: a running motion ends `Stopped`, and the arm holds still at `q_now` (a
    /// servoing arm's velocity feed-forward ends too); idempotent.
    pub fn stop(&mut self, q_now: &[f64]) {
        self.motions.end(MotionStatus::Stopped);
        self.hold(q_now);
    }

    /// Faults the arm: the running motion ends `Faulted`, the arm holds `q_now`.
    pub fn fault(&mut self, reason: &str, q_now: &[f64]) {
        if self.fault.is_none() {
            self.fault = Some(reason.to_string());
            self.hold(q_now);
        }
        self.motions.end(MotionStatus::Faulted {
            reason: reason.to_string(),
        });
    }

    /// The running motion, if any.
    pub fn running(&self) -> Option<&Motion> {
        self.motions.running()
    }

    /// Servo set-point (positions, velocities) for time `step` (the end of the next physics
    /// step).
    pub fn setpoint(&self, step: u64, dt_s: f64) -> (Vec<f64>, Vec<f64>) {
        if let Some(m) = self.running() {
            let t = (step.saturating_sub(m.start)) as f64 * dt_s;
            return sample(&m.trajectory, t);
        }
        (self.hold_q.clone(), self.hold_qd.clone())
    }

    /// Holds still at `q`.
    pub fn hold(&mut self, q: &[f64]) {
        self.hold_q = q.to_vec();
        self.hold_qd = vec![0.0; q.len()];
    }

    /// Updates the running motion's status after a step ending at `step`, given the actual
    /// joint positions. Returns a fault reason when the motion failed to settle.
    pub fn update(&mut self, step: u64, dt_s: f64, q: &[f64]) -> Option<String> {
        let m = self.motions.running_mut()?;
        let t = (step.saturating_sub(m.start)) as f64 * dt_s;
        let duration = m.trajectory.duration_s();
        if t < duration {
            m.status = MotionStatus::Running {
                progress: if duration > 0.0 { t / duration } else { 1.0 },
            };
            return None;
        }
        let last = m.trajectory.points.last()?;
        let err = last
            .positions_rad
            .iter()
            .zip(q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if err <= SETTLE_TOLERANCE_RAD {
            m.status = MotionStatus::Succeeded;
            let q = last.positions_rad.clone();
            self.hold(&q);
            None
        } else if t > duration + SETTLE_TIMEOUT_S {
            Some(format!(
                "motion {:?} did not settle: {err:.2e} rad from its final sample {SETTLE_TIMEOUT_S} s after its end",
                m.id
            ))
        } else {
            m.status = MotionStatus::Running { progress: 1.0 };
            None
        }
    }
}

/// Positions and velocities of `trajectory` at `t_s`, linearly interpolated (held at the ends,
/// with zero velocity after the end).
pub fn sample(trajectory: &Trajectory, t_s: f64) -> (Vec<f64>, Vec<f64>) {
    trajectory.sample_state(t_s).unwrap_or_default()
}

/// The first joint outside its position limits or beyond `VELOCITY_FAULT_FACTOR` × its
/// velocity limit, as a fault reason.
pub fn limit_violation(limits: &JointLimits, q: &[f64], qd: &[f64]) -> Option<String> {
    for (i, name) in limits.names.iter().enumerate() {
        let (lo, hi) = (limits.lower_rad[i], limits.upper_rad[i]);
        if !(q[i] >= lo - 1e-6 && q[i] <= hi + 1e-6) {
            return Some(format!(
                "joint position limit: joint `{name}` at {:.6} rad outside [{lo:.6}, {hi:.6}] rad",
                q[i]
            ));
        }
        let vlim = limits.max_velocity_rad_per_s[i];
        if qd[i].abs() > VELOCITY_FAULT_FACTOR * vlim {
            return Some(format!(
                "joint velocity limit: joint `{name}` at {:.4} rad/s exceeds {vlim:.4} rad/s",
                qd[i]
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::TrajectoryPoint;

    fn traj() -> Trajectory {
        Trajectory {
            points: vec![
                TrajectoryPoint {
                    time_from_start_s: 0.0,
                    positions_rad: vec![0.0],
                    velocities_rad_per_s: vec![1.0],
                },
                TrajectoryPoint {
                    time_from_start_s: 1.0,
                    positions_rad: vec![1.0],
                    velocities_rad_per_s: vec![1.0],
                },
            ],
        }
    }

    #[test]
    fn sampling_interpolates_and_stops_after_the_end() {
        let (q, v) = sample(&traj(), 0.5);
        assert_eq!((q[0], v[0]), (0.5, 1.0));
        let (q, v) = sample(&traj(), 2.0);
        assert_eq!((q[0], v[0]), (1.0, 0.0));
    }

    #[test]
    fn motions_succeed_only_when_settled_and_superseded_ones_read_stopped() {
        let mut m = ArmMotion::new(vec![0.0]);
        let a = m.start(traj(), 0);
        assert!(m.update(120, 0.01, &[0.5]).is_none());
        assert_eq!(m.status(a), Some(MotionStatus::Running { progress: 1.0 }));
        m.update(120, 0.01, &[1.0]);
        assert_eq!(m.status(a), Some(MotionStatus::Succeeded));
        let b = m.start(traj(), 200);
        let c = m.start(traj(), 200);
        assert_eq!(m.status(b), Some(MotionStatus::Stopped));
        assert!(matches!(m.status(c), Some(MotionStatus::Running { .. })));
        assert_eq!(m.status(MotionId(99)), None);
        // Never settling faults.
        assert!(m.update(200 + 400, 0.01, &[0.0]).is_some());
    }
}
