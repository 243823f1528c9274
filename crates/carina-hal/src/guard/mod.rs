//! Safety decorators: wrap an [`Arm`] and refuse, before anything reaches the backend, any
//! trajectory that leaves the joint position/velocity limits, the Cartesian workspace box, or
//! exceeds a tool speed cap (always, or while the cautery is on). The error says which limit,
//! which sample and which joint/axis.
//!
//! # The guard stack
//!
//! Every backend (the simulated cell, the UR cell) wraps each arm in the same stack, built by
//! [`guard_arm`] and named [`GuardedArm`]; a trajectory passes the rules from the outside in,
//! and reaches the arm only if all accept it:
//!
//! 1. **joint limits** (outermost, [`JointLimitGuard`]): positions and velocities against the
//!    arm's limits, tightened by the cell's joint-speed cap. No kinematics, so the cheapest;
//!    it also checks the trajectory's shape (joint count, increasing times) before any rule
//!    evaluates forward kinematics on it, and a limit the robot itself would refuse is the
//!    error the caller sees first. It is also what the stack reports as
//!    [`Arm::joint_limits`], so planners see the tightened limits;
//! 2. **workspace box and tool speed** ([`WorkspaceGuard`]): forward kinematics of every
//!    sample (subdivided), for every motion whatever the devices are doing;
//! 3. **cut speed** (innermost, [`CutSpeedGuard`]): the tool speed cap while the cautery
//!    reports power. It is the only rule that reads a device's live state (on the UR cell the
//!    generator's output bit as the controller reports it), so it runs last, right before the
//!    send: the state it reads is as fresh as it can be, and a device read is not spent on a
//!    trajectory a pure check refuses anyway.
//!
//! Rules are stateless checks of the trajectory, so the order changes which error is reported
//! when several limits are broken, never whether a trajectory is refused.

mod cut_speed;
mod joint;
mod workspace;

pub use cut_speed::{CutSpeedCheck, CutSpeedGuard, CutSpeedLimit};
pub use joint::{JointLimitCheck, JointLimitGuard, check_joint_limits};
pub use workspace::{WorkspaceBox, WorkspaceCheck, WorkspaceGuard, check_tool_speed};

use crate::Result;
use crate::traits::{Arm, MotionId, MotionStatus};
use carina_core::{ForwardKinematics, JointLimits, JointState, Pose, Trajectory};

/// Relative slack on limits, so that a trajectory planned exactly at a limit passes.
pub(crate) const LIMIT_SLACK: f64 = 1e-9;

/// A rule a guard applies to every trajectory before it reaches the arm.
pub trait TrajectoryCheck: Send + Sync {
    /// Ok when `trajectory` may be sent; otherwise the error names the limit and the sample.
    fn check(&self, trajectory: &Trajectory) -> Result<()>;
    /// The joint limits the guarded arm reports; `None` keeps the inner arm's.
    fn joint_limits(&self) -> Option<JointLimits> {
        None
    }
}

/// An arm behind a [`TrajectoryCheck`]: every trajectory is checked before it is sent; state,
/// status and stop pass straight through.
pub struct Guarded<A, C> {
    inner: A,
    rule: C,
}

impl<A, C> Guarded<A, C> {
    /// Guards `inner` with `rule`.
    pub fn from_parts(inner: A, rule: C) -> Self {
        Self { inner, rule }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// The rule.
    pub fn rule(&self) -> &C {
        &self.rule
    }
}

impl<A: Arm, C: TrajectoryCheck> Guarded<A, C> {
    /// Checks a trajectory as [`Arm::send_trajectory`] would, without sending it.
    pub fn check(&self, trajectory: &Trajectory) -> Result<()> {
        self.rule.check(trajectory)
    }
}

impl<A: Arm, C: TrajectoryCheck> Arm for Guarded<A, C> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.rule
            .joint_limits()
            .unwrap_or_else(|| self.inner.joint_limits())
    }
    fn joint_state(&self) -> Result<JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        self.rule.check(trajectory)?;
        self.inner.send_trajectory(trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.inner.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        self.inner.stop()
    }
}

/// An arm behind the one guard stack of every backend (see the module docs): joint limits
/// outside, then the workspace box and tool speed, then the cut speed next to the arm.
pub type GuardedArm<A, K> = JointLimitGuard<WorkspaceGuard<CutSpeedGuard<A, K>, K>>;

/// What [`guard_arm`] enforces on one arm.
#[derive(Clone)]
pub struct GuardLimits {
    /// Joint position and velocity limits (the arm's own, or tighter: a cell's joint-speed
    /// cap); the guarded arm reports these.
    pub joints: JointLimits,
    /// `world_from_base` of the arm (the workspace box is in the world frame).
    pub world_from_base: Pose,
    /// The box the tool point stays inside.
    pub workspace: WorkspaceBox,
    /// Tool speed cap for every motion (m/s); `None`: none.
    pub max_tool_speed_m_per_s: Option<f64>,
    /// Tool speed cap while the cautery is on; `None`: none.
    pub cut_speed: Option<CutSpeedLimit>,
}

/// Wraps `arm` in the guard stack; `kinematics` maps its joints to `base_from_tcp`.
pub fn guard_arm<A: Arm, K: ForwardKinematics + Clone>(
    arm: A,
    kinematics: K,
    limits: GuardLimits,
) -> GuardedArm<A, K> {
    let cut = CutSpeedGuard::new(arm, kinematics.clone(), limits.cut_speed);
    let mut ws = WorkspaceGuard::new(cut, kinematics, limits.world_from_base, limits.workspace);
    if let Some(cap) = limits.max_tool_speed_m_per_s {
        ws = ws.with_max_tool_speed(cap);
    }
    JointLimitGuard::with_limits(ws, limits.joints)
}

/// `limits` with every joint speed capped at `cap_rad_per_s` (a cell's joint-speed cap).
pub fn capped(mut limits: JointLimits, cap_rad_per_s: f64) -> JointLimits {
    for v in &mut limits.max_velocity_rad_per_s {
        *v = v.min(cap_rad_per_s);
    }
    limits
}
