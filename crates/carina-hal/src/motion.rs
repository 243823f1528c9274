//! Motion-id bookkeeping, the same for every arm backend (the dummy arm, the simulated arm,
//! the UR link): ids count up from 1, a new trajectory supersedes the running one (which then
//! reads `Stopped`), only the latest motion is kept, and an id that was handed out earlier
//! reads `Stopped`. What a backend does with the motion (play it on a clock, servo it in
//! physics steps, stream it to a controller) stays with the backend; the start marker `S` is
//! its time base (a clock reading, a physics step, an `Instant`).

use crate::traits::{MotionId, MotionStatus};
use crate::{HalError, Result};
use carina_core::Trajectory;

/// One trajectory an arm was told to execute.
#[derive(Debug, Clone)]
pub struct Motion<S> {
    /// Its id.
    pub id: MotionId,
    /// The samples.
    pub trajectory: Trajectory,
    /// When it started (its t = 0), in the backend's time base.
    pub start: S,
    /// Current status.
    pub status: MotionStatus,
}

impl<S> Motion<S> {
    /// True while it runs.
    pub fn is_running(&self) -> bool {
        matches!(self.status, MotionStatus::Running { .. })
    }
}

/// The latest motion of one arm and the next id to hand out.
#[derive(Debug, Clone)]
pub struct MotionTracker<S> {
    latest: Option<Motion<S>>,
    next_id: u64,
}

impl<S> Default for MotionTracker<S> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S> MotionTracker<S> {
    /// No motion yet; the first id is 1.
    pub fn new() -> Self {
        Self {
            latest: None,
            next_id: 1,
        }
    }

    /// Starts `trajectory` at `start`: a running motion is superseded (`Stopped`); returns the
    /// new id.
    pub fn start(&mut self, trajectory: Trajectory, start: S) -> MotionId {
        let id = MotionId(self.next_id);
        self.next_id += 1;
        self.end(MotionStatus::Stopped);
        self.latest = Some(Motion {
            id,
            trajectory,
            start,
            status: MotionStatus::Running { progress: 0.0 },
        });
        id
    }

    /// The status of motion `id`; `None` when that id was never handed out.
    pub fn status(&self, id: MotionId) -> Option<MotionStatus> {
        match &self.latest {
            Some(m) if m.id == id => Some(m.status.clone()),
            // Older motions were superseded.
            _ if id.0 > 0 && id.0 < self.next_id => Some(MotionStatus::Stopped),
            _ => None,
        }
    }

    /// [`MotionTracker::status`], with an unknown id as [`HalError::UnknownMotion`] (what
    /// [`crate::Arm::motion_status`] answers).
    pub fn arm_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.status(id).ok_or(HalError::UnknownMotion(id))
    }

    /// Ends the running motion, if any, with `status` (`Stopped`, `Faulted`, `Succeeded`);
    /// returns whether one was running.
    pub fn end(&mut self, status: MotionStatus) -> bool {
        match self.latest.as_mut() {
            Some(m) if !m.status.is_terminal() => {
                m.status = status;
                true
            }
            _ => false,
        }
    }

    /// The latest motion (running or not).
    pub fn latest(&self) -> Option<&Motion<S>> {
        self.latest.as_ref()
    }

    /// The latest motion, to update its status.
    pub fn latest_mut(&mut self) -> Option<&mut Motion<S>> {
        self.latest.as_mut()
    }

    /// The running motion, if any.
    pub fn running(&self) -> Option<&Motion<S>> {
        self.latest.as_ref().filter(|m| m.is_running())
    }

    /// The running motion, to update its status.
    pub fn running_mut(&mut self) -> Option<&mut Motion<S>> {
        self.latest.as_mut().filter(|m| m.is_running())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::TrajectoryPoint;

    fn traj() -> Trajectory {
        Trajectory {
            points: vec![TrajectoryPoint {
                time_from_start_s: 0.0,
                positions_rad: vec![0.0],
                velocities_rad_per_s: vec![0.0],
            }],
        }
    }

    #[test]
    fn ids_count_up_and_a_new_motion_supersedes_the_running_one() {
        let mut t = MotionTracker::new();
        assert!(matches!(
            t.arm_status(MotionId(1)),
            Err(HalError::UnknownMotion(_))
        ));
        let a = t.start(traj(), 0u64);
        assert_eq!(a, MotionId(1));
        assert!(t.running().is_some());
        let b = t.start(traj(), 5);
        assert_eq!(b, MotionId(2));
        assert_eq!(t.status(a), Some(MotionStatus::Stopped));
        assert_eq!(t.latest().map(|m| m.start), Some(5));
        assert!(t.end(MotionStatus::Succeeded));
        assert!(!t.end(MotionStatus::Stopped), "only a running motion ends");
        assert_eq!(t.status(b), Some(MotionStatus::Succeeded));
        assert!(t.running().is_none());
        assert_eq!(t.status(MotionId(0)), None);
        assert_eq!(t.status(MotionId(3)), None);
    }
}
