//! Safety decorators: wrap an [`Arm`] and refuse, before anything reaches the backend, any
//! trajectory that leaves the joint position/velocity limits, the Cartesian workspace box, or
//! exceeds a tool speed cap. The error says which limit, which sample and which joint/axis.

use crate::traits::{Arm, MotionId, MotionStatus};
use crate::{HalError, Result};
use carina_core::{ForwardKinematics, JointLimits, JointState, Pose, Trajectory};
use nalgebra::Point3;

/// Relative slack on limits, so that a trajectory planned exactly at a limit passes.
const LIMIT_SLACK: f64 = 1e-9;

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

/// An axis-aligned box in the world frame the tool must stay inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceBox {
    /// Lower corner (m).
    pub min_m: [f64; 3],
    /// Upper corner (m).
    pub max_m: [f64; 3],
}

impl WorkspaceBox {
    /// The axis and bounds the point violates, if any.
    pub fn violation(&self, p: &Point3<f64>) -> Option<(char, f64, f64)> {
        (0..3)
            .find(|&i| !(p[i] >= self.min_m[i] && p[i] <= self.max_m[i]))
            .map(|i| (['x', 'y', 'z'][i], self.min_m[i], self.max_m[i]))
    }
}

/// Refuses trajectories whose tool point leaves a world-frame box or exceeds a tool speed.
/// Between samples the joint path is subdivided so no step exceeds `max_joint_step_rad`.
pub type WorkspaceGuard<A, K> = Guarded<A, WorkspaceCheck<K>>;

/// The rule of [`WorkspaceGuard`].
pub struct WorkspaceCheck<K> {
    kinematics: K,
    world_from_base: Pose,
    workspace: WorkspaceBox,
    max_tool_speed_m_per_s: Option<f64>,
    max_joint_step_rad: f64,
}

impl<A: Arm, K: ForwardKinematics> WorkspaceGuard<A, K> {
    /// Guards `inner`; `kinematics` maps joints to `base_from_tcp`.
    pub fn new(inner: A, kinematics: K, world_from_base: Pose, workspace: WorkspaceBox) -> Self {
        Self::from_parts(
            inner,
            WorkspaceCheck {
                kinematics,
                world_from_base,
                workspace,
                max_tool_speed_m_per_s: None,
                max_joint_step_rad: 0.01,
            },
        )
    }

    /// Adds a tool speed cap (m/s), e.g. the procedure's cut speed.
    pub fn with_max_tool_speed(mut self, max_tool_speed_m_per_s: f64) -> Self {
        self.rule.max_tool_speed_m_per_s = Some(max_tool_speed_m_per_s);
        self
    }
}

impl<K: ForwardKinematics> WorkspaceCheck<K> {
    fn tool_in_world(&self, q: &[f64]) -> Point3<f64> {
        let pose = self.world_from_base * self.kinematics.base_from_tcp(q);
        Point3::from(pose.translation.vector)
    }

    fn check_point(&self, sample: usize, tool: &Point3<f64>) -> Result<()> {
        match self.workspace.violation(tool) {
            Some((axis, lower_m, upper_m)) => Err(HalError::Workspace {
                sample,
                position_m: [tool.x, tool.y, tool.z],
                axis,
                lower_m,
                upper_m,
            }),
            None => Ok(()),
        }
    }
}

impl<K: ForwardKinematics> TrajectoryCheck for WorkspaceCheck<K> {
    fn check(&self, trajectory: &Trajectory) -> Result<()> {
        trajectory.validate(self.kinematics.dof())?;
        let mut prev: Option<&[f64]> = None;
        for (s, p) in trajectory.points.iter().enumerate() {
            let tool = self.tool_in_world(&p.positions_rad);
            if let Some(q0) = prev {
                let max_dq = q0
                    .iter()
                    .zip(&p.positions_rad)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let n = (max_dq / self.max_joint_step_rad).ceil().max(1.0) as usize;
                for k in 1..n {
                    let a = k as f64 / n as f64;
                    let q: Vec<f64> = q0
                        .iter()
                        .zip(&p.positions_rad)
                        .map(|(x, y)| x + a * (y - x))
                        .collect();
                    self.check_point(s, &self.tool_in_world(&q))?;
                }
            }
            self.check_point(s, &tool)?;
            prev = Some(&p.positions_rad);
        }
        match self.max_tool_speed_m_per_s {
            Some(cap) => check_tool_speed(&self.kinematics, trajectory, cap),
            None => Ok(()),
        }
    }
}

/// Refuses a trajectory whose tool point moves faster than `cap_m_per_s` between any two
/// consecutive samples (`kinematics` gives `base_from_tcp`; distances are frame-independent).
pub fn check_tool_speed(
    kinematics: &dyn ForwardKinematics,
    trajectory: &Trajectory,
    cap_m_per_s: f64,
) -> Result<()> {
    trajectory.validate(kinematics.dof())?;
    let tool = |q: &[f64]| kinematics.base_from_tcp(q).translation.vector;
    for (s, w) in trajectory.points.windows(2).enumerate() {
        let speed = (tool(&w[1].positions_rad) - tool(&w[0].positions_rad)).norm()
            / (w[1].time_from_start_s - w[0].time_from_start_s);
        if speed > cap_m_per_s * (1.0 + 1e-6) {
            return Err(HalError::ToolSpeed {
                sample: s,
                speed_m_per_s: speed,
                limit_m_per_s: cap_m_per_s,
            });
        }
    }
    Ok(())
}
